#include "quadnav/sensors/faults.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace quadnav::sensors {
namespace {

[[noreturn]] void fail(std::size_t i, const std::string& field, const std::string& what) {
  throw std::invalid_argument("faults[" + std::to_string(i) + "]." + field + ": " + what);
}

// Clamps each axis to [-limit, limit]; true if any axis was at or beyond it.
bool clamp_axes(Eigen::Vector3d& v, double limit) {
  bool clamped = false;
  for (int k = 0; k < 3; ++k) {
    if (std::abs(v(k)) >= limit) {
      v(k) = std::copysign(limit, v(k));
      clamped = true;
    }
  }
  return clamped;
}

}  // namespace

std::string_view fault_type_name(FaultType type) { return kFaultTypeNames[static_cast<int>(type)]; }

void validate(const FaultConfig& c) {
  if (c.limits.enabled) {
    if (!(c.limits.gyro_limit_rad_s > 0.0) || !std::isfinite(c.limits.gyro_limit_rad_s)) {
      throw std::invalid_argument("sensor_limits.gyro_limit: must be finite and > 0");
    }
    if (!(c.limits.acc_limit_m_s2 > 0.0) || !std::isfinite(c.limits.acc_limit_m_s2)) {
      throw std::invalid_argument("sensor_limits.acc_limit: must be finite and > 0");
    }
  }
  for (std::size_t i = 0; i < c.faults.size(); ++i) {
    const Fault& f = c.faults[i];
    if (!(f.start_s >= 0.0) || !std::isfinite(f.start_s)) fail(i, "start_s", "must be finite and >= 0");
    if (!(f.duration_s > 0.0) || !std::isfinite(f.duration_s)) fail(i, "duration_s", "must be finite and > 0");
    if (f.ir_sensor < 0 || f.ir_sensor >= math::kIrSensorCount) fail(i, "sensor", "must be one of X1..Z2");
    if (!(f.probability >= 0.0 && f.probability <= 1.0)) fail(i, "probability", "must lie in [0, 1]");
    if (!std::isfinite(f.size_m)) fail(i, "size_m", "must be finite");
    if (!f.field_body.allFinite()) fail(i, "field_body", "must be finite");
    if (!std::isfinite(f.jump_s)) fail(i, "jump_s", "must be finite");
    if (f.value_m && !std::isfinite(*f.value_m)) fail(i, "value_m", "must be finite");
    if (f.type == FaultType::kIrOutOfRange && !f.value_m) fail(i, "value_m", "ir_out_of_range needs value_m");
    if ((f.type == FaultType::kGyroSaturation || f.type == FaultType::kAccClipping) &&
        (!(f.limit > 0.0) || !std::isfinite(f.limit))) {
      fail(i, "limit", "must be finite and > 0");
    }
  }
}

FaultStage::FaultStage(const FaultConfig& config, std::uint64_t seed)
    : config_(config), gen_(make_generator(seed, kFaultStream)) {
  validate(config_);
}

void FaultStage::apply(double t_s, double throttle, bool normalise_mag, SimulatedSample& sim) {
  records::SensorSample& s = sim.measured;
  // IMU: the physical limits, then the windows' lower limits; dropped samples last.
  double gyro_limit = config_.limits.enabled ? config_.limits.gyro_limit_rad_s : HUGE_VAL;
  double acc_limit = config_.limits.enabled ? config_.limits.acc_limit_m_s2 : HUGE_VAL;
  bool drop_imu = false;
  Eigen::Vector3d mag_add = Eigen::Vector3d::Zero();
  bool mag_hit = false;
  std::array<bool, math::kIrSensorCount> ir_faulted{};
  for (const Fault& f : config_.faults) {
    if (!f.active(t_s)) continue;
    const auto ir = static_cast<std::size_t>(f.ir_sensor);
    switch (f.type) {
      case FaultType::kGyroSaturation: gyro_limit = std::min(gyro_limit, f.limit); break;
      case FaultType::kAccClipping: acc_limit = std::min(acc_limit, f.limit); break;
      case FaultType::kImuDrop:
        if ((s.gyro_rad_s || s.acc_m_s2) && f.probability > 0.0) {
          drop_imu = drop_imu || math::uniform01(gen_) < f.probability;
        }
        break;
      case FaultType::kMagThrottle:
        mag_add += f.field_body * throttle;
        mag_hit = true;
        break;
      case FaultType::kMagMagnet:
        mag_add += f.field_body;
        mag_hit = true;
        break;
      case FaultType::kIrDead:
        ir_faulted[ir] = true;
        if (s.ir_m[ir]) {
          s.ir_m[ir].reset();
          sim.truth.ir_wall[ir].reset();
          ++counters_.ir_removed;
        }
        break;
      case FaultType::kIrStuck:
        ir_faulted[ir] = true;
        if (s.ir_m[ir]) {
          const std::optional<double> v = f.value_m ? f.value_m : last_ir_[ir];
          if (v) {
            s.ir_m[ir] = *v;
            ++counters_.ir_replaced;
          }
        }
        break;
      case FaultType::kIrOutOfRange:
        ir_faulted[ir] = true;
        if (s.ir_m[ir]) {
          s.ir_m[ir] = *f.value_m;
          ++counters_.ir_replaced;
        }
        break;
      case FaultType::kIrSpikes:
        ir_faulted[ir] = true;
        if (s.ir_m[ir] && f.probability > 0.0) {
          // Two draws per sample whatever the outcome, so the spikes do not depend on the path.
          const double u = math::uniform01(gen_);
          const double sign = math::uniform01(gen_) < 0.5 ? -1.0 : 1.0;
          if (u < f.probability) {
            *s.ir_m[ir] += sign * f.size_m;
            ++counters_.ir_spikes;
          }
        }
        break;
      case FaultType::kTimeJump: break;  // log_time_us
    }
  }
  for (std::size_t i = 0; i < last_ir_.size(); ++i) {
    if (!ir_faulted[i] && s.ir_m[i]) last_ir_[i] = s.ir_m[i];
  }
  if (s.gyro_rad_s && std::isfinite(gyro_limit) && clamp_axes(*s.gyro_rad_s, gyro_limit)) ++counters_.gyro_clamped;
  if (s.acc_m_s2 && std::isfinite(acc_limit) && clamp_axes(*s.acc_m_s2, acc_limit)) ++counters_.acc_clamped;
  if (drop_imu) {
    s.gyro_rad_s.reset();
    s.acc_m_s2.reset();
    ++counters_.imu_dropped;
  }
  if (mag_hit && s.mag) {
    Eigen::Vector3d m = *s.mag + mag_add;
    if (normalise_mag && m.norm() > 0.0) m.normalize();
    *s.mag = m;
    ++counters_.mag_disturbed;
  }
}

std::uint64_t FaultStage::log_time_us(double t_s, std::uint64_t time_us) {
  double offset_s = 0.0;
  for (const Fault& f : config_.faults) {
    if (f.type == FaultType::kTimeJump && f.active(t_s)) offset_s += f.jump_s;
  }
  if (offset_s == 0.0) return time_us;
  ++counters_.time_shifted;
  const double shifted = static_cast<double>(time_us) + std::round(offset_s * 1e6);
  return shifted <= 0.0 ? 0 : static_cast<std::uint64_t>(shifted);
}

}  // namespace quadnav::sensors
