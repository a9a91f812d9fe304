// No heap: this executable replaces the global allocation functions with counting ones, runs
// every onboard entry point, and fails on any allocation made meanwhile.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdint>
#include <cstdlib>
#include <new>

#include "quadnav/onboard/main_loop.hpp"
#include "quadnav/onboard/nav_filter.hpp"

namespace {
std::atomic<long> g_allocations{0};
}  // namespace

// Under AddressSanitizer malloc belongs to ASan (gcc says so with __SANITIZE_ADDRESS__, clang with
// __has_feature): only operator new is counted there.
#if defined(__SANITIZE_ADDRESS__)
#define QUADNAV_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define QUADNAV_ASAN 1
#endif
#endif

#if !defined(QUADNAV_ASAN)
extern "C" void* __libc_malloc(std::size_t);  // NOLINT: glibc's allocator behind malloc
extern "C" void* __libc_calloc(std::size_t, std::size_t);
extern "C" void* __libc_realloc(void*, std::size_t);
extern "C" void* malloc(std::size_t n) {
  ++g_allocations;
  return __libc_malloc(n);
}
extern "C" void* calloc(std::size_t n, std::size_t s) {
  ++g_allocations;
  return __libc_calloc(n, s);
}
extern "C" void* realloc(void* p, std::size_t n) {
  ++g_allocations;
  return __libc_realloc(p, n);
}
#define QUADNAV_COUNTS_MALLOC 1
#endif

// The replacements pair operator new with malloc and operator delete with free on purpose.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
void* operator new(std::size_t n) {
  ++g_allocations;
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) { return operator new(n); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
#pragma GCC diagnostic pop

namespace quadnav::onboard {
namespace {

TEST(NoHeap, TheGuardSeesAnAllocation) {
  const long before = g_allocations.load();
  void* p = operator new(sizeof(int));
  EXPECT_GT(g_allocations.load(), before);
  operator delete(p);
#if defined(QUADNAV_COUNTS_MALLOC)
  const long before_malloc = g_allocations.load();
  void* volatile q = std::malloc(16);
  EXPECT_GT(g_allocations.load(), before_malloc);
  std::free(q);
#endif
}

TEST(NoHeap, OnboardCodeNeverAllocates) {
  FlightParams params;
  params.control.mode = ControlMode::rate_and_angle;
  const long before = g_allocations.load();
  // Every entry point: the main-loop model drives the slot, filters, yaw and controller.
  MainLoopModel loop(params, MainLoopTiming{});
  long events = 0;
  run_main_loop_until(
      loop, 2'000'000,
      [](Input in, uint64_t t) -> int32_t {
        if (in >= Input::rc_throttle) return 2500 + static_cast<int32_t>(t % 1000);
        if (in >= Input::mag_x) return static_cast<int32_t>(t % 4000) - 2000;
        return static_cast<int32_t>((t * 7 + static_cast<uint64_t>(in)) % 1024);
      },
      [&](const LoopEvent&) { ++events; });
  FlightState state;
  SlotOutput out;
  SlotInput in;
  params.yaw_mode = YawMode::small_angle;
  flight_slot_step(params, state, in, out);
  volatile int16_t sink = atan2_bam(3, -4);
  sink = static_cast<int16_t>(sink + sin_q14(1000) + cos_q14(-1000));
  const long after = g_allocations.load();
  EXPECT_GT(events, 3000);
  EXPECT_EQ(after - before, 0);
}

TEST(NoHeap, NavigationFilterNeverAllocates) {
  const NavParams prm;
  NavState s;
  NavNominal x;
  x.p[0] = 2.0f;
  x.p[1] = 2.0f;
  x.p[2] = -1.5f;
  const float sigma[kNavStates] = {0.05f, 0.05f, 0.05f, 0.1f, 0.1f, 0.1f, 0.2f, 0.2f, 0.2f,
                                   0.05f, 0.05f, 0.05f, 0.05f, 0.05f, 0.05f};
  float P[kNavPSize];
  const long before = g_allocations.load();
  nav_diagonal_covariance(sigma, P);
  nav_init(s, x, P);
  NavAccumulator acc;
  const int16_t g[3] = {1, -2, 3};
  const int16_t a[3] = {0, 0, -100};
  for (int k = 0; k < 200; ++k) {
    for (int j = 0; j < 32; ++j) nav_accumulate(acc, g, a);
    NavMeasurements m;
    m.mag_count = 1;
    m.mag[0] = 1000.0f;
    m.mag[1] = 1732.0f;
    const float ranges[6] = {2.04f, 2.04f, 2.04f, 2.04f, 1.51f, 2.51f};
    for (int i = 0; i < 6; ++i) {
      m.ir_m[i] = ranges[i];
      m.ir_count[i] = 4;
      m.ir_age_s[i] = 0.04f;
    }
    nav_step(s, prm, nav_imu_from_counts(prm, acc), m);
    nav_accumulator_reset(acc);
  }
  EXPECT_EQ(g_allocations.load() - before, 0);
  EXPECT_GT(s.ir[0].accepted, 100u);
}

}  // namespace
}  // namespace quadnav::onboard
