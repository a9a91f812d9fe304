#include "quadnav/replay/full_step.hpp"

#include <limits>

namespace quadnav::replay {

FullStepper::FullStepper(estimation::FullFilter& filter, const FaultHandlingConfig& faults, estimation::IrMask ir)
    : filter_(filter), config_(faults), ir_(ir), supervisor_(faults.supervisor, filter.setup().room) {}

void FullStepper::remember_imu(const records::SensorSample& sample) {
  if (sample.gyro_rad_s) last_gyro_ = sample.gyro_rad_s;
  if (sample.acc_m_s2) last_acc_ = sample.acc_m_s2;
  if (sample.gyro_rad_s || sample.acc_m_s2) last_imu_us_ = sample.time_us;
}

void FullStepper::hold(const records::SensorSample& sample) { remember_imu(sample); }

FullStepResult FullStepper::step(const records::SensorSample& r) {
  FullStepResult out;
  out.nis.fill(std::numeric_limits<double>::quiet_NaN());
  // A sample older than the filter (a time jump back in the log) cannot be used.
  if (const auto t = filter_.time_us(); t && r.time_us < *t) {
    ++time_backwards_;
    return out;
  }
  out.used = true;
  // Propagate to this sample's time with the last IMU sample held (6-10); the guard handles
  // clipped axes, gaps and non-finite samples (FullTuning::imu_guard).
  if (last_gyro_ && last_acc_) filter_.predict_guarded(r.time_us, last_imu_us_, *last_gyro_, *last_acc_);
  if (r.mag) out.nis[estimation::kFullMag] = filter_.update_mag(*r.mag).nis;
  supervisor_.add_nis(estimation::kFullMag, r.time_us, out.nis[estimation::kFullMag], 3);
  for (int i = 0; i < 6; ++i) {
    const std::optional<double>& z = r.ir_m[static_cast<std::size_t>(i)];
    if (!z || !((ir_ >> i) & 1u)) continue;
    if (!(*z >= config_.ir_min_m && *z <= config_.ir_max_m)) {
      ++ir_out_of_range_;  // implausible: not applied
      continue;
    }
    const auto kind = static_cast<std::size_t>(estimation::ir_kind(i));
    out.nis[kind] = filter_.update_ir(i, *z).nis;
    supervisor_.add_nis(estimation::ir_kind(i), r.time_us, out.nis[kind], 1);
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

}  // namespace quadnav::replay
