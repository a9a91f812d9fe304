#include "quadnav/estimation/runner.hpp"

#include <algorithm>
#include <cmath>
#include <iterator>

namespace quadnav::estimation {
namespace {

// The states' column names, in each model's index order (NavIndex, AhrsIndex), with their units.
const std::vector<std::string> kNavStateNames = {
    "x_m", "y_m", "z_m", "u_m_s", "v_m_s", "w_m_s", "acc_bias_x_m_s2", "acc_bias_y_m_s2", "acc_bias_z_m_s2",
    "phi_rad", "theta_rad", "psi_rad", "gyro_bias_x_rad_s", "gyro_bias_y_rad_s", "gyro_bias_z_rad_s"};
const std::vector<std::string> kAhrsStateNames = {"phi_rad",           "theta_rad",         "psi_rad",
                                                  "gyro_bias_x_rad_s", "gyro_bias_y_rad_s", "gyro_bias_z_rad_s"};
const std::vector<std::string> kAxes = {"x", "y", "z"};

// What the summary's counters call the update's outcome (MeasurementLedger; the real-data checks
// of the AHRS refuse a sample before the gate and leave its NIS empty).
records::MeasurementStatus status_of(const UpdateResult& u) {
  switch (u.status) {
    case UpdateStatus::kAccepted: return records::MeasurementStatus::kAccepted;
    case UpdateStatus::kRejected:
      return std::isfinite(u.nis) ? records::MeasurementStatus::kRejectedByGate : records::MeasurementStatus::kRejectedByCheck;
    case UpdateStatus::kInvalid: return records::MeasurementStatus::kInvalid;
    case UpdateStatus::kAmbiguous: return records::MeasurementStatus::kAmbiguous;
  }
  return records::MeasurementStatus::kInvalid;
}

// Kind k of the row from an update's result: its status, its NIS, and where the update got as far
// as the innovation, y and diag(S).
void put(records::EstimateRow& row, std::size_t kind, const UpdateResult& u) {
  row.set_status(kind, status_of(u));
  const auto dim = static_cast<Eigen::Index>(row.schema().kinds[kind].dim());
  if (u.innovation.size() == dim && u.innovation_variance.size() == dim) {
    row.set_measurement(kind, u.nis, u.innovation, u.innovation_variance);
  } else {
    row.set_nis(kind, u.nis);
  }
}

KindReport report(const std::string& name, const MeasurementStats& stats) {
  KindReport k;
  k.name = name;
  k.stats = stats;
  return k;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// AHRS

AhrsRunner::AhrsRunner(AhrsFilter& filter, GyroHold hold, const ValidityConfig& validity, double mag_fusion_timeout_s)
    : filter_(filter), hold_(hold), rest_(filter.tuning().rest.enabled), validity_(validity, math::Room{}),
      mag_timeout_(mag_fusion_timeout_s) {
  schema_.states = kAhrsStateNames;
  schema_.validity = {"attitude"};
  schema_.kinds.push_back({"acc", kAxes});
  // With heading-only magnetometer updates (AhrsTuning::mag_disturbance) the innovation is the heading.
  schema_.kinds.push_back({"mag", filter.tuning().mag_disturbance.heading_only ? std::vector<std::string>{} : kAxes});
  if (rest_) schema_.kinds.push_back({"rest", kAxes});
  groups_ = {{Quantity::kEuler, kAhrsPhi}, {Quantity::kGyroBias, kAhrsBiasP}};
}

void AhrsRunner::hold(const records::SensorSample& r) {
  if (r.gyro_rad_s) last_gyro_ = r.gyro_rad_s;
}

bool AhrsRunner::step(const records::SensorSample& r, records::EstimateRow& row) {
  // A row older than the filter (a time jump back in the log) cannot be used.
  if (const auto t = filter_.time_us(); t && r.time_us < *t) {
    ++time_backwards_;
    return false;
  }
  row.start(r.time_us);
  // Propagate to this sample's time with the last gyro sample held (6-10), or this row's own.
  if (hold_ == GyroHold::kCurrent && r.gyro_rad_s) {
    filter_.predict(r.time_us, *r.gyro_rad_s);
  } else if (last_gyro_) {
    filter_.predict(r.time_us, *last_gyro_);
  }
  if (r.acc_m_s2) put(row, 0, filter_.update_accel(*r.acc_m_s2));
  if (r.mag) {
    const UpdateResult u = filter_.update_mag(*r.mag);
    put(row, 1, u);
    // Only the gate's rejections speak against the estimate (a real-data check's has no NIS: it
    // judged the field on its own).
    if (u.status == UpdateStatus::kAccepted) validity_.mag_accepted(r.time_us);
    if (u.status == UpdateStatus::kRejected && std::isfinite(u.nis)) validity_.mag_rejected(r.time_us);
    if (const auto rejected_s = mag_timeout_.due(r.time_us, u, validity_.tilt_valid())) {
      reset_events_.push_back(mag_timeout_.reset_made(r.time_us, *rejected_s, filter_.reset_yaw_to_mag(*r.mag)));
      validity_.mag_accepted(r.time_us);
    }
  }
  if (rest_ && r.gyro_rad_s && r.acc_m_s2) {
    if (const auto res = filter_.update_rest(*r.gyro_rad_s, *r.acc_m_s2)) put(row, 2, *res);
  }
  if (r.gyro_rad_s) last_gyro_ = r.gyro_rad_s;
  row.set_state(filter_.state(), filter_.covariance());
  // The attitude's sigma rule (the AHRS has no position or velocity).
  GroupView view;
  view.finite = filter_.state().allFinite() && filter_.covariance().diagonal().allFinite();
  view.attitude_sigma_rad = filter_.covariance().diagonal().segment<3>(kAhrsPhi).cwiseMax(0.0).cwiseSqrt();
  row.set_valid(0, validity_.update(r.time_us, view).attitude);
  return true;
}

std::vector<KindReport> AhrsRunner::kinds() const {
  const AhrsCounters& c = filter_.counters();
  std::vector<KindReport> k;
  k.push_back(report("acc", filter_.stats(kAhrsAccel)));
  k.back().downweighted = c.acc_downweighted;
  k.back().rejected_by_check = c.acc_rejected_motion;
  k.push_back(report("mag", filter_.stats(kAhrsMag)));
  k.back().rejected_by_check = c.mag_rejected_norm + c.mag_rejected_dip + c.mag_rejected_recovery;
  if (rest_) k.push_back(report("rest", filter_.stats(kAhrsRest)));
  return k;
}

FaultSummary AhrsRunner::faults() const {
  FaultSummary f;
  f.time_backwards_rows = time_backwards_;
  f.mag_fusion_timeout_resets = mag_timeout_.resets();
  return f;
}

std::vector<RunEvent> AhrsRunner::events() const {
  const std::vector<RunEvent>& changes = validity_.events();
  std::vector<RunEvent> all;
  all.reserve(changes.size() + reset_events_.size());
  std::merge(changes.begin(), changes.end(), reset_events_.begin(), reset_events_.end(), std::back_inserter(all),
             [](const RunEvent& a, const RunEvent& b) { return a.t_s < b.t_s; });
  return all;
}

// ---------------------------------------------------------------------------------------------
// Full filter

const records::EstimateSchema& full_filter_schema() {
  static const records::EstimateSchema schema = [] {
    records::EstimateSchema s;
    s.states = kNavStateNames;
    s.kinds.push_back({"mag", kAxes});
    for (std::size_t i = 0; i < records::kIrCount; ++i) s.kinds.push_back({"ir_" + records::ir_column_stem(i), {}});
    s.validity = {"position", "velocity", "attitude"};
    return s;
  }();
  return schema;
}

FullRunner::FullRunner(FullFilter& filter, const FaultHandlingConfig& faults, IrMask ir, GyroHold hold)
    : filter_(filter), stepper_(filter, faults, ir, hold) {}

const records::EstimateSchema& FullRunner::schema() const { return full_filter_schema(); }

const std::vector<StateGroup>& FullRunner::groups() const {
  static const std::vector<StateGroup> groups = {{Quantity::kPosition, kNavX},
                                                 {Quantity::kVelocityBody, kNavU},
                                                 {Quantity::kAccBias, kNavBiasAx},
                                                 {Quantity::kEuler, kNavPhi},
                                                 {Quantity::kGyroBias, kNavBiasP}};
  return groups;
}

bool FullRunner::step(const records::SensorSample& sample, records::EstimateRow& row) {
  FullStepResult r = stepper_.step(sample);
  last_reset_ = std::move(r.reset);
  if (!r.used) return false;
  row.start(sample.time_us);
  for (std::size_t k = 0; k < r.updates.size(); ++k) {
    if (r.updates[k]) put(row, k, *r.updates[k]);
  }
  // A range the stepper refused as outside its plausibility range: rejected by a check, not absent.
  for (int i = 0; i < math::kIrSensorCount; ++i) {
    if (r.ir_out_of_range[static_cast<std::size_t>(i)]) {
      row.set_status(static_cast<std::size_t>(ir_kind(i)), records::MeasurementStatus::kRejectedByCheck);
    }
  }
  row.set_state(filter_.state(), filter_.covariance());
  last_validity_ = r.validity;
  row.set_valid(0, r.validity.position);
  row.set_valid(1, r.validity.velocity);
  row.set_valid(2, r.validity.attitude);
  return true;
}

std::vector<KindReport> FullRunner::kinds() const {
  std::vector<KindReport> k;
  const auto& schema = full_filter_schema();
  for (std::size_t i = 0; i < schema.kinds.size(); ++i) {
    k.push_back(report(schema.kinds[i].name, filter_.stats(static_cast<FullMeasurementKind>(i))));
  }
  return k;
}

}  // namespace quadnav::estimation
