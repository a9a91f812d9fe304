// The derivative is the simulator's inner loop: it must not touch the heap. This executable
// replaces the global operator new to count allocations (gtest's own are outside the window).

#include <atomic>
#include <cstdlib>
#include <new>

#include <gtest/gtest.h>

#include "quadnav/vehicle/dynamics.hpp"
#include "quadnav/vehicle/motor.hpp"
#include "test_util.hpp"

namespace {
std::atomic<long> g_allocations{0};
}  // namespace

void* operator new(std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace quadnav::vehicle {
namespace {

TEST(Allocation, CounterSeesAllocations) {
  const long before = g_allocations.load();
  void* p = ::operator new(16);  // a direct call: unlike a new-expression, never elided
  ::operator delete(p);
  EXPECT_EQ(g_allocations.load(), before + 1);
}

TEST(Allocation, ModelConstructionDerivativeStepAndInversionDoNotAllocate) {
  for (ModelFidelity fidelity : {ModelFidelity::kComplete, ModelFidelity::kSimplified}) {
    VehicleParams p;
    p.fidelity = fidelity;
    p.ground_effect = true;
    VehicleState s = test::hover_state(p);
    s.velocity_body_m_s = Eigen::Vector3d(1.0, -0.5, 0.2);
    s.rate_body_rad_s = Eigen::Vector3d(0.1, 0.2, -0.3);
    const Eigen::Vector4d u(4.0, 5.0, 6.0, 5.5);
    ExternalWrench wrench;
    wrench.force_body_N.x() = 0.1;
    VehicleEnvironment env;
    env.wind_ned_m_s = Eigen::Vector3d(0.5, 0.0, 0.0);
    const long before = g_allocations.load();
    double sink = 0.0;
    for (int k = 0; k < 100; ++k) {
      const VehicleModel model(p);  // built inside the window: the model holds no heap memory
      sink += model.derivative(s, u, wrench, env).rate_dot_body_rad_s2.sum();
      s = model.step_rk4(s, u, 1e-3, wrench, env);
      sink += model.rotor_forces(s, env)[0].thrust_N;
      sink += motor_inversion(p, Eigen::Vector4d(5.0, 0.1, -0.1, 0.001)).voltage_V.sum();
    }
    EXPECT_EQ(g_allocations.load(), before);
    EXPECT_TRUE(std::isfinite(sink));
  }
}

TEST(Allocation, VehicleModelDoesNotAllocateAfterConstruction) {
  for (ModelFidelity fidelity : {ModelFidelity::kComplete, ModelFidelity::kSimplified}) {
    VehicleParams p;
    p.fidelity = fidelity;
    p.ground_effect = true;
    const VehicleModel model(p);
    VehicleState s = test::hover_state(p);
    s.velocity_body_m_s = Eigen::Vector3d(1.0, -0.5, 0.2);
    s.rate_body_rad_s = Eigen::Vector3d(0.1, 0.2, -0.3);
    const Eigen::Vector4d u(4.0, 5.0, 6.0, 5.5);
    ExternalWrench wrench;
    wrench.force_body_N.x() = 0.1;
    VehicleEnvironment env;
    env.wind_ned_m_s = Eigen::Vector3d(0.5, 0.0, 0.0);
    const long before = g_allocations.load();
    double sink = 0.0;
    for (int k = 0; k < 100; ++k) {
      sink += model.derivative(s, u, wrench, env).rate_dot_body_rad_s2.sum();
      sink += model.derivative(to_vector(s), u, wrench, env).sum();
      s = model.step_rk4(s, u, 1e-3, wrench, env);
      sink += model.rotor_forces(s, env)[0].thrust_N;
    }
    EXPECT_EQ(g_allocations.load(), before);
    EXPECT_TRUE(std::isfinite(sink));
  }
}

}  // namespace
}  // namespace quadnav::vehicle
