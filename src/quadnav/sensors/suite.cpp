#include "quadnav/sensors/suite.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace quadnav::sensors {
namespace {

[[noreturn]] void fail(const std::string& field, const std::string& what) {
  throw std::invalid_argument("sensors." + field + ": " + what);
}

void check_finite(const std::string& field, double v) {
  if (!std::isfinite(v)) fail(field, "must be finite, got " + std::to_string(v));
}
void check_positive(const std::string& field, double v) {
  check_finite(field, v);
  if (v <= 0.0) fail(field, "must be > 0, got " + std::to_string(v));
}
void check_non_negative(const std::string& field, double v) {
  check_finite(field, v);
  if (v < 0.0) fail(field, "must be >= 0, got " + std::to_string(v));
}
void check_rate(const std::string& field, double v) {
  check_positive(field, v);
  if (v > 1e6) fail(field, "must be <= 1e6 Hz, got " + std::to_string(v));
}
void check_vec(const std::string& field, const Eigen::Vector3d& v, bool non_negative) {
  static constexpr const char* kAxis[3] = {"x", "y", "z"};
  for (int i = 0; i < 3; ++i) {
    const std::string f = field + "." + kAxis[i];
    non_negative ? check_non_negative(f, v(i)) : check_finite(f, v(i));
  }
}
void check_channel(const std::string& field, const IrChannel& c) {
  check_rate(field + ".rate_hz", c.rate_hz);
  check_non_negative(field + ".min_range_m", c.min_range_m);
  check_finite(field + ".max_range_m", c.max_range_m);
  if (c.max_range_m <= c.min_range_m) fail(field + ".max_range_m", "must exceed min_range_m");
  check_non_negative(field + ".noise_sigma_m", c.noise_sigma_m);
}

constexpr int stream(Stream s) { return static_cast<int>(s); }

}  // namespace

void validate(const SensorConfig& c) {
  check_positive("room.x_room_m", c.room.x_room_m);
  check_positive("room.y_room_m", c.room.y_room_m);
  check_positive("room.z_room_m", c.room.z_room_m);
  check_finite("room.psi_room_rad", c.room.psi_room_rad);

  check_rate("gyro.rate_hz", c.gyro.rate_hz);
  check_vec("gyro.initial_bias_rad_s", c.gyro.initial_bias_rad_s, false);
  check_vec("gyro.noise_sigma_rad_s", c.gyro.noise_sigma_rad_s, true);
  check_vec("gyro.bias_walk_sigma", c.gyro.bias_walk_sigma, true);

  check_rate("accel.rate_hz", c.accel.rate_hz);
  check_vec("accel.initial_bias_m_s2", c.accel.initial_bias_m_s2, false);
  check_vec("accel.noise_sigma_m_s2", c.accel.noise_sigma_m_s2, true);
  check_vec("accel.bias_walk_sigma", c.accel.bias_walk_sigma, true);

  check_rate("mag.rate_hz", c.mag.rate_hz);
  check_finite("mag.inclination_rad", c.mag.inclination_rad);
  if (std::abs(c.mag.inclination_rad) > math::deg_to_rad(90.0)) {
    fail("mag.inclination_rad", "must lie in [-pi/2, pi/2]");
  }
  check_finite("mag.declination_rad", c.mag.declination_rad);
  check_vec("mag.noise_sigma", c.mag.noise_sigma, true);

  for (int i = 0; i < math::kIrSensorCount; ++i) {
    const IrConfig& ir = c.ir[static_cast<std::size_t>(i)];
    const std::string f = "ir." + std::string(math::ir_sensor_name(static_cast<math::IrSensor>(i)));
    check_channel(f + ".channel", ir.channel);
    check_vec(f + ".offset_body_m", ir.offset_body_m, false);
    if (ir.fused_pair) {
      check_channel(f + ".near_channel", ir.near_channel);
      check_positive(f + ".switch_distance_m", ir.switch_distance_m);
    }
  }
}

namespace {
// Validation must run before the members are built (their constructors would throw less clearly).
const SensorConfig& validated(const SensorConfig& c) {
  validate(c);
  return c;
}
}  // namespace

SensorSuite::SensorSuite(const SensorConfig& config, std::uint64_t seed)
    : config_(validated(config)),
      gyro_(config_.gyro),
      accel_(config_.accel),
      mag_(config_.mag, config_.room) {
  ir_.reserve(math::kIrSensorCount);
  for (int i = 0; i < math::kIrSensorCount; ++i) {
    ir_.emplace_back(static_cast<math::IrSensor>(i), config_.ir[static_cast<std::size_t>(i)],
                     config_.room);
  }
  for (int i = 0; i < stream(Stream::kCount); ++i) {
    streams_[static_cast<std::size_t>(i)] = make_generator(seed, static_cast<std::uint64_t>(i));
  }
}

void SensorSuite::sample(std::uint64_t time_us, const SensorTruth& truth, SimulatedSample& sim) {
  sim = SimulatedSample{};
  records::SensorSample& out = sim.measured;
  out.time_us = time_us;
  auto gen = [this](int index) -> Generator& { return streams_[static_cast<std::size_t>(index)]; };
  const Eigen::Matrix3d R_ned_body = truth.q_ned_body.normalized().toRotationMatrix();

  if (config_.gyro.enabled) {
    out.gyro_rad_s = gyro_.sample(time_us, truth.rate_body_rad_s, gen(stream(Stream::kGyro)));
  }
  if (config_.accel.enabled) {
    out.acc_m_s2 = accel_.sample(time_us, truth.specific_force_body_m_s2, gen(stream(Stream::kAccel)));
  }
  if (config_.mag.enabled) out.mag = mag_.sample(time_us, R_ned_body, gen(stream(Stream::kMag)));
  for (int i = 0; i < math::kIrSensorCount; ++i) {
    const auto k = static_cast<std::size_t>(i);
    if (!config_.ir[k].enabled) continue;
    const auto reading = ir_[k].sample(time_us, truth.position_ned_m, R_ned_body,
                                       gen(stream(Stream::kIrX1) + i), gen(stream(Stream::kIrNearX1) + i));
    if (reading) {
      out.ir_m[k] = reading->range_m;
      sim.truth.ir_wall[k] = reading->wall;
    }
  }
  sim.truth.gyro_bias_rad_s = gyro_.bias_rad_s();
  sim.truth.acc_bias_m_s2 = accel_.bias_m_s2();
}

std::uint64_t SensorSuite::next_sample_time_us() const {
  std::uint64_t t = std::numeric_limits<std::uint64_t>::max();
  if (config_.gyro.enabled) t = std::min(t, gyro_.schedule().next_due_us());
  if (config_.accel.enabled) t = std::min(t, accel_.schedule().next_due_us());
  if (config_.mag.enabled) t = std::min(t, mag_.schedule().next_due_us());
  for (std::size_t k = 0; k < ir_.size(); ++k) {
    if (config_.ir[k].enabled) t = std::min(t, ir_[k].next_due_us());
  }
  return t;
}

std::uint64_t SensorSuite::ticks_missed() const {
  std::uint64_t n = gyro_.schedule().ticks_missed() + accel_.schedule().ticks_missed() +
                    mag_.schedule().ticks_missed();
  for (const auto& ir : ir_) n += ir.schedule().ticks_missed() + ir.near_schedule().ticks_missed();
  return n;
}

namespace {

// The Sharp part a channel is (table 7-2), by its range; "custom" for any other.
std::string ir_part(const IrChannel& c) {
  struct Part {
    const char* name;
    IrChannel channel;
  };
  static constexpr Part kParts[] = {{"GP2Y0A700K0F", kGp2y0a700k0f}, {"GP2Y0A02YK", kGp2y0a02yk}};
  for (const Part& p : kParts) {
    if (c.min_range_m == p.channel.min_range_m && c.max_range_m == p.channel.max_range_m) return p.name;
  }
  return "custom";
}

}  // namespace

void describe(const SensorConfig& c, records::LogMetadata& meta) {
  meta.room = c.room;
  if (c.gyro.enabled) meta.gyro.rate_hz = c.gyro.rate_hz;
  if (c.accel.enabled) meta.accelerometer.rate_hz = c.accel.rate_hz;
  if (c.mag.enabled) {
    records::MagnetometerMetadata m;
    m.unit = "norm";  // units of the field's magnitude (5-3-3)
    m.normalised = c.mag.normalise;
    m.rate_hz = c.mag.rate_hz;
    m.inclination_rad = c.mag.inclination_rad;
    m.declination_rad = c.mag.declination_rad;
    meta.magnetometer = m;
  } else {
    meta.magnetometer.reset();
  }
  for (std::size_t i = 0; i < c.ir.size(); ++i) {
    const IrConfig& ir = c.ir[i];
    if (!ir.enabled) {
      meta.ir[i].reset();
      continue;
    }
    records::IrSensorMetadata d;
    d.type = ir_part(ir.channel);
    d.min_range_m = ir.channel.min_range_m;
    d.max_range_m = ir.channel.max_range_m;
    if (ir.fused_pair) {  // 9-1-4: the near sensor below the switch distance
      d.type = d.type + "+" + ir_part(ir.near_channel);
      d.min_range_m = std::min(ir.near_channel.min_range_m, ir.switch_distance_m);
    }
    d.rate_hz = ir.channel.rate_hz;
    d.offset_body_m = ir.offset_body_m;
    d.noise_sigma_m = ir.channel.noise_sigma_m;
    meta.ir[i] = d;
  }
}

}  // namespace quadnav::sensors
