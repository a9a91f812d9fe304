// Cost of the vehicle model's inner loop: one derivative, one RK4 step (4 derivatives), one
// rotor. The simulator steps a VehicleModel built once (BM_Model*).

#include <limits>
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

void BM_ModelDerivative(benchmark::State& st) {
  VehicleParams p;
  p.fidelity = st.range(0) == 0 ? ModelFidelity::kComplete : ModelFidelity::kSimplified;
  p.ground_effect = st.range(1) != 0;
  const VehicleModel model(p);
  StateVector x = to_vector(flying_state(p));
  const Eigen::Vector4d u(4.9, 4.8, 4.85, 4.9);
  for (auto _ : st) {
    benchmark::DoNotOptimize(x);
    StateVector d = model.derivative(x, u);
    benchmark::DoNotOptimize(d);
  }
  st.SetLabel(std::string(st.range(0) == 0 ? "complete" : "simplified") +
              (st.range(1) != 0 ? "+ground" : ""));
}
BENCHMARK(BM_ModelDerivative)->Args({0, 0})->Args({0, 1})->Args({1, 0});

void BM_ModelStepRk4(benchmark::State& st) {
  VehicleParams p;
  p.fidelity = st.range(0) == 0 ? ModelFidelity::kComplete : ModelFidelity::kSimplified;
  const VehicleModel model(p);
  VehicleState s = flying_state(p);
  const Eigen::Vector4d u(4.9, 4.8, 4.85, 4.9);
  const VehicleState s0 = s;
  int k = 0;
  for (auto _ : st) {
    s = model.step_rk4(s, u, 1e-3);
    benchmark::DoNotOptimize(s);
    if (++k == 1000) {  // stay near hover
      s = s0;
      k = 0;
    }
  }
  st.SetLabel(st.range(0) == 0 ? "complete" : "simplified");
}
BENCHMARK(BM_ModelStepRk4)->Arg(0)->Arg(1);

void BM_FourRotorLoads(benchmark::State& st) {
  const RotorCoefficients c = rotor_coefficients(VehicleParams{});
  const Eigen::Array4d omega(205.0, 201.0, 207.0, 199.0);
  Eigen::Array4d u(0.8, 0.85, 0.8, 0.75), v(-0.3, -0.3, -0.25, -0.35), w(0.1, 0.12, 0.1, 0.08);
  const Eigen::Array4d height = Eigen::Array4d::Constant(std::numeric_limits<double>::infinity());
  for (auto _ : st) {
    benchmark::DoNotOptimize(u);
    FourRotorLoads L = four_rotor_loads(c, omega, u, v, w, height);
    benchmark::DoNotOptimize(L);
  }
}
BENCHMARK(BM_FourRotorLoads);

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
