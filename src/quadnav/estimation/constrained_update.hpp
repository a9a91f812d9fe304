#pragma once
// A scalar Kalman update whose gain is held to zero on two states (the tilt: roll/pitch of an
// Euler state, or dtheta_x,y of an error state): the heading-only magnetometer of the AHRS and of
// the error-state full filter, so that a disturbed field can turn the heading but never tilt the
// estimate (the AHRS's MagDisturbanceConfig::heading_only; docs/estimation.md).
//
// Rows of K are independent in the trace of the Joseph-form P+, so the other rows keep their
// optimal value P H^T / S and P+ below is exact for this gain; the held states' variances are
// unchanged. The whole H enters S (a tilt error's share of the heading is part of the
// innovation's variance). Counted in `stats` (the engine's ledger counts the 3-D kinds), gated by
// the engine's gate of `kind` with 1 dof.

#include <cmath>

#include <Eigen/Core>

#include "quadnav/estimation/ekf.hpp"

namespace quadnav::estimation {

template <class EngineT, class Meas>
UpdateResult update_holding_two_states(EngineT& engine, const Meas& meas, MeasurementStats& st, int kind,
                                       int first_held) {
  using State = typename EngineT::StateVector;
  using Covariance = typename EngineT::StateMatrix;
  constexpr int N = State::RowsAtCompileTime;
  UpdateResult result;
  result.dof = 1;
  Eigen::Matrix<double, 1, 1> h;
  Eigen::Matrix<double, 1, N> H;
  const State& x = engine.state();
  const Covariance& P = engine.covariance();
  if (!meas.evaluate(x, h, H) || !std::isfinite(h(0))) {
    ++st.invalid;
    return result;
  }
  const double r = meas.noise_variance()(0);
  const double y = meas.z()(0) - h(0);
  const State pht = P * H.transpose();
  const double s = H.dot(pht) + r;
  const double nis = y * y / s;
  result.nis = nis;
  result.innovation = Eigen::Matrix<double, 1, 1>::Constant(y);
  result.innovation_variance = Eigen::Matrix<double, 1, 1>::Constant(s);
  st.last_innovation = Eigen::Matrix<double, 1, 1>::Constant(y);
  st.last_nis = nis;
  st.last_dof = 1;
  st.nis_sum += nis;
  ++st.nis_count;
  if (engine.gate(kind).enabled && nis > engine.gate_threshold(kind, 1)) {
    ++st.rejected;
    result.status = UpdateStatus::kRejected;
    return result;
  }
  State k = pht / s;
  k(first_held) = 0.0;
  k(first_held + 1) = 0.0;
  Covariance ikh = Covariance::Identity();
  ikh.noalias() -= k * H;
  Covariance P_new = ikh * P * ikh.transpose();
  P_new.noalias() += r * k * k.transpose();
  P_new = 0.5 * (P_new + P_new.transpose());
  engine.reset(State(x + k * y), P_new);
  ++st.accepted;
  result.status = UpdateStatus::kAccepted;
  return result;
}

}  // namespace quadnav::estimation
