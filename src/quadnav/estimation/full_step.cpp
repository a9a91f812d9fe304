#include "quadnav/estimation/full_step.hpp"

#include <limits>

namespace quadnav::estimation {

FullStepper::FullStepper(FullFilter& filter, const FaultHandlingConfig& faults, IrMask ir)
    : filter_(filter), config_(faults), ir_(ir), supervisor_(faults.supervisor, filter.setup().room) {}

void FullStepper::remember_imu(const records::SensorSample& sample) {
  if (sample.gyro_rad_s) last_gyro_ = sample.gyro_rad_s;
  if (sample.acc_m_s2) last_acc_ = sample.acc_m_s2;
  if (sample.gyro_rad_s || sample.acc_m_s2) last_imu_us_ = sample.time_us;
}

void FullStepper::hold(const records::SensorSample& sample) { remember_imu(sample); }

FullStepResult FullStepper::step(const records::SensorSample& r) {
  FullStepResult out;
  // A sample older than the filter (a time jump back in the log) cannot be used.
  if (const auto t = filter_.time_us(); t && r.time_us < *t) {
    ++time_backwards_;
    return out;
  }
  out.used = true;
  // Propagate to this sample's time with the last IMU sample held (6-10); the guard handles
  // clipped axes, gaps and non-finite samples (FullTuning::imu_guard).
  if (last_gyro_ && last_acc_) filter_.predict_guarded(r.time_us, last_imu_us_, *last_gyro_, *last_acc_);
  if (r.mag) {
    out.updates[kFullMag] = filter_.update_mag(*r.mag);
    supervisor_.add_nis(kFullMag, r.time_us, out.updates[kFullMag]->nis, 3);
  }
  for (int i = 0; i < math::kIrSensorCount; ++i) {
    const std::optional<double>& z = r.ir_m[static_cast<std::size_t>(i)];
    if (!z || !((ir_ >> i) & 1u)) continue;
    if (!(*z >= config_.ir_min_m && *z <= config_.ir_max_m)) {
      ++ir_out_of_range_;  // implausible: not applied
      continue;
    }
    const auto kind = static_cast<std::size_t>(ir_kind(i));
    out.updates[kind] = filter_.update_ir(i, *z);
    supervisor_.add_nis(ir_kind(i), r.time_us, out.updates[kind]->nis, 1);
  }
  supervisor_.add_measurements(r.time_us, r.acc_m_s2, r.mag, r.ir_m);
  out.reset = supervisor_.check_and_reset(r.time_us, filter_, ir_);
  remember_imu(r);
  return out;
}

FaultSummary FullStepper::faults() const {
  FaultSummary f;
  f.imu = filter_.imu_counters();
  f.ir_out_of_range = ir_out_of_range_;
  f.time_backwards_rows = time_backwards_;
  f.supervisor_enabled = config_.supervisor.enabled;
  f.resets = supervisor_.resets();
  return f;
}

}  // namespace quadnav::estimation
