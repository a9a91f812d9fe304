// One typed suite for every process and measurement model of the filters: each hand-written
// Jacobian (F = df/dx, G = df/dw and df/du of the process models, H = dh/dx of the measurement
// models) against forward-mode automatic differentiation (Eigen's AutoDiffScalar) of the model's
// templated prediction (derivative<T>, predict<T>), which flows through math/rotation.hpp,
// math/kinematics.hpp and math/room.hpp; and the double path the filters run (derivative(),
// evaluate()) against the templated prediction's values. Each model runs at >= 100 random states
// (200 here) drawn where it is meant to be used: attitude away from the Euler singularity
// (|theta| <= 0.6 rad, 0.8 for the AHRS), positions inside the room, IR rays on every wall they
// can meet and at grazing incidence.
//
// A new model is checked by writing its traits (name(), draw(), checks()) and adding the type to
// `Models` below. AutoDiff is instantiated here only, never in a header the library includes.

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <numbers>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <unsupported/Eigen/AutoDiff>  // after Eigen/Core, which it needs

#include "quadnav/estimation/ahrs_model.hpp"
#include "quadnav/estimation/full_filter.hpp"
#include "quadnav/estimation/measurements/accel.hpp"
#include "quadnav/estimation/measurements/error_state_accel.hpp"
#include "quadnav/estimation/measurements/error_state_heading.hpp"
#include "quadnav/estimation/measurements/error_state_ir_range.hpp"
#include "quadnav/estimation/measurements/error_state_mag.hpp"
#include "quadnav/estimation/measurements/gyro_rest.hpp"
#include "quadnav/estimation/measurements/ir_range.hpp"
#include "quadnav/estimation/measurements/mag.hpp"
#include "quadnav/estimation/measurements/mag_heading.hpp"
#include "quadnav/estimation/mekf_model.hpp"
#include "quadnav/estimation/nav_mekf_model.hpp"
#include "quadnav/estimation/nav_model.hpp"
#include "test_support.hpp"

namespace quadnav::estimation {
namespace {

// Tolerances. AutoDiff is exact to rounding, and so should be the analytic Jacobians: the largest
// element error, scaled by max(1, largest analytic entry), must be below 1e-12 (observed: a few
// 1e-16; 1e-12 leaves room for the 1/d_k^2 growth of the IR partials at grazing incidence). The
// double path and the templated prediction are the same formula evaluated by the same owners,
// so their values must agree to 1e-13 relative (observed: 0 for all but the heading, whose
// templated prediction levels the field with R(phi, theta, 0) instead of the factored Ry Rx).
constexpr int kSamples = 200;
constexpr double kJacobianTolerance = 1e-12;
constexpr double kValueTolerance = 1e-13;

// One scalar type for every pass: derivatives with respect to up to 15 variables (the largest
// state), the unused ones zero. A single type means each model's template is instantiated once,
// which keeps this file's compile time down (the AutoDiff code is the bulk of it).
constexpr int kMaxVariables = 15;
using Dual = Eigen::AutoDiffScalar<Eigen::Matrix<double, kMaxVariables, 1>>;
template <int K>
using DualVector = Eigen::Matrix<Dual, K, 1>;

/// v as the independent variables of a forward-mode pass: v(i) carries the unit derivative e_i.
template <int N>
DualVector<N> variables(const Eigen::Matrix<double, N, 1>& v) {
  static_assert(N <= kMaxVariables);
  DualVector<N> d;
  for (int i = 0; i < N; ++i) d(i) = Dual(v(i), kMaxVariables, i);
  return d;
}

/// v as constants of a pass (zero derivatives).
template <int K>
DualVector<K> constants(const Eigen::Matrix<double, K, 1>& v) {
  DualVector<K> d;
  for (int i = 0; i < K; ++i) d(i) = Dual(v(i));
  return d;
}

/// d y / d (the first N variables).
template <int N, int M>
Eigen::Matrix<double, M, N> jacobian_of(const DualVector<M>& y) {
  Eigen::Matrix<double, M, N> J;
  for (int i = 0; i < M; ++i) J.row(i) = y(i).derivatives().template head<N>().transpose();
  return J;
}

template <int M>
Eigen::Matrix<double, M, 1> value_of(const DualVector<M>& y) {
  Eigen::Matrix<double, M, 1> v;
  for (int i = 0; i < M; ++i) v(i) = y(i).value();
  return v;
}

/// One comparison of a case: what the model computes against what it must equal.
struct Check {
  enum Kind { kJacobian, kValue };
  Kind kind;
  std::string name;
  Eigen::MatrixXd model;
  Eigen::MatrixXd expected;
  double tolerance{-1.0};  // < 0: the kind's tolerance above
};

/// Largest element error, scaled by max(1, largest expected entry).
double scaled_error(const Check& c) {
  const double scale = std::max(1.0, c.expected.cwiseAbs().maxCoeff());
  return (c.model - c.expected).cwiseAbs().maxCoeff() / scale;
}

// ---------------------------------------------------------------------------------------------
// Process models: F and G of jacobians() against d f(x, u, w) / dx and / dw at w = 0, and
// df/du = -G on the IMU columns (the IMU noise enters exactly as a negative input perturbation,
// 5-2, 5-5); the value of derivative() at a random w against derivative<Dual>.

struct NavProcess {
  static std::string name() { return "NavModel"; }
  using M = NavModel;
  struct Case {
    M::StateVector x;
    M::InputVector u;
    M::NoiseVector w;
  };
  M model{M::NoiseVector::Ones(), 9.806};

  Case draw(std::mt19937_64& rng) const {
    Case c{test::random_nav_state(rng, math::Room{}), test::random_nav_input(rng), {}};
    for (int i = 0; i < M::kNoise; ++i) c.w(i) = test::uniform(rng, -0.5, 0.5);
    return c;
  }

  std::vector<Check> checks(const Case& c) const {
    M::StateMatrix F;
    M::NoiseMatrix G;
    model.jacobians(c.x, c.u, F, G);
    const M::NoiseVector w0 = M::NoiseVector::Zero();
    const auto f_x = model.derivative(variables(c.x), constants(c.u), constants(w0));
    const auto f_w = model.derivative(constants(c.x), constants(c.u), variables(w0));
    const auto f_u = model.derivative(constants(c.x), variables(c.u), constants(w0));
    Eigen::Matrix<double, 15, 6> minus_g;
    minus_g << -G.middleCols<3>(kNavNoiseGyro), -G.middleCols<3>(kNavNoiseAcc);
    // The engine's fast Euler path builds f, F and G from one evaluation of the trig.
    M::StateVector xd_fast;
    M::StateMatrix F_fast;
    M::NoiseMatrix G_fast;
    model.derivative_and_jacobians(c.x, c.u, xd_fast, F_fast, G_fast);
    const auto f_at_w = model.derivative(constants(c.x), constants(c.u), constants(c.w));
    return {{Check::kJacobian, "F", F, jacobian_of<15>(f_x)},
            {Check::kJacobian, "G", G, jacobian_of<12>(f_w)},
            {Check::kJacobian, "df/du = -G (IMU columns)", minus_g, jacobian_of<6>(f_u)},
            {Check::kJacobian, "fast path F (bit for bit)", F_fast, F, 0.0},
            {Check::kJacobian, "fast path G (bit for bit)", G_fast, G, 0.0},
            {Check::kValue, "f(x, u, w)", model.derivative(c.x, c.u, c.w), value_of(f_at_w)},
            {Check::kValue, "fast path f(x, u, 0)", xd_fast, value_of(f_x)}};
  }
};

// The error-state AHRS: any nominal attitude (a uniformly random rotation, through the Euler
// singularity), error states up to 0.5 rad (the measurement Jacobians carry J_l(dtheta)) and biases.
Eigen::Matrix3d random_rotation(std::mt19937_64& rng) {
  math::NormalSampler normal;
  Eigen::Quaterniond q(normal(rng), normal(rng), normal(rng), normal(rng));
  return q.normalized().toRotationMatrix();
}

MekfModel::StateVector random_error_state(std::mt19937_64& rng) {
  MekfModel::StateVector x;
  for (int i = 0; i < 3; ++i) x(kMekfAttitude + i) = test::uniform(rng, -0.5, 0.5);
  for (int i = 0; i < 3; ++i) x(kMekfBias + i) = test::uniform(rng, -0.05, 0.05);
  return x;
}

// The two 6-state AHRS process models (Euler angles, error state): a random gyro input and noise,
// F, G and the value; df/du = -G on the gyro columns where the gyro enters f (the Euler model:
// the error state's first-order kinematics do not depend on the rate).
template <class M>
struct AhrsCase {
  M model;
  typename M::StateVector x;
  typename M::InputVector u;
  typename M::NoiseVector w;
};

template <class M>
AhrsCase<M> with_gyro_and_noise(M model, const typename M::StateVector& x, std::mt19937_64& rng) {
  AhrsCase<M> c{std::move(model), x, M::InputVector::Zero(), M::NoiseVector::Zero()};
  for (int i = 0; i < 3; ++i) c.u(i) = test::uniform(rng, -2.0, 2.0);
  for (int i = 0; i < M::kNoise; ++i) c.w(i) = test::uniform(rng, -0.5, 0.5);
  return c;
}

template <class M>
std::vector<Check> ahrs_process_checks(const AhrsCase<M>& c, bool gyro_enters) {
  typename M::StateMatrix F;
  typename M::NoiseMatrix G;
  c.model.jacobians(c.x, c.u, F, G);
  const typename M::NoiseVector w0 = M::NoiseVector::Zero();
  const auto f_x = c.model.derivative(variables(c.x), constants(c.u), constants(w0));
  const auto f_w = c.model.derivative(constants(c.x), constants(c.u), variables(w0));
  const auto f_at_w = c.model.derivative(constants(c.x), constants(c.u), constants(c.w));
  std::vector<Check> out = {{Check::kJacobian, "F", F, jacobian_of<6>(f_x)},
                            {Check::kJacobian, "G", G, jacobian_of<6>(f_w)}};
  if (gyro_enters) {
    const auto f_u = c.model.derivative(constants(c.x), variables(c.u), constants(w0));
    const Eigen::Matrix<double, 6, 3> minus_g = -G.template middleCols<3>(kAhrsNoiseGyro);
    out.push_back({Check::kJacobian, "df/du = -G (gyro columns)", minus_g, jacobian_of<3>(f_u)});
  }
  out.push_back({Check::kValue, "f(x, u, w)", c.model.derivative(c.x, c.u, c.w), value_of(f_at_w)});
  return out;
}

struct AhrsProcess {
  static std::string name() { return "AhrsModel"; }
  using M = AhrsModel;
  using Case = AhrsCase<M>;
  Case draw(std::mt19937_64& rng) const {
    const M::StateVector x = test::random_ahrs_state(rng);
    return with_gyro_and_noise(M(M::NoiseVector::Ones()), x, rng);
  }
  std::vector<Check> checks(const Case& c) const { return ahrs_process_checks(c, true); }
};

struct MekfProcess {
  static std::string name() { return "MekfModel"; }
  using M = MekfModel;
  using Case = AhrsCase<M>;
  Case draw(std::mt19937_64& rng) const {
    const M::StateVector x = random_error_state(rng);
    M model(M::NoiseVector::Ones());
    model.set_nominal(random_rotation(rng));
    return with_gyro_and_noise(std::move(model), x, rng);
  }
  std::vector<Check> checks(const Case& c) const { return ahrs_process_checks(c, false); }
};

// The error-state full filter: any nominal attitude, any specific force, error states with
// attitude errors up to 0.5 rad (F carries Exp(dtheta) and J_l(dtheta) in the velocity rows).
NavMekfModel::StateVector random_nav_error_state(std::mt19937_64& rng) {
  NavMekfModel::StateVector x;
  for (int i = 0; i < 3; ++i) x(kNavX + i) = test::uniform(rng, -0.1, 0.1);
  for (int i = 0; i < 3; ++i) x(kNavU + i) = test::uniform(rng, -0.2, 0.2);
  for (int i = 0; i < 3; ++i) x(kNavBiasAx + i) = test::uniform(rng, -0.3, 0.3);
  for (int i = 0; i < 3; ++i) x(kNavPhi + i) = test::uniform(rng, -0.5, 0.5);
  for (int i = 0; i < 3; ++i) x(kNavBiasP + i) = test::uniform(rng, -0.05, 0.05);
  return x;
}

struct NavMekfProcess {
  static std::string name() { return "NavMekfModel"; }
  using M = NavMekfModel;
  struct Case {
    M model;
    M::StateVector x;
    M::InputVector u;
    M::NoiseVector w;
  };
  Case draw(std::mt19937_64& rng) const {
    M model(M::NoiseVector::Ones());
    const Eigen::Vector3d force(test::uniform(rng, -15, 15), test::uniform(rng, -15, 15), test::uniform(rng, -15, 15));
    model.set_nominal(random_rotation(rng), force);
    Case c{std::move(model), random_nav_error_state(rng), test::random_nav_input(rng), {}};
    for (int i = 0; i < M::kNoise; ++i) c.w(i) = test::uniform(rng, -0.5, 0.5);
    return c;
  }
  std::vector<Check> checks(const Case& c) const {
    M::StateMatrix F;
    M::NoiseMatrix G;
    c.model.jacobians(c.x, c.u, F, G);
    const M::NoiseVector w0 = M::NoiseVector::Zero();
    const auto f_x = c.model.derivative(variables(c.x), constants(c.u), constants(w0));
    const auto f_w = c.model.derivative(constants(c.x), constants(c.u), variables(w0));
    const auto f_at_w = c.model.derivative(constants(c.x), constants(c.u), constants(c.w));
    // At x = 0 (where the engine evaluates them) F and G are the first-order model of
    // nav_mekf_model.hpp, written out here from its derivation, and f(0, u, 0) = 0.
    M::StateMatrix F0, F0_expected = M::StateMatrix::Zero();
    M::NoiseMatrix G0, G0_expected = M::NoiseMatrix::Zero();
    c.model.jacobians(M::StateVector::Zero(), c.u, F0, G0);
    const Eigen::Matrix3d& R = c.model.nominal_attitude();
    const Eigen::Vector3d f_earth = R * c.model.force_body();
    F0_expected.block<3, 3>(kNavX, kNavU).setIdentity();
    F0_expected.block<3, 3>(kNavU, kNavBiasAx) = -R;
    F0_expected.block<3, 3>(kNavU, kNavPhi) = -math::skew(f_earth);
    F0_expected.block<3, 3>(kNavPhi, kNavBiasP) = -R;
    G0_expected.block<3, 3>(kNavU, kNavNoiseAcc) = -R;
    G0_expected.block<3, 3>(kNavPhi, kNavNoiseGyro) = -R;
    G0_expected.block<3, 3>(kNavBiasAx, kNavNoiseAccWalk).setIdentity();
    G0_expected.block<3, 3>(kNavBiasP, kNavNoiseGyroWalk).setIdentity();
    return {{Check::kJacobian, "F", F, jacobian_of<15>(f_x)},
            {Check::kJacobian, "G", G, jacobian_of<12>(f_w)},
            {Check::kJacobian, "F at x = 0 (first-order model)", F0, F0_expected},
            {Check::kJacobian, "G at x = 0 (first-order model)", G0, G0_expected},
            {Check::kValue, "f(x, u, w)", c.model.derivative(c.x, c.u, c.w), value_of(f_at_w)},
            {Check::kValue, "f(0, u, 0) = 0", c.model.derivative(M::StateVector::Zero(), c.u, w0),
             M::StateVector::Zero(), 0.0}};
  }
};

// ---------------------------------------------------------------------------------------------
// Measurement models: H of evaluate() against d predict(x) / dx, and evaluate()'s h against
// predict's value. `expected_h` lets a model whose H is by design not dh/dx (the yaw-only heading)
// state what it must be instead.

template <class Meas, int N>
std::vector<Check> measurement_checks(const Meas& meas, const Eigen::Matrix<double, N, 1>& x) {
  constexpr int K = Meas::kDim;
  Eigen::Matrix<double, K, 1> h = Eigen::Matrix<double, K, 1>::Zero();
  Eigen::Matrix<double, K, N> H = Eigen::Matrix<double, K, N>::Zero();
  EXPECT_TRUE(meas.evaluate(x, h, H)) << "drawn state outside the model's domain";
  const auto y = meas.predict(variables(x));
  return {{Check::kJacobian, "H", H, jacobian_of<N>(y)}, {Check::kValue, "h(x)", h, value_of(y)}};
}

template <int N, int AttitudeIndex>
struct Mag {
  static std::string name() { return N == 15 ? "MagNav" : "MagAhrs"; }
  using Case = Eigen::Matrix<double, N, 1>;
  // An inclined field so that every component matters.
  MagMeasurement<N, AttitudeIndex> meas{math::magnetic_reference_ned(math::Room{}, 1.0, 0.3),
                                        Eigen::Vector3d::Ones(), 0};
  Case draw(std::mt19937_64& rng) const {
    if constexpr (N == 15) {
      return test::random_nav_state(rng, math::Room{});
    } else {
      return test::random_ahrs_state(rng);
    }
  }
  std::vector<Check> checks(const Case& x) const { return measurement_checks(meas, x); }
};

struct StaticAccel {
  static std::string name() { return "StaticAccel"; }
  using Case = AhrsModel::StateVector;
  StaticAccelMeasurement<6, kAhrsPhi> meas{9.806, Eigen::Vector3d::Ones(), 0};
  Case draw(std::mt19937_64& rng) const { return test::random_ahrs_state(rng); }
  std::vector<Check> checks(const Case& x) const { return measurement_checks(meas, x); }
};

struct GyroRest {
  static std::string name() { return "GyroRest"; }
  using Case = AhrsModel::StateVector;
  GyroRestMeasurement<6, kAhrsBiasP> meas{Eigen::Vector3d::Ones(), 0};
  Case draw(std::mt19937_64& rng) const { return test::random_ahrs_state(rng); }
  std::vector<Check> checks(const Case& x) const { return measurement_checks(meas, x); }
};

/// An error-state measurement at a random error state; Make::make(rng) draws the measurement (its
/// nominal attitude and data) after the state.
template <class Make>
struct ErrorStateMeasurement {
  static std::string name() { return Make::kName; }
  struct Case {
    MekfModel::StateVector x;
    decltype(Make::make(std::declval<std::mt19937_64&>())) meas;
  };
  Case draw(std::mt19937_64& rng) const {
    const MekfModel::StateVector x = random_error_state(rng);
    return {x, Make::make(rng)};
  }
  std::vector<Check> checks(const Case& c) const { return measurement_checks(c.meas, c.x); }
};

struct MakeErrorStateAccel {
  static constexpr const char* kName = "ErrorStateAccel";
  static ErrorStateAccelMeasurement<6, kMekfAttitude> make(std::mt19937_64& rng) {
    return {random_rotation(rng), 9.806, Eigen::Vector3d::Ones(), 0};
  }
};

/// Any body field (unrelated to the state, as a disturbed sample is) against an inclined reference.
struct MakeErrorStateHeading {
  static constexpr const char* kName = "ErrorStateHeading";
  static ErrorStateHeadingMeasurement<6, kMekfAttitude> make(std::mt19937_64& rng) {
    const Eigen::Vector3d body(test::uniform(rng, -40, 40), test::uniform(rng, -40, 40), test::uniform(rng, -40, 40));
    const Eigen::Vector3d m_ned = math::magnetic_reference_ned(math::Room{}, 1.2, test::uniform(rng, -3.0, 3.0));
    return {body, random_rotation(rng), m_ned, 1.0, 0};
  }
};
using ErrorStateAccel = ErrorStateMeasurement<MakeErrorStateAccel>;
using ErrorStateHeading = ErrorStateMeasurement<MakeErrorStateHeading>;

/// The full filter's error-state magnetometer: a random nominal attitude, a random error state, an
/// inclined field.
struct ErrorStateMagNav {
  static std::string name() { return "ErrorStateMagNav"; }
  struct Case {
    NavMekfModel::StateVector x;
    ErrorStateMagMeasurement<15, kNavPhi> meas;
  };
  Case draw(std::mt19937_64& rng) const {
    const NavMekfModel::StateVector x = random_nav_error_state(rng);
    const Eigen::Vector3d m_ned = math::magnetic_reference_ned(math::Room{}, 1.0, test::uniform(rng, -3.0, 3.0));
    return {x, ErrorStateMagMeasurement<15, kNavPhi>(random_rotation(rng), m_ned, Eigen::Vector3d::Ones(), 0)};
  }
  std::vector<Check> checks(const Case& c) const { return measurement_checks(c.meas, c.x); }
};

/// The full filter's error-state IR range of one sensor: a nominal position inside the room, any
/// nominal attitude (through the Euler singularity), a random error state; the ray meets every
/// kind of wall, and one case in four is at grazing incidence (|d_k| <= 0.1).
template <int kSensor>
struct ErrorStateIr {
  using Meas = ErrorStateIrRangeMeasurement<15, kNavX, kNavPhi>;
  static std::string name() {
    static const char* const kSensorName[6] = {"X1", "X2", "Y1", "Y2", "Z1", "Z2"};
    return std::string("ErrorStateIr") + kSensorName[kSensor];
  }
  struct Case {
    NavMekfModel::StateVector x;
    Meas meas;
  };
  const FullSetup setup{};
  mutable int drawn = 0;
  Case draw(std::mt19937_64& rng) const {
    const bool grazing = drawn++ % 4 == 3;
    const math::Room& room = setup.room;
    for (;;) {
      const Eigen::Vector3d p(test::uniform(rng, 0.3, room.x_room_m - 0.3), test::uniform(rng, 0.3, room.y_room_m - 0.3),
                              -test::uniform(rng, 0.3, room.z_room_m - 0.3));
      const Eigen::Matrix3d R = random_rotation(rng);
      NavMekfModel::StateVector x = random_nav_error_state(rng);
      if (grazing) x.segment<3>(kNavPhi) *= 0.1;  // keep the drawn grazing ray grazing
      const Meas meas(room, static_cast<math::IrSensor>(kSensor), setup.ir_offsets_body_m[static_cast<std::size_t>(kSensor)],
                      p, R, 0.01, 0);
      Eigen::Matrix<double, 1, 1> h = Eigen::Matrix<double, 1, 1>::Zero();
      Eigen::Matrix<double, 1, 15> H = Eigen::Matrix<double, 1, 15>::Zero();
      if (!meas.evaluate(x, h, H)) continue;
      const Eigen::Matrix3d R_true = rotation_from_vector<double>(Eigen::Vector3d(x.segment<3>(kNavPhi))) * R;
      const double d = std::abs((R_true * math::ir_axis_body(static_cast<math::IrSensor>(kSensor)))(
          math::wall_axis(meas.assigned_wall())));
      if (grazing && !(d <= 0.1)) continue;
      return {x, meas};
    }
  }
  std::vector<Check> checks(const Case& c) const { return measurement_checks(c.meas, c.x); }
};

/// The heading of a tilt-compensated body field; any body field (here unrelated to the state, as a
/// disturbed sample is) and any reference heading.
template <bool kYawOnly>
struct MagHeading {
  static std::string name() { return kYawOnly ? "MagHeadingYawOnly" : "MagHeadingFull"; }
  struct Case {
    AhrsModel::StateVector x;
    MagHeadingMeasurement<6, kAhrsPhi> meas;
  };
  Case draw(std::mt19937_64& rng) const {
    const AhrsModel::StateVector x = test::random_ahrs_state(rng);
    const Eigen::Vector3d body(test::uniform(rng, -40, 40), test::uniform(rng, -40, 40),
                               test::uniform(rng, -40, 40));
    const double z = test::uniform(rng, -3.0, 3.0);
    return {x, MagHeadingMeasurement<6, kAhrsPhi>(body, z, 1.0, 0, kYawOnly)};
  }
  std::vector<Check> checks(const Case& c) const {
    std::vector<Check> out = measurement_checks(c.meas, c.x);
    if (kYawOnly) {
      // yaw_only: dh/dx with the roll/pitch columns zeroed (mag_heading.hpp), the yaw column 1.
      out[0].expected.col(kAhrsPhi).setZero();
      out[0].expected.col(kAhrsTheta).setZero();
      EXPECT_EQ(out[0].model(0, kAhrsPsi), 1.0);
    }
    return out;
  }
};

// IR range: the exact ray to the first wall (yaw over +-pi, so the rays meet every wall), the
// thesis's small-angle form (6-34) (|psi| < 0.7: 5-4-2 limits yaw to 40 deg), both at generic
// states and, one case in four, at grazing incidence (|d_k| of the assigned wall in [0.01, 0.1],
// where the partials grow as 1/d_k^2). The held-wall model of the UKF's data association is
// the next traits type.
using Ir = IrRangeMeasurement<15, kNavX, kNavPhi>;

/// |d_k| of the wall the model uses at x (the ray's direction component on that wall's normal).
double incidence(const Ir& ir, const NavModel::StateVector& x) {
  if (ir.form() == IrModelForm::kSmallAngle) {
    const int k = static_cast<int>(ir.sensor()) / 2;
    constexpr int kAngleA[3] = {kNavTheta, kNavPhi, kNavPhi};
    constexpr int kAngleB[3] = {kNavPsi, kNavPsi, kNavTheta};
    return std::abs(std::cos(x(kAngleA[k])) * std::cos(x(kAngleB[k])));
  }
  const Eigen::Matrix3d R = math::dcm_from_euler(x(kNavPhi), x(kNavTheta), x(kNavPsi));
  return std::abs((R * math::ir_axis_body(ir.sensor()))(math::wall_axis(ir.assigned_wall(x))));
}

template <int kSensor, IrModelForm kForm>
struct IrRange {
  static std::string name() {
    static const char* const kSensorName[6] = {"X1", "X2", "Y1", "Y2", "Z1", "Z2"};
    return std::string(kSensorName[kSensor]) + (kForm == IrModelForm::kExact ? "_exact" : "_small_angle");
  }
  using Case = NavModel::StateVector;
  const FullSetup setup{};
  const Ir ir{setup.room, static_cast<math::IrSensor>(kSensor),
              setup.ir_offsets_body_m[static_cast<std::size_t>(kSensor)], kForm, 0.01, 0};
  mutable int drawn = 0;

  Case draw(std::mt19937_64& rng) const {
    const bool grazing = drawn++ % 4 == 3;
    const double max_psi = kForm == IrModelForm::kExact ? std::numbers::pi : 0.7;
    for (;;) {
      // Grazing rays need a large tilt (or yaw) and a sensor close to the wall it meets.
      const NavModel::StateVector x = grazing
                                          ? test::random_nav_state(rng, setup.room, 0.02, max_psi, 1.5)
                                          : test::random_nav_state(rng, setup.room, 0.3, max_psi);
      Eigen::Matrix<double, 1, 1> h = Eigen::Matrix<double, 1, 1>::Zero();
      Eigen::Matrix<double, 1, 15> H = Eigen::Matrix<double, 1, 15>::Zero();
      if (!ir.evaluate(x, h, H)) continue;
      const double d = incidence(ir, x);
      if (grazing && !(d <= 0.1)) continue;
      return x;
    }
  }
  std::vector<Check> checks(const Case& x) const { return measurement_checks(ir, x); }
};

/// The exact IR model held to a wall (IrRangeMeasurement::with_association, the UKF's data
/// association): the distance to that wall's plane whether or not the ray meets it first. Each
/// case a random sensor and a random wall the ray heads towards.
struct IrHeldWall {
  static std::string name() { return "IrHeldWall"; }
  struct Case {
    NavModel::StateVector x;
    Ir ir;
  };
  const FullSetup setup{};
  Case draw(std::mt19937_64& rng) const {
    for (;;) {
      const NavModel::StateVector x = test::random_nav_state(rng, setup.room, 0.3);
      const int s = static_cast<int>(test::uniform(rng, 0.0, 6.0));
      const Ir ir(setup.room, static_cast<math::IrSensor>(s), setup.ir_offsets_body_m[static_cast<std::size_t>(s)],
                  IrModelForm::kExact, 0.01, 0);
      const int wall = static_cast<int>(test::uniform(rng, 0.0, 6.0));
      if (wall == ir.association(x)) continue;  // a wall other than the first hit
      const Ir held = ir.with_association(wall);
      Eigen::Matrix<double, 1, 1> h = Eigen::Matrix<double, 1, 1>::Zero();
      Eigen::Matrix<double, 1, 15> H = Eigen::Matrix<double, 1, 15>::Zero();
      if (held.evaluate(x, h, H)) return {x, held};
    }
  }
  std::vector<Check> checks(const Case& c) const { return measurement_checks(c.ir, c.x); }
};

// ---------------------------------------------------------------------------------------------
// The suite.

using Models = ::testing::Types<
    NavProcess, AhrsProcess, MekfProcess, Mag<15, kNavPhi>, Mag<6, kAhrsPhi>, StaticAccel, GyroRest,
    MagHeading<false>, MagHeading<true>, ErrorStateAccel, ErrorStateHeading, NavMekfProcess, ErrorStateMagNav,
    ErrorStateIr<0>, ErrorStateIr<1>, ErrorStateIr<2>, ErrorStateIr<3>, ErrorStateIr<4>, ErrorStateIr<5>,
    IrRange<0, IrModelForm::kExact>, IrRange<1, IrModelForm::kExact>, IrRange<2, IrModelForm::kExact>,
    IrRange<3, IrModelForm::kExact>, IrRange<4, IrModelForm::kExact>, IrRange<5, IrModelForm::kExact>,
    IrRange<0, IrModelForm::kSmallAngle>, IrRange<1, IrModelForm::kSmallAngle>,
    IrRange<2, IrModelForm::kSmallAngle>, IrRange<3, IrModelForm::kSmallAngle>,
    IrRange<4, IrModelForm::kSmallAngle>, IrRange<5, IrModelForm::kSmallAngle>, IrHeldWall>;

struct ModelNames {
  template <typename T>
  static std::string GetName(int) {
    return T::name();
  }
};

template <class Traits>
class JacobianSuite : public ::testing::Test {};
TYPED_TEST_SUITE(JacobianSuite, Models, ModelNames);

/// A seed from the model's name (FNV-1a: the same on every standard library, unlike std::hash).
std::uint64_t seed_of(const std::string& name) {
  std::uint64_t h = 1469598103934665603ULL;
  for (const char ch : name) h = (h ^ static_cast<unsigned char>(ch)) * 1099511628211ULL;
  return h;
}

/// Runs every check of one kind over kSamples random cases and prints the worst scaled error of
/// each check.
template <class Traits>
void run_suite(Check::Kind kind, double tolerance) {
  const Traits traits;
  std::mt19937_64 rng(seed_of(Traits::name()));
  std::vector<std::pair<std::string, double>> worst;  // of the checks of this kind, in order
  for (int n = 0; n < kSamples; ++n) {
    const auto c = traits.draw(rng);
    std::size_t j = 0;
    for (const Check& k : traits.checks(c)) {
      if (k.kind != kind) continue;
      if (j == worst.size()) worst.emplace_back(k.name, 0.0);
      ASSERT_EQ(k.model.rows(), k.expected.rows()) << k.name;
      ASSERT_EQ(k.model.cols(), k.expected.cols()) << k.name;
      ASSERT_TRUE(k.model.allFinite()) << k.name << " at case " << n;
      const double e = scaled_error(k);
      worst[j].second = std::max(worst[j].second, e);
      ASSERT_LE(e, k.tolerance >= 0.0 ? k.tolerance : tolerance)
          << Traits::name() << ": " << k.name << " at case " << n << "\nmodel:\n" << k.model
          << "\nexpected:\n" << k.expected;
      ++j;
    }
  }
  ASSERT_FALSE(worst.empty()) << "no check of this kind";
  std::string line;
  for (const auto& [name, e] : worst) {
    char buf[32];
    std::snprintf(buf, sizeof buf, " %.1e", e);
    line += (line.empty() ? "" : ", ") + name + buf;
  }
  std::printf("[ figures  ] %s, worst over %d states: %s\n", Traits::name().c_str(), kSamples, line.c_str());
}

TYPED_TEST(JacobianSuite, AnalyticJacobiansMatchAutomaticDifferentiation) {
  run_suite<TypeParam>(Check::kJacobian, kJacobianTolerance);
}

TYPED_TEST(JacobianSuite, DoublePathMatchesTheTemplatedPrediction) {
  run_suite<TypeParam>(Check::kValue, kValueTolerance);
}

// What the draws must cover, so that the suite cannot pass by sampling an easy corner.
TEST(JacobianSuiteCoverage, ExactRaysMeetEveryKindOfWallAndGrazingCasesAreGrazing) {
  // Static: gcc 12 -O3 otherwise warns (falsely) that the held-wall optional inside may be used
  // uninitialised once this file's other models change its inlining.
  static const IrRange<0, IrModelForm::kExact> x1;
  static const IrRange<4, IrModelForm::kExact> z1;
  static const IrRange<2, IrModelForm::kSmallAngle> y1_thesis;
  std::mt19937_64 rng(11);
  std::array<bool, 6> seen{};
  int grazing = 0;
  for (int n = 0; n < kSamples; ++n) {
    const NavModel::StateVector a = x1.draw(rng);
    seen[static_cast<std::size_t>(x1.ir.assigned_wall(a))] = true;
    if (incidence(x1.ir, a) <= 0.1) ++grazing;
    seen[static_cast<std::size_t>(z1.ir.assigned_wall(z1.draw(rng)))] = true;
    if (incidence(y1_thesis.ir, y1_thesis.draw(rng)) <= 0.1) ++grazing;
  }
  // X1 with random yaw meets the four side walls; Z1 with a large tilt also the walls, not only
  // the floor.
  int walls = 0;
  for (bool b : seen) walls += b ? 1 : 0;
  EXPECT_GE(walls, 5);
  EXPECT_TRUE(seen[static_cast<std::size_t>(math::Wall::kFloor)]);
  EXPECT_GE(grazing, 2 * kSamples / 4);  // one draw in four of each is grazing
}

}  // namespace
}  // namespace quadnav::estimation
