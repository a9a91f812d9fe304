// Cost of the vehicle model's inner loop: one derivative, one RK4 step (4 derivatives), one
// rotor. Target: < 1 us per derivative (>= 2000x real time at 1 kHz with RK4).

#include <string>

#include <benchmark/benchmark.h>

#include "quadnav/math/rotation.hpp"
#include "quadnav/vehicle/dynamics.hpp"
#include "quadnav/vehicle/motor.hpp"
#include "quadnav/vehicle/rotor.hpp"

namespace {

using namespace quadnav::vehicle;

VehicleState flying_state(const VehicleParams& p) {
  VehicleState s;
  s.position_ned_m = Eigen::Vector3d(1.0, 2.0, -0.5);
  s.velocity_body_m_s = Eigen::Vector3d(0.8, -0.3, 0.1);
  s.q_ned_body = quadnav::math::quat_from_euler(0.05, -0.08, 0.4);
  s.rate_body_rad_s = Eigen::Vector3d(0.2, -0.1, 0.05);
  const double oh = p.hover_rotor_speed_rad_s();
  s.rotor_speed_rad_s = Eigen::Vector4d(oh + 3.0, oh - 2.0, oh + 1.0, oh - 4.0);
  return s;
}

void BM_Derivative(benchmark::State& st) {
  VehicleParams p;
  p.fidelity = st.range(0) == 0 ? ModelFidelity::kComplete : ModelFidelity::kSimplified;
  p.ground_effect = st.range(1) != 0;
  VehicleState s = flying_state(p);
  const Eigen::Vector4d u(4.9, 4.8, 4.85, 4.9);
  for (auto _ : st) {
    benchmark::DoNotOptimize(s);
    VehicleStateDerivative d = vehicle_derivative(p, s, u);
    benchmark::DoNotOptimize(d);
  }
  st.SetLabel(std::string(st.range(0) == 0 ? "complete" : "simplified") +
              (st.range(1) != 0 ? "+ground" : ""));
}
BENCHMARK(BM_Derivative)->Args({0, 0})->Args({0, 1})->Args({1, 0});

void BM_StepRk4(benchmark::State& st) {
  VehicleParams p;
  p.fidelity = st.range(0) == 0 ? ModelFidelity::kComplete : ModelFidelity::kSimplified;
  VehicleState s = flying_state(p);
  const Eigen::Vector4d u(4.9, 4.8, 4.85, 4.9);
  const VehicleState s0 = s;
  int k = 0;
  for (auto _ : st) {
    s = step_rk4(p, s, u, 1e-3);
    benchmark::DoNotOptimize(s);
    if (++k == 1000) {  // stay near hover
      s = s0;
      k = 0;
    }
  }
  st.SetLabel(st.range(0) == 0 ? "complete" : "simplified");
}
BENCHMARK(BM_StepRk4)->Arg(0)->Arg(1);

void BM_RotorLoads(benchmark::State& st) {
  const VehicleParams p;
  Eigen::Vector3d v(0.8, -0.3, 0.1);
  for (auto _ : st) {
    benchmark::DoNotOptimize(v);
    RotorLoads L = rotor_loads(p, 205.0, v);
    benchmark::DoNotOptimize(L);
  }
}
BENCHMARK(BM_RotorLoads);

void BM_MotorInversion(benchmark::State& st) {
  const VehicleParams p;
  Eigen::Vector4d U(5.2, 0.05, -0.03, 0.002);
  for (auto _ : st) {
    benchmark::DoNotOptimize(U);
    MotorInversion m = motor_inversion(p, U);
    benchmark::DoNotOptimize(m);
  }
}
BENCHMARK(BM_MotorInversion);

}  // namespace

BENCHMARK_MAIN();
