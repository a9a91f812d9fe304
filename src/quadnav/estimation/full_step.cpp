#include "quadnav/estimation/full_step.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "quadnav/estimation/initialisation.hpp"
#include "quadnav/math/time.hpp"

namespace quadnav::estimation {

FullStepper::FullStepper(FullFilter& filter, const FaultHandlingConfig& faults, IrMask ir, GyroHold hold)
    : filter_(filter), config_(faults), hold_(hold), ir_(ir), supervisor_(faults.supervisor, filter.setup().room),
      validity_(faults.validity, filter.setup().room), mag_timeout_(faults.mag_fusion_timeout_s) {}

void FullStepper::remember_imu(const records::SensorSample& sample) {
  if (sample.gyro_rad_s) last_gyro_ = sample.gyro_rad_s;
  if (sample.acc_m_s2) last_acc_ = sample.acc_m_s2;
  if (sample.gyro_rad_s || sample.acc_m_s2) last_imu_us_ = sample.time_us;
}

void FullStepper::hold(const records::SensorSample& sample) { remember_imu(sample); }

GroupView FullStepper::view() const {
  const FullFilter::State& x = filter_.state();
  const Eigen::Matrix<double, NavModel::kStates, 1> var = filter_.covariance().diagonal().cwiseMax(0.0);
  GroupView v;
  v.finite = x.allFinite() && var.allFinite();
  v.position_ned_m = x.segment<3>(kNavX);
  v.position_sigma_m = var.segment<3>(kNavX).cwiseSqrt();
  v.velocity_sigma_m_s = var.segment<3>(kNavU).cwiseSqrt();
  v.attitude_sigma_rad = var.segment<3>(kNavPhi).cwiseSqrt();
  return v;
}

Validity FullStepper::update_validity(std::uint64_t time_us) {
  const Validity v = validity_.update(time_us, view());
  const auto& ev = validity_.events();
  events_.insert(events_.end(), ev.begin() + static_cast<std::ptrdiff_t>(validity_events_seen_), ev.end());
  validity_events_seen_ = ev.size();
  return v;
}

FullStepResult FullStepper::step(const records::SensorSample& r) {
  FullStepResult out;
  // A sample older than the filter (a time jump back in the log) cannot be used.
  if (const auto t = filter_.time_us(); t && r.time_us < *t) {
    ++time_backwards_;
    out.validity = validity_.last();
    return out;
  }
  out.used = true;
  const double t_s = math::to_seconds(r.time_us);
  // A (re-)initialisation since the last step (the caller's or a reset): the validity clock restarts.
  const auto restart_validity = [&] {
    seen_initialisations_ = filter_.initialisations();
    const std::array<int, 3>& c = filter_.initial_position_counts();
    validity_.start(*filter_.time_us(), {c[0] > 0, c[1] > 0, c[2] > 0});
    rejected_since_us_ = {kNever, kNever, kNever};
    mag_timeout_.restart();
  };
  if (filter_.initialisations() != seen_initialisations_) restart_validity();

  // An IMU gap beyond the limit ends dead reckoning: nothing is integrated across it.
  if (!reinit_at_us_ && last_gyro_ && last_acc_ && r.time_us > last_imu_us_ &&
      math::to_seconds(r.time_us - last_imu_us_) > config_.dead_reckoning_gap_s) {
    ++dead_reckoning_ends_;
    char why[160];
    std::snprintf(why, sizeof why, "IMU gap of %.3g s (limit %.3g s): dead reckoning ended until re-initialised",
                  math::to_seconds(r.time_us - last_imu_us_), config_.dead_reckoning_gap_s);
    validity_.end_dead_reckoning(r.time_us, why);
    events_.push_back({t_s, "dead_reckoning_ended", why});
    reinit_at_us_ = r.time_us + math::duration_us(config_.supervisor.reinit_window_s);
  }
  if (reinit_at_us_) {
    // Collect the measurements after the gap; re-initialise from them once the window is full
    // and the IMU is back.
    supervisor_.add_measurements(r.time_us, r.acc_m_s2, r.mag, r.ir_m);
    const bool imu = r.gyro_rad_s || r.acc_m_s2;
    remember_imu(r);
    if (r.time_us >= *reinit_at_us_ && imu) {
      if (auto ev = supervisor_.reinitialise(r.time_us, filter_, ir_, "dead_reckoning_ended")) {
        events_.push_back({ev->t_s, "reinitialised", "from the measurements after the IMU gap"});
        out.reset = std::move(ev);
        reinit_at_us_.reset();
        restart_validity();
      }
    }
    out.validity = update_validity(r.time_us);
    return out;
  }

  // Propagate to this sample's time with the last IMU sample held (6-10), or with this sample's own
  // where it is the rate and force over the step ending here (GyroHold); the guard handles clipped
  // axes, gaps and non-finite samples (FullTuning::imu_guard).
  if (hold_ == GyroHold::kCurrent) remember_imu(r);
  if (last_gyro_ && last_acc_) filter_.predict_guarded(r.time_us, last_imu_us_, *last_gyro_, *last_acc_);
  if (r.mag) {
    out.updates[kFullMag] = filter_.update_mag(*r.mag);
    supervisor_.add_nis(kFullMag, r.time_us, out.updates[kFullMag]->nis, 3);
    if (out.updates[kFullMag]->status == UpdateStatus::kAccepted) validity_.mag_accepted(r.time_us);
    if (out.updates[kFullMag]->status == UpdateStatus::kRejected) validity_.mag_rejected(r.time_us);
    if (const auto rejected_s = mag_timeout_.due(r.time_us, *out.updates[kFullMag], validity_.tilt_valid())) {
      events_.push_back(mag_timeout_.reset_made(r.time_us, *rejected_s, filter_.reset_yaw_to_mag(*r.mag)));
      validity_.mag_accepted(r.time_us);
    }
  }
  for (int i = 0; i < math::kIrSensorCount; ++i) {
    const std::optional<double>& z = r.ir_m[static_cast<std::size_t>(i)];
    if (!z || !((ir_ >> i) & 1u)) continue;
    if (!(*z >= config_.ir_min_m && *z <= config_.ir_max_m)) {
      ++ir_out_of_range_;  // implausible: not applied
      out.ir_out_of_range[static_cast<std::size_t>(i)] = true;
      continue;
    }
    const auto kind = static_cast<std::size_t>(ir_kind(i));
    out.updates[kind] = filter_.update_ir(i, *z);
    supervisor_.add_nis(ir_kind(i), r.time_us, out.updates[kind]->nis, 1);
    const int axis = math::wall_axis(ir_own_wall(static_cast<math::IrSensor>(i)));
    if (out.updates[kind]->status == UpdateStatus::kAccepted) validity_.range_accepted(r.time_us, axis);
    if (out.updates[kind]->status == UpdateStatus::kRejected) validity_.range_rejected(r.time_us, axis);
  }
  fusion_timeout(r, out);
  supervisor_.add_measurements(r.time_us, r.acc_m_s2, r.mag, r.ir_m);
  out.reset = supervisor_.check_and_reset(r.time_us, filter_, ir_);
  if (out.reset) {
    events_.push_back({out.reset->t_s, "supervisor_reset", out.reset->reason});
    restart_validity();
  }
  if (supervisor_.skipped().size() > skipped_seen_) {
    skipped_seen_ = supervisor_.skipped().size();
    events_.push_back({t_s, "reset_skipped", supervisor_.skipped().back().reason + ": " + supervisor_.skipped().back().why});
  }
  if (hold_ == GyroHold::kPrevious) remember_imu(r);  // (current: remembered before the prediction)
  out.validity = update_validity(r.time_us);
  return out;
}

void FullStepper::fusion_timeout(const records::SensorSample& r, const FullStepResult& out) {
  if (!std::isfinite(config_.fusion_timeout_s)) return;
  for (int axis = 0; axis < 3; ++axis) {
    bool accepted = false, rejected = false;
    FullFilter::Ranges rejected_ranges{};
    for (int i = 0; i < math::kIrSensorCount; ++i) {
      const auto& u = out.updates[static_cast<std::size_t>(ir_kind(i))];
      if (!u || math::wall_axis(ir_own_wall(static_cast<math::IrSensor>(i))) != axis) continue;
      if (u->status == UpdateStatus::kAccepted) accepted = true;
      if (u->status == UpdateStatus::kRejected) {
        rejected = true;
        rejected_ranges[static_cast<std::size_t>(i)] = r.ir_m[static_cast<std::size_t>(i)];
      }
    }
    std::uint64_t& since = rejected_since_us_[static_cast<std::size_t>(axis)];
    if (accepted) {
      since = kNever;
      continue;
    }
    if (!rejected) continue;
    if (since == kNever) {
      since = r.time_us;
      continue;
    }
    const double rejected_s = math::to_seconds(r.time_us - since);
    if (rejected_s <= config_.fusion_timeout_s) continue;
    // The reset places the position from the ranges through the estimated attitude: with an
    // attitude that is not valid it would be a made-up position, flagged valid again (measured in
    // the loop with the gyro clipped at 3 deg/s: x reset at 35 deg of attitude error, the position
    // valid again 1.2 m off; fault_matrix_test.cpp). The axis stays rejected, and flagged, until
    // the attitude is valid.
    if (!validity_.last().attitude) continue;
    // Rejected for longer than the timeout: the estimate, not the sensors, is what is wrong (the
    // gate lockout after a dropout). Reset the axis to this sample's ranges at today's attitude.
    std::array<int, 3> counts{};
    const Eigen::Vector3d euler = filter_.state().segment<3>(kNavPhi);
    const Eigen::Vector3d p =
        position_from_ranges(filter_.setup().room, euler, rejected_ranges, filter_.setup().ir_offsets_body_m, counts);
    if (counts[static_cast<std::size_t>(axis)] == 0) continue;
    double var = 0.0;
    for (int i = 0; i < math::kIrSensorCount; ++i) {
      if (rejected_ranges[static_cast<std::size_t>(i)]) var = std::max(var, filter_.tuning().ir_var_m2[static_cast<std::size_t>(i)]);
    }
    const double sigma = std::max(filter_.tuning().initial_sigma_min_position_m, std::sqrt(var));
    filter_.reset_position_axis(axis, p(axis), sigma);
    ++fusion_timeout_resets_;
    char why[160];
    std::snprintf(why, sizeof why, "%c: IR ranges rejected by the gate for %.3g s (timeout %.3g s), reset to them",
                  "xyz"[axis], rejected_s, config_.fusion_timeout_s);
    events_.push_back({math::to_seconds(r.time_us), "fusion_timeout_reset", why});
    validity_.range_accepted(r.time_us, axis);
    since = kNever;
  }
}

FaultSummary FullStepper::faults() const {
  FaultSummary f;
  f.imu = filter_.imu_counters();
  f.ir_out_of_range = ir_out_of_range_;
  f.time_backwards_rows = time_backwards_;
  f.supervisor_enabled = config_.supervisor.enabled;
  f.resets = supervisor_.resets();
  f.resets_skipped = supervisor_.skipped().size();
  f.fusion_timeout_resets = fusion_timeout_resets_;
  f.mag_fusion_timeout_resets = mag_timeout_.resets();
  f.dead_reckoning_ends = dead_reckoning_ends_;
  return f;
}

}  // namespace quadnav::estimation
