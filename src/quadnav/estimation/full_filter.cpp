#include "quadnav/estimation/full_filter.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "quadnav/estimation/constrained_update.hpp"
#include "quadnav/estimation/initialisation.hpp"
#include "quadnav/estimation/measurements/error_state_heading.hpp"
#include "quadnav/estimation/measurements/mag.hpp"
#include "quadnav/estimation/so3.hpp"
#include "quadnav/math/kinematics.hpp"
#include "quadnav/math/time.hpp"

namespace quadnav::estimation {

Eigen::Vector3d FullSetup::reference_ned() const {
  return unit_reference_field(mag_reference_ned, room, mag_inclination_rad, mag_declination_rad, "FullSetup");
}

NavModel::NoiseVector FullTuning::noise_psd() const {
  if (!(q_sample_period_s > 0.0)) throw std::invalid_argument("FullTuning: q_sample_period_s <= 0");
  NavModel::NoiseVector q;
  q << gyro_noise_var, gyro_bias_walk_var, acc_noise_var, acc_bias_walk_var;  // (6-32) order
  if (!(q.array() >= 0.0).all() || !q.allFinite()) {
    throw std::invalid_argument("FullTuning: Q entries must be finite and >= 0");
  }
  return q * q_sample_period_s;
}

namespace {

std::variant<FullFilter::Engine, FullFilter::UnscentedEngine> make_engine(const FullSetup& setup,
                                                                          const FullTuning& tuning) {
  NavModel model(tuning.noise_psd(), setup.gravity_m_s2);
  if (tuning.engine == FilterEngine::kUkf) {
    return FullFilter::UnscentedEngine(std::move(model), tuning.ekf, tuning.ukf);
  }
  return FullFilter::Engine(std::move(model), tuning.ekf);
}

// The error-state engine of formulation mekf: the same choice of engine, on NavMekfModel.
std::variant<FullFilter::ErrorStateEngine, FullFilter::ErrorStateUnscentedEngine> make_error_state_engine(
    const FullTuning& tuning) {
  NavMekfModel model(tuning.noise_psd());
  if (tuning.engine == FilterEngine::kUkf) {
    return FullFilter::ErrorStateUnscentedEngine(std::move(model), tuning.ekf, tuning.ukf);
  }
  return FullFilter::ErrorStateEngine(std::move(model), tuning.ekf);
}

// The first-order map of an Euler-state error (6-29) at x to the error state of
// nav_mekf_model.hpp: dp = dp, dlambda = dlambda, dtheta = R B(phi, theta) d eta (so3.hpp), and from
// v = R u with R_true = Exp(dtheta) R, dv = R du - [v x] dtheta.
FullFilter::Covariance error_from_euler(const FullFilter::State& x) {
  const Eigen::Vector3d euler = x.segment<3>(kNavPhi);
  const Eigen::Matrix3d R = math::dcm_from_euler(euler);
  const Eigen::Matrix3d to_rotation = rotation_error_from_euler_error(euler);
  FullFilter::Covariance T = FullFilter::Covariance::Identity();
  T.block<3, 3>(kNavU, kNavU) = R;
  T.block<3, 3>(kNavU, kNavPhi) = -math::skew(Eigen::Vector3d(R * x.segment<3>(kNavU))) * to_rotation;
  T.block<3, 3>(kNavPhi, kNavPhi) = to_rotation;
  return T;
}

}  // namespace

FullFilter::FullFilter(const FullSetup& setup, const FullTuning& tuning)
    : setup_(setup), tuning_(tuning), m_ned_(setup.reference_ned()), engine_(make_engine(setup, tuning)) {
  EngineCore<NavModel, kFullKinds>& core = mutable_core();
  core.set_gate(kFullMag, tuning.mag_gate);
  for (int s = 0; s < 6; ++s) core.set_gate(ir_kind(s), tuning.ir_gates[static_cast<std::size_t>(s)]);
  if (tuning.formulation == FullFormulation::kMekf) {
    if (tuning.ir_form != IrModelForm::kExact) {
      throw std::invalid_argument("FullTuning: formulation mekf needs ir_form exact (the small-angle form (6-34) is "
                                  "written in Euler angles)");
    }
    if (!(tuning.mag_heading_var_rad2 > 0.0) || !std::isfinite(tuning.mag_heading_var_rad2)) {
      throw std::invalid_argument("FullTuning: mag_heading_var_rad2 must be finite and > 0");
    }
    mekf_.emplace(make_error_state_engine(tuning));
    ErrorStateCore& error_core = mutable_error_state_core();
    error_core.set_gate(kFullMag, tuning.mag_gate);
    for (int s = 0; s < 6; ++s) error_core.set_gate(ir_kind(s), tuning.ir_gates[static_cast<std::size_t>(s)]);
  } else if (tuning.mag_heading_only || tuning.gyro_scale_sigma != 0.0 || tuning.acc_scale_sigma != 0.0) {
    throw std::invalid_argument("FullTuning: mag_heading_only, gyro_scale_sigma and acc_scale_sigma are options of "
                                "formulation mekf");
  }
  for (const double s : {tuning.gyro_scale_sigma, tuning.acc_scale_sigma}) {
    if (!(s >= 0.0) || !std::isfinite(s)) {
      throw std::invalid_argument("FullTuning: gyro_scale_sigma and acc_scale_sigma must be finite and >= 0");
    }
  }
}

const EngineCore<NavModel, kFullKinds>& FullFilter::core() const {
  if (mekf_) throw std::logic_error("FullFilter::core: this filter runs the error-state engine");
  return std::visit([](const auto& e) -> const EngineCore<NavModel, kFullKinds>& { return e; }, engine_);
}

EngineCore<NavModel, kFullKinds>& FullFilter::mutable_core() {
  return std::visit([](auto& e) -> EngineCore<NavModel, kFullKinds>& { return e; }, engine_);
}

const FullFilter::ErrorStateCore& FullFilter::error_state_core() const {
  if (!mekf_) throw std::logic_error("FullFilter::error_state_core: this filter runs the Euler formulation");
  return std::visit([](const auto& e) -> const ErrorStateCore& { return e; }, *mekf_);
}

FullFilter::ErrorStateCore& FullFilter::mutable_error_state_core() {
  return std::visit([](auto& e) -> ErrorStateCore& { return e; }, *mekf_);
}

const FullFilter::ErrorStateEngine& FullFilter::error_state_engine() const {
  if (!mekf_) throw std::logic_error("FullFilter::error_state_engine: this filter runs the Euler formulation");
  const ErrorStateEngine* e = std::get_if<ErrorStateEngine>(&*mekf_);
  if (e == nullptr) throw std::logic_error("FullFilter::error_state_engine: this filter runs the unscented engine");
  return *e;
}

const FullFilter::ErrorStateUnscentedEngine& FullFilter::error_state_unscented_engine() const {
  if (!mekf_) throw std::logic_error("FullFilter::error_state_unscented_engine: this filter runs the Euler formulation");
  const ErrorStateUnscentedEngine* e = std::get_if<ErrorStateUnscentedEngine>(&*mekf_);
  if (e == nullptr) throw std::logic_error("FullFilter::error_state_unscented_engine: this filter runs the EKF engine");
  return *e;
}

NavModel::NoiseVector FullFilter::noise_psd() const {
  return mekf_ ? error_state_core().model().noise_psd() : core().model().noise_psd();
}

void FullFilter::set_noise_psd(const NavModel::NoiseVector& psd) {
  if (mekf_) {
    mutable_error_state_core().mutable_model().set_noise_psd(psd);
  } else {
    mutable_core().mutable_model().set_noise_psd(psd);
  }
}

Eigen::Quaterniond FullFilter::attitude() const {
  return mekf_ ? q_nominal_ : math::quat_from_euler(Eigen::Vector3d(state().segment<3>(kNavPhi)));
}

Eigen::Vector3d FullFilter::velocity_ned() const {
  if (mekf_) return v_nominal_;
  return math::dcm_from_euler(Eigen::Vector3d(state().segment<3>(kNavPhi))) * state().segment<3>(kNavU);
}

FullFilter::Covariance FullFilter::error_covariance() const {
  if (mekf_) return error_state_core().covariance();
  const Covariance T = error_from_euler(state());
  Covariance P = T * covariance() * T.transpose();
  math::symmetrise(P);
  return P;
}

const FullFilter::State& FullFilter::state() const {
  if (!mekf_) return core().state();
  if (view_stale_) refresh_euler_view();
  return euler_state_;
}

const FullFilter::Covariance& FullFilter::covariance() const {
  if (!mekf_) return core().covariance();
  if (view_stale_) refresh_euler_view();
  return euler_covariance_;
}

void euler_view_of_error_state(const Eigen::Vector3d& p_ned, const Eigen::Vector3d& v_ned, const Eigen::Vector3d& acc_bias,
                               const Eigen::Quaterniond& q_ned_body, const Eigen::Vector3d& gyro_bias,
                               const NavModel::StateMatrix& P_error, NavModel::StateVector& x, NavModel::StateMatrix& P) {
  const Eigen::Matrix3d R = q_ned_body.toRotationMatrix();
  const Eigen::Vector3d euler = math::euler_from_quat(q_ned_body);
  x << p_ned, R.transpose() * v_ned, acc_bias, euler, gyro_bias;
  // The inverse of error_from_euler: u = R^T v with R_true = Exp(dtheta) R gives du = R^T dv +
  // R^T [v x] dtheta; d eta = E(phi, theta) R^T dtheta (so3.hpp).
  NavModel::StateMatrix T = NavModel::StateMatrix::Identity();
  T.block<3, 3>(kNavU, kNavU) = R.transpose();
  T.block<3, 3>(kNavU, kNavPhi) = R.transpose() * math::skew(v_ned);
  T.block<3, 3>(kNavPhi, kNavPhi) = euler_error_from_rotation_error(euler, R);
  P = T * P_error * T.transpose();
  math::symmetrise(P);
}

void FullFilter::refresh_euler_view() const {
  euler_view_of_error_state(p_nominal_, v_nominal_, acc_bias_nominal_, q_nominal_, gyro_bias_nominal_,
                            error_state_core().covariance(), euler_state_, euler_covariance_);
  view_stale_ = false;
}

void FullFilter::inject_error() {
  ErrorStateCore& error_core = mutable_error_state_core();
  const NavMekfModel::StateVector dx = error_core.state();
  // The true state of nav_mekf_model.hpp: p + dp, v + dv, lambda + dlambda, Exp(dtheta) R. P is
  // kept: the reset Jacobian differs from I by I - [dtheta / 2 x] on the attitude (Sola 2017,
  // sec. 7.2), a second-order term in the error, as the error-state AHRS (ahrs_filter.cpp).
  p_nominal_ += dx.segment<3>(kNavX);
  v_nominal_ += dx.segment<3>(kNavU);
  acc_bias_nominal_ += dx.segment<3>(kNavBiasAx);
  q_nominal_ = (quaternion_from_vector(dx.segment<3>(kNavPhi)) * q_nominal_).normalized();
  gyro_bias_nominal_ += dx.segment<3>(kNavBiasP);
  error_core.reset(NavMekfModel::StateVector::Zero(), error_core.covariance());
  view_stale_ = true;
}

const FullFilter::Engine& FullFilter::engine() const {
  if (mekf_) throw std::logic_error("FullFilter::engine: this filter runs the error-state engine");
  const Engine* e = std::get_if<Engine>(&engine_);
  if (e == nullptr) throw std::logic_error("FullFilter::engine: this filter runs the unscented engine");
  return *e;
}

const FullFilter::UnscentedEngine& FullFilter::unscented_engine() const {
  if (mekf_) throw std::logic_error("FullFilter::unscented_engine: this filter runs the error-state engine");
  const UnscentedEngine* e = std::get_if<UnscentedEngine>(&engine_);
  if (e == nullptr) throw std::logic_error("FullFilter::unscented_engine: this filter runs the EKF engine");
  return *e;
}

void FullFilter::initialise(std::uint64_t time_us, const State& x, const Covariance& P) {
  if (mekf_) {
    detail::check_reset(x, P, "FullFilter");
    q_nominal_ = math::quat_from_euler(Eigen::Vector3d(x.segment<3>(kNavPhi)));
    p_nominal_ = x.segment<3>(kNavX);
    v_nominal_ = q_nominal_.toRotationMatrix() * x.segment<3>(kNavU);
    acc_bias_nominal_ = x.segment<3>(kNavBiasAx);
    gyro_bias_nominal_ = x.segment<3>(kNavBiasP);
    const Covariance T = error_from_euler(x);
    Covariance P_error = T * P * T.transpose();
    math::symmetrise(P_error);
    mutable_error_state_core().reset(NavMekfModel::StateVector::Zero(), P_error);
    view_stale_ = true;
  } else {
    mutable_core().reset(x, P);
  }
  last_time_us_ = time_us;
  ++initialisations_;
  initial_position_counts_ = {0, 0, 0};
}

void FullFilter::reset_position_axis(int axis, double value_m, double sigma_m) {
  if (axis < 0 || axis > 2) throw std::invalid_argument("FullFilter::reset_position_axis: axis must be 0, 1 or 2");
  if (!mekf_) {
    mutable_core().reset_entry(kNavX + axis, value_m, sigma_m, "FullFilter::reset_position_axis");
    return;
  }
  mutable_error_state_core().reset_entry(kNavX + axis, 0.0, sigma_m, "FullFilter::reset_position_axis");
  p_nominal_(axis) = value_m;
  view_stale_ = true;
}

void FullFilter::reset_yaw(double psi_rad, double sigma_rad) {
  if (!mekf_) {
    mutable_core().reset_entry(kNavPsi, psi_rad, sigma_rad, "FullFilter::reset_yaw");
    return;
  }
  // As the error-state AHRS: a turn about the earth's vertical changes psi by its angle
  // (R = Rz(psi) Ry Rx, (3-5)), and its error is dtheta_z. The NED velocity is kept (the ranges
  // measure it in the room frame, whatever the heading).
  mutable_error_state_core().reset_entry(kNavPsi, 0.0, sigma_rad, "FullFilter::reset_yaw");
  const double turn = math::wrap_pi(psi_rad - state()(kNavPsi));
  q_nominal_ = (Eigen::Quaterniond(Eigen::AngleAxisd(turn, Eigen::Vector3d::UnitZ())) * q_nominal_).normalized();
  view_stale_ = true;
}

HeadingReset FullFilter::reset_yaw_to_mag(const Eigen::Vector3d& mag_body) {
  const Covariance& P = covariance();
  const double tilt_sigma = std::sqrt(std::max(P(kNavPhi, kNavPhi), P(kNavTheta, kNavTheta)));
  const HeadingReset h = heading_from_mag(mag_body, state().segment<3>(kNavPhi), tilt_sigma, m_ned_,
                                          tuning_.mag_var.maxCoeff(), tuning_.initial_sigma_min_yaw_rad);
  reset_yaw(h.psi_rad, h.sigma_rad);
  return h;
}

void FullFilter::initialise_from_samples(std::uint64_t time_us, const Eigen::Vector3d& acc_m_s2,
                                         const Eigen::Vector3d& mag_body, const Ranges& ranges_m,
                                         int n_samples) {
  if (n_samples < 1) throw std::invalid_argument("FullFilter: n_samples must be >= 1");
  const Eigen::Vector3d mag_unit = mag_body / mag_body.norm();
  // The initialisation map: [euler, position] from the averaged samples.
  std::array<int, 3> counts{};
  const auto init_map = [&](const Eigen::Vector3d& f, const Eigen::Vector3d& m, const Ranges& r) {
    const Eigen::Vector2d rp = roll_pitch_from_accel(f);
    const double psi = yaw_from_mag(m, rp(0), rp(1), m_ned_);
    const Eigen::Vector3d euler(rp(0), rp(1), psi);
    Eigen::Matrix<double, 6, 1> out;
    out << euler, position_from_ranges(setup_.room, euler, r, setup_.ir_offsets_body_m, counts);
    return out;
  };
  const Eigen::Matrix<double, 6, 1> x0 = init_map(acc_m_s2, mag_unit, ranges_m);
  const std::array<int, 3> axis_counts = counts;
  State x = State::Zero();
  x.segment<3>(kNavPhi) = x0.head<3>();
  x.segment<3>(kNavX) = x0.tail<3>();

  // Jacobian of the map w.r.t. its inputs [f, m, ranges] by central differences (smooth, once).
  Eigen::Matrix<double, 6, 12> J = Eigen::Matrix<double, 6, 12>::Zero();
  for (int i = 0; i < 12; ++i) {
    if (i >= 6 && !ranges_m[static_cast<std::size_t>(i - 6)]) continue;
    Eigen::Vector3d fp = acc_m_s2, fm = acc_m_s2, mp = mag_unit, mm = mag_unit;
    Ranges rp = ranges_m, rm = ranges_m;
    double h = 0.0;
    if (i < 3) {
      h = 1e-5 * acc_m_s2.norm();
      fp(i) += h;
      fm(i) -= h;
    } else if (i < 6) {
      h = 1e-6;
      mp(i - 3) += h;
      mm(i - 3) -= h;
    } else {
      const auto s = static_cast<std::size_t>(i - 6);
      h = 1e-6 * std::max(1.0, std::abs(*ranges_m[s]));
      *rp[s] += h;
      *rm[s] -= h;
    }
    const Eigen::Matrix<double, 6, 1> d = init_map(fp, mp, rp) - init_map(fm, mm, rm);
    J.col(i) = d / (2.0 * h);
  }
  // Error sources (estimate - truth): the accelerometer bias b (also the bias state's error -b),
  // the averaged acc, mag and range noise; the attitude from the accelerometer carries b / g, so
  // the tilt and the acc-bias errors are correlated (-J_f Sigma_b), not independent.
  const double n = n_samples;
  const double var_b = tuning_.initial_sigma_acc_bias_m_s2 * tuning_.initial_sigma_acc_bias_m_s2;
  Eigen::Matrix<double, 12, 1> source_var;
  source_var.head<3>() = Eigen::Vector3d::Constant(var_b) + tuning_.acc_noise_var / n;
  source_var.segment<3>(3) = tuning_.mag_var / n;
  for (std::size_t s = 0; s < 6; ++s) source_var(6 + static_cast<Eigen::Index>(s)) = tuning_.ir_var_m2[s] / n;
  const Eigen::Matrix<double, 6, 6> P_map = J * source_var.asDiagonal() * J.transpose();

  constexpr int kMap[6] = {kNavPhi, kNavTheta, kNavPsi, kNavX, kNavY, kNavZ};
  Covariance P = Covariance::Zero();
  for (int a = 0; a < 6; ++a) {
    for (int b = 0; b < 6; ++b) P(kMap[a], kMap[b]) = P_map(a, b);
    for (int k = 0; k < 3; ++k) P(kMap[a], kNavBiasAx + k) = -J(a, k) * var_b;
    for (int k = 0; k < 3; ++k) P(kNavBiasAx + k, kMap[a]) = -J(a, k) * var_b;
  }
  // Floors for what the map does not see (not quite at rest, mounting): independent.
  P(kNavPsi, kNavPsi) += tuning_.initial_sigma_min_yaw_rad * tuning_.initial_sigma_min_yaw_rad;
  const double room_size[3] = {setup_.room.x_room_m, setup_.room.y_room_m, setup_.room.z_room_m};
  for (int k = 0; k < 3; ++k) {
    // Without a range: uniform over the room, size / sqrt(12).
    const double floor = axis_counts[static_cast<std::size_t>(k)] > 0
                             ? tuning_.initial_sigma_min_position_m
                             : room_size[k] / std::sqrt(12.0);
    P(kNavX + k, kNavX + k) += floor * floor;
  }
  for (int i = kNavU; i <= kNavW; ++i) {
    P(i, i) = tuning_.initial_sigma_velocity_m_s * tuning_.initial_sigma_velocity_m_s;
  }
  for (int i = kNavBiasAx; i <= kNavBiasAz; ++i) P(i, i) = var_b;
  for (int i = kNavBiasP; i <= kNavBiasR; ++i) {
    P(i, i) = tuning_.initial_sigma_gyro_bias_rad_s * tuning_.initial_sigma_gyro_bias_rad_s;
  }
  initialise(time_us, x, P);
  initial_position_counts_ = axis_counts;
}

void FullFilter::predict(std::uint64_t time_us, const Eigen::Vector3d& gyro_rad_s,
                         const Eigen::Vector3d& acc_m_s2) {
  if (!last_time_us_) throw std::logic_error("FullFilter::predict before initialise");
  if (time_us < *last_time_us_) {
    throw std::invalid_argument("FullFilter::predict: time went backwards (" +
                                std::to_string(time_us) + " us < " +
                                std::to_string(*last_time_us_) + " us)");
  }
  if (time_us == *last_time_us_) return;
  const double dt = math::to_seconds(time_us - *last_time_us_);
  NavModel::InputVector u;
  u << gyro_rad_s, acc_m_s2;  // (6-31)
  if (mekf_) {
    const Eigen::Vector3d rate = gyro_rad_s - gyro_bias_nominal_;  // (5-2)
    const Eigen::Vector3d force = acc_m_s2 - acc_bias_nominal_;   // (5-5)
    // F and G at the step's mid-point attitude; the nominal turns by rate dt about the body axis
    // (exact for the rate held over the step), and the specific force, rotated by the mid-point
    // attitude, is integrated into v and p with the input held (6-10).
    const Eigen::Matrix3d R_mid = (q_nominal_ * quaternion_from_vector(0.5 * dt * rate)).toRotationMatrix();
    NavMekfModel& model = mutable_error_state_core().mutable_model();
    model.set_nominal(R_mid, force);
    const auto predict_error = [&] { std::visit([&](auto& e) { e.predict(u, dt); }, *mekf_); };
    if (tuning_.gyro_scale_sigma > 0.0 || tuning_.acc_scale_sigma > 0.0) {
      // Scale factor and misalignment: rate and force errors of sigma |omega| and sigma |f| per
      // sample, on top of this step's white noise (FullTuning::gyro_scale_sigma; predict_guarded may
      // have raised it), for this step only.
      const double sg = tuning_.gyro_scale_sigma * rate.norm();
      const double sa = tuning_.acc_scale_sigma * force.norm();
      const NavModel::NoiseVector base = model.noise_psd();
      NavModel::NoiseVector q = base;
      q.segment<3>(kNavNoiseGyro).array() += sg * sg * tuning_.q_sample_period_s;
      q.segment<3>(kNavNoiseAcc).array() += sa * sa * tuning_.q_sample_period_s;
      model.set_noise_psd(q);
      try {
        predict_error();
      } catch (...) {
        model.set_noise_psd(base);
        throw;
      }
      model.set_noise_psd(base);
    } else {
      predict_error();
    }
    const Eigen::Vector3d a = R_mid * force + math::gravity_ned(setup_.gravity_m_s2);
    p_nominal_ += dt * v_nominal_ + 0.5 * dt * dt * a;
    v_nominal_ += dt * a;
    q_nominal_ = (q_nominal_ * quaternion_from_vector(dt * rate)).normalized();
    view_stale_ = true;
    // The EKF's error mean stays exactly 0 (f(0, u, 0) = 0). The unscented one does not: the mean
    // of Exp(dtheta) R f over the sigma points is R f shortened by the attitude's spread (second
    // order, nav_mekf_model.hpp), so it moves into the nominal as after an update, and every
    // update and the next prediction start from a zero error again.
    if (error_state_core().state() != NavMekfModel::StateVector::Zero()) inject_error();
  } else {
    std::visit([&](auto& e) { e.predict(u, dt); }, engine_);
  }
  last_time_us_ = time_us;
}

UpdateResult FullFilter::update_mag(const Eigen::Vector3d& mag_body) {
  const double n = mag_body.norm();
  const Eigen::Vector3d z = n > 0.0 ? Eigen::Vector3d(mag_body / n)
                                    : Eigen::Vector3d::Constant(std::nan(""));
  if (mekf_ && tuning_.mag_heading_only) {
    // A zero or non-finite sample has no heading: counted as invalid by the measurement.
    const ErrorStateHeadingMeasurement<15, kNavPhi> meas(mag_body, q_nominal_.toRotationMatrix(), m_ned_,
                                                         tuning_.mag_heading_var_rad2, kFullMag);
    static_assert(kNavTheta == kNavPhi + 1, "the tilt errors dtheta_x,y are adjacent");
    const UpdateResult r =
        update_holding_two_states(mutable_error_state_core(), meas, heading_stats_, kFullMag, kNavPhi);
    if (r.status == UpdateStatus::kAccepted) inject_error();
    return r;
  }
  if (mekf_) {
    const FullErrorStateMagMeasurement meas(q_nominal_.toRotationMatrix(), m_ned_, tuning_.mag_var, kFullMag);
    const UpdateResult r = std::visit([&](auto& e) { return e.update(meas, z); }, *mekf_);
    if (r.status == UpdateStatus::kAccepted) inject_error();
    return r;
  }
  const FullMagMeasurement meas(m_ned_, tuning_.mag_var, kFullMag);
  return std::visit([&](auto& e) { return e.update(meas, z); }, engine_);
}

FullIrMeasurement FullFilter::ir_measurement(int sensor_index) const {
  if (sensor_index < 0 || sensor_index >= 6) {
    throw std::out_of_range("IR sensor index must be 0..5 (X1, X2, Y1, Y2, Z1, Z2), got " +
                            std::to_string(sensor_index));
  }
  const auto s = static_cast<std::size_t>(sensor_index);
  return {setup_.room, static_cast<math::IrSensor>(sensor_index), setup_.ir_offsets_body_m[s],
          tuning_.ir_form, tuning_.ir_var_m2[s], ir_kind(sensor_index)};
}

UpdateResult FullFilter::update_ir(int sensor_index, double range_m) {
  const auto meas = ir_measurement(sensor_index);
  const Eigen::Matrix<double, 1, 1> z(range_m);
  if (mekf_) {
    const auto s = static_cast<std::size_t>(sensor_index);  // checked by ir_measurement
    const FullErrorStateIrMeasurement error_meas(setup_.room, static_cast<math::IrSensor>(sensor_index),
                                                 setup_.ir_offsets_body_m[s], p_nominal_,
                                                 q_nominal_.toRotationMatrix(), tuning_.ir_var_m2[s],
                                                 ir_kind(sensor_index));
    const UpdateResult r = std::visit([&](auto& e) { return e.update(error_meas, z); }, *mekf_);
    if (r.status == UpdateStatus::kAccepted) inject_error();
    return r;
  }
  return std::visit([&](auto& e) { return e.update(meas, z); }, engine_);
}

void FullFilter::predict_guarded(std::uint64_t time_us, std::uint64_t imu_time_us, const Eigen::Vector3d& gyro_rad_s,
                                 const Eigen::Vector3d& acc_m_s2) {
  const ImuGuardConfig& g = tuning_.imu_guard;
  if (!g.enabled) {
    predict(time_us, gyro_rad_s, acc_m_s2);
    return;
  }
  const bool new_sample = !guard_sample_us_ || *guard_sample_us_ != imu_time_us;
  if (new_sample) {
    guard_sample_us_ = imu_time_us;
    const bool beyond = (gyro_rad_s.array().abs() > g.reject_fraction * g.gyro_limit_rad_s).any() ||
                        (acc_m_s2.array().abs() > g.reject_fraction * g.acc_limit_m_s2).any();
    if (gyro_rad_s.allFinite() && acc_m_s2.allFinite() && beyond) {
      ++imu_counters_.beyond_limit_imu;  // rejected: the last good sample stays held
    } else if (gyro_rad_s.allFinite() && acc_m_s2.allFinite()) {
      good_gyro_ = gyro_rad_s;
      good_acc_ = acc_m_s2;
      guard_clipped_ = {};
      bool gyro_clip = false, acc_clip = false;
      for (int k = 0; k < 3; ++k) {
        const auto i = static_cast<std::size_t>(k);
        guard_clipped_[i] = g.gyro_clipped(gyro_rad_s(k));
        guard_clipped_[3 + i] = g.acc_clipped(acc_m_s2(k));
        gyro_clip = gyro_clip || guard_clipped_[i];
        acc_clip = acc_clip || guard_clipped_[3 + i];
      }
      imu_counters_.gyro_clipped += gyro_clip ? 1u : 0u;
      imu_counters_.acc_clipped += acc_clip ? 1u : 0u;
    } else {
      ++imu_counters_.nonfinite_imu;  // dropped: the last good sample stays held
    }
  }
  if (!good_gyro_ || !good_acc_) return;  // nothing good to integrate yet; the next step spans it
  if (!last_time_us_) throw std::logic_error("FullFilter::predict before initialise");
  // Gap: the held sample is older than gap_periods nominal periods at the end of this step.
  const double period_s = g.nominal_period_s > 0.0 ? g.nominal_period_s : 0.01;  // A-1 dt
  const double age_s = time_us > imu_time_us ? math::to_seconds(time_us - imu_time_us) : 0.0;
  const bool gap = age_s > g.gap_periods * period_s;
  if (gap) {
    if (!guard_gap_us_ || *guard_gap_us_ != imu_time_us) ++imu_counters_.gaps;
    guard_gap_us_ = imu_time_us;
    imu_counters_.max_gap_s = std::max(imu_counters_.max_gap_s, age_s);
  }
  const bool clipped = std::find(guard_clipped_.begin(), guard_clipped_.end(), true) != guard_clipped_.end();
  if (!gap && !clipped) {
    predict(time_us, *good_gyro_, *good_acc_);
    return;
  }
  const NavModel::NoiseVector base = noise_psd();
  NavModel::NoiseVector q = base;
  for (int k = 0; k < 3; ++k) {
    if (guard_clipped_[static_cast<std::size_t>(k)]) {
      q(kNavNoiseGyro + k) = std::max(q(kNavNoiseGyro + k), g.clipped_gyro_var * tuning_.q_sample_period_s);
    }
    if (guard_clipped_[3 + static_cast<std::size_t>(k)]) {
      q(kNavNoiseAcc + k) = std::max(q(kNavNoiseAcc + k), g.clipped_acc_var * tuning_.q_sample_period_s);
    }
  }
  if (gap) q *= g.gap_q_scale;
  set_noise_psd(q);
  try {
    predict(time_us, *good_gyro_, *good_acc_);
  } catch (...) {
    set_noise_psd(base);
    throw;
  }
  set_noise_psd(base);
}

}  // namespace quadnav::estimation
