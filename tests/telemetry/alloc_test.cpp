// No allocation per byte: a counting global operator new (it replaces the default for this whole
// test program, which is harmless: it only counts).

#include <atomic>
#include <cstdint>
#include <cstdlib>
#include <new>
#include <vector>

#include <gtest/gtest.h>

#include "quadnav/telemetry/decoder.hpp"
#include "quadnav/telemetry/pack_assembler.hpp"
#include "stream_helpers.hpp"

namespace {
std::atomic<std::uint64_t> g_allocations{0};

void* counted_alloc(std::size_t n) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
}  // namespace

void* operator new(std::size_t n) { return counted_alloc(n); }
void* operator new[](std::size_t n) { return counted_alloc(n); }
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return std::malloc(n == 0 ? 1 : n);
}
void* operator new[](std::size_t n, const std::nothrow_t&) noexcept {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return std::malloc(n == 0 ? 1 : n);
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }

namespace quadnav::telemetry {
namespace {

TEST(TelemetryAllocation, TheCounterSeesAllocations) {
  const std::uint64_t before = g_allocations.load();
  auto* v = new std::vector<int>(100);
  delete v;
  EXPECT_GE(g_allocations.load() - before, 2u);  // the vector object and its buffer
}

TEST(TelemetryAllocation, DecoderAndAssemblerDoNotAllocatePerByte) {
  test::Stream s = test::make_stream(1000, 31);
  std::mt19937_64 rng(32);
  for (auto& b : s.bytes) {
    if (rng() % 100 == 0) b = static_cast<std::uint8_t>(rng());  // every error path too
  }
  Decoder d;
  PackAssembler p;
  std::vector<PackRecord> out;
  out.reserve(2000);  // output capacity is the caller's; the per-byte path must not need more
  std::uint64_t frames = 0;
  const std::uint64_t before = g_allocations.load();
  for (int pass = 0; pass < 3; ++pass) {
    for (const std::uint8_t b : s.bytes) {
      const DecodeResult r = d.push(b);
      frames += r.ok() ? 1 : 0;
      p.push(r, out);
    }
    out.clear();
  }
  (void)d.finish();
  p.finish(out);
  EXPECT_EQ(g_allocations.load() - before, 0u);
  EXPECT_GT(frames, 50000u);
  EXPECT_GT(d.counters().errors(), 0u);
}

}  // namespace
}  // namespace quadnav::telemetry
