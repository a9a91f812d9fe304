#include "quadnav/hil/raw_stream.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <string_view>

#include "quadnav/calibration/adc.hpp"
#include "quadnav/math/statistics.hpp"
#include "quadnav/sensors/ir_range.hpp"
#include "quadnav/sensors/random.hpp"
#include "quadnav/telemetry/pack_assembler.hpp"
#include "quadnav/telemetry/raw_log.hpp"

namespace quadnav::hil {
namespace {

using telemetry::kAddressCount;
constexpr int kIrCount = math::kIrSensorCount;

[[noreturn]] void fail(const std::string& field, const std::string& what) {
  throw std::invalid_argument("telemetry." + field + ": " + what);
}

bool on_rail(std::uint8_t address, std::int32_t value) {
  const telemetry::DataFormat f = telemetry::address_format(address);
  if (f == telemetry::DataFormat::kUnsigned16) return false;  // RC: no rail (calibration agrees)
  return value == telemetry::format_min(f) || value == telemetry::format_max(f);
}

}  // namespace

calibration::IrType ir_type_of(const sensors::IrChannel& channel) {
  // Table 7-2 ranges of the two Sharp types (sensors::kGp2y0a02yk, kGp2y0a700k0f).
  auto distance = [&](const sensors::IrChannel& t) {
    return std::abs(channel.min_range_m - t.min_range_m) + std::abs(channel.max_range_m - t.max_range_m);
  };
  return distance(sensors::kGp2y0a02yk) < distance(sensors::kGp2y0a700k0f) ? calibration::IrType::kGp2y0a02yk
                                                                           : calibration::IrType::kGp2y0a700k0f;
}

RawStreamConfig raw_stream_config(const sim::Scenario& scenario) {
  RawStreamConfig c;
  const auto check = telemetry::downlink_check_from_name(scenario.telemetry.downlink_check);
  // The scenario reader accepts only these names; anything else is a bug, not bad input.
  if (!check) throw std::logic_error("telemetry.downlink_check: unknown format '" + scenario.telemetry.downlink_check + "'");
  c.downlink_check = *check;
  c.byte_error_rate = scenario.telemetry.byte_error_rate;
  c.interference.p_start = scenario.telemetry.ir_interference_p;
  c.interference.p_continue = scenario.telemetry.ir_interference_p;
  for (int k = 0; k < kIrCount; ++k) {
    // A fused pair sends its far channel's address (the near channel has none when Z2 looks up).
    c.calibration.ir.channel_type[static_cast<std::size_t>(k)] =
        ir_type_of(scenario.sensors.ir[static_cast<std::size_t>(k)].channel);
  }
  c.calibration.ir.downward_pair = false;
  c.calibration.room = scenario.room;
  c.battery_v = scenario.vehicle.motor_voltage_max_V;
  c.motor_voltage_max_V = scenario.vehicle.motor_voltage_max_V;
  c.tilt_limit_rad = scenario.controller.tilt_limit_rad;
  return c;
}

void validate(const RawStreamConfig& c) {
  if (!std::isfinite(c.downlink_rate_hz) || !(c.downlink_rate_hz > 0.0) || c.downlink_rate_hz > 1e6) {
    fail("downlink_rate_hz", "must lie in (0, 1e6]");
  }
  if (!(c.byte_error_rate >= 0.0 && c.byte_error_rate <= 1.0)) fail("byte_error_rate", "must lie in [0, 1]");
  const auto& i = c.interference;
  if (!(i.p_start >= 0.0 && i.p_start <= 1.0)) fail("ir_interference_p", "must lie in [0, 1]");
  if (!(i.p_continue >= 0.0 && i.p_continue <= 1.0)) fail("interference.p_continue", "must lie in [0, 1]");
  if (!(i.factor_min > 0.0 && i.factor_max >= i.factor_min && std::isfinite(i.factor_max))) {
    fail("interference.factor_min", "need 0 < factor_min <= factor_max, finite");
  }
  if (!(i.adc_noise_sigma_counts >= 0.0) || !std::isfinite(i.adc_noise_sigma_counts)) {
    fail("interference.adc_noise_sigma_counts", "must be finite and >= 0");
  }
  if (!(c.battery_v >= 0.0) || !std::isfinite(c.battery_v)) fail("battery_v", "must be finite and >= 0");
  if (!(c.motor_voltage_max_V > 0.0) || !std::isfinite(c.motor_voltage_max_V)) {
    fail("motor_voltage_max_V", "must be finite and > 0");
  }
  if (!(c.tilt_limit_rad > 0.0) || !std::isfinite(c.tilt_limit_rad)) fail("tilt_limit_rad", "must be finite and > 0");
  try {
    calibration::validate(c.calibration);
  } catch (const std::invalid_argument& e) {
    fail("calibration", e.what());
  }
}

RawStream::RawStream(const RawStreamConfig& config, const sensors::SensorConfig& sensors, std::uint64_t seed,
                     ByteSink sink, PackObserver observer)
    : config_((validate(config), config)),
      sensors_(sensors),
      sink_(std::move(sink)),
      observer_(std::move(observer)),
      damage_gen_(sensors::make_generator(seed, kStreamBase + kIrCount)) {
  sensors::validate(sensors_);
  for (int k = 0; k < kIrCount; ++k) {
    const auto ks = static_cast<std::size_t>(k);
    ir_gen_[ks] = sensors::make_generator(seed, kStreamBase + static_cast<std::uint64_t>(k));
    const sensors::IrConfig& ir = sensors_.ir[ks];
    // The schedule of the address's own channel: its ticks without a reading are "no target".
    if (ir.enabled) ir_schedule_[ks].emplace(ir.channel.rate_hz, ir.channel.phase_us);
  }
  const auto& cal = config_.calibration;
  held_[telemetry::kBattery] = calibration::battery_to_counts(cal.battery, config_.battery_v).value;
  held_[telemetry::kRcThrottle] = calibration::throttle_to_rc_ticks(cal.rc, 0.0).value;
  for (std::uint8_t a = telemetry::kRcRoll; a <= telemetry::kRcYaw; ++a) {
    held_[a] = calibration::stick_to_rc_ticks(cal.rc, 0.0).value;
  }
}

std::int64_t RawStream::pack_time_us(std::uint64_t k) const {
  return telemetry::pack_time_us(config_.downlink_rate_hz, k);  // exactly the decoder's pack time
}

void RawStream::advance_to(std::uint64_t time_us) {
  // A pack at the same microsecond as a sample carries it; earlier packs do not.
  while (pack_time_us(next_pack_) < static_cast<std::int64_t>(time_us)) send_pack();
}

void RawStream::ir_update(int channel, double distance_m) {
  // One sensor update (ir_signal.hpp's model): the inverse of (9-1), then with probability p the
  // reflection of another sensor's beam, a LOWER count (longer range); held until the next update.
  const auto k = static_cast<std::size_t>(channel);
  calibration::Generator& gen = ir_gen_[k];
  IrHeld& h = ir_[k];
  const double u_corrupt = math::uniform01(gen);
  const double u_factor = math::uniform01(gen);
  const auto& in = config_.interference;
  const double p = h.interfered ? in.p_continue : in.p_start;
  const bool interfered = h.have && u_corrupt < p;  // the first (power-on) update is clean
  const calibration::IrCurve& curve = config_.calibration.ir.params(static_cast<calibration::IrChannel>(channel)).curve;
  double c = 0.0;  // no wall (outside the room): the output's floor
  if (std::isfinite(distance_m)) c = curve.a_count_m / std::max(distance_m - curve.b_m, 1e-6);  // (9-1) inverted
  if (interfered) c *= in.factor_min + (in.factor_max - in.factor_min) * u_factor;
  h.have = true;
  h.counts = c;
  h.interfered = interfered;
  ++counters_.ir_updates[k];
  if (interfered) ++counters_.ir_interfered[k];
}

void RawStream::on_sensors(const records::SensorSample& s, const Eigen::Vector3d& position_ned_m,
                           const Eigen::Quaterniond& q_ned_body) {
  advance_to(s.time_us);
  const auto& cal = config_.calibration;
  calibration::SiSample si;
  si.rate_body_rad_s = s.gyro_rad_s;
  si.specific_force_body_m_s2 = s.acc_m_s2;
  si.mag_body = s.mag;
  si.throttle = throttle_;  // the motors' field at this sample (9-1-3); rc_throttle is overwritten below
  const calibration::RawCounts rc = calibration::to_raw_counts(si, cal);
  for (std::uint8_t a = 0; a < kAddressCount; ++a) {
    if (a == telemetry::kRcThrottle || !rc.has(a)) continue;
    held_[a] = rc.value[a];
  }

  const Eigen::Matrix3d R = q_ned_body.toRotationMatrix();
  for (int k = 0; k < kIrCount; ++k) {
    const auto ks = static_cast<std::size_t>(k);
    if (!ir_schedule_[ks]) continue;  // disabled: the address reads 0 (rejected on the ground)
    const bool due = ir_schedule_[ks]->poll(s.time_us);
    if (s.ir_m[ks]) {
      ir_update(k, *s.ir_m[ks]);
    } else if (due) {
      // Due without a reading: out of range (5-4-2). The sensor still outputs the curve of the
      // true distance (continued, clipped); the ground's range gate drops it.
      const sensors::IrConfig& ir = sensors_.ir[ks];
      const auto hit = sensors::ir_true_hit(sensors_.room, static_cast<math::IrSensor>(k), ir.offset_body_m,
                                            position_ned_m, R);
      ir_update(k, hit ? hit->distance_m : std::numeric_limits<double>::infinity());
      ++counters_.ir_no_target[ks];
    }
  }
}

void RawStream::on_command(const sim::CommandRecord& r) {
  advance_to(r.time_us);
  const auto& cal = config_.calibration;
  throttle_ = std::clamp(r.motor_voltage_V.mean() / config_.motor_voltage_max_V, 0.0, 1.0);
  held_[telemetry::kRcThrottle] = calibration::throttle_to_rc_ticks(cal.rc, throttle_).value;
  const double roll = std::clamp(r.output.phi_d / config_.tilt_limit_rad, -1.0, 1.0);
  const double pitch = std::clamp(r.output.theta_d / config_.tilt_limit_rad, -1.0, 1.0);
  held_[telemetry::kRcRoll] = calibration::stick_to_rc_ticks(cal.rc, roll).value;
  held_[telemetry::kRcPitch] = calibration::stick_to_rc_ticks(cal.rc, pitch).value;
  held_[telemetry::kRcYaw] = calibration::stick_to_rc_ticks(cal.rc, 0.0).value;
}

void RawStream::finish(std::uint64_t end_time_us) { advance_to(end_time_us); }

void RawStream::send_pack() {
  RawPack p;
  p.index = next_pack_;
  p.time_us = pack_time_us(next_pack_);
  p.counts = held_;
  for (int k = 0; k < kIrCount; ++k) {
    const auto ks = static_cast<std::size_t>(k);
    const IrHeld& h = ir_[ks];
    std::int32_t c = 0;
    if (h.have) {
      // One ADC read of the held output.
      const double read = h.counts + config_.interference.adc_noise_sigma_counts * math::standard_normal(ir_gen_[ks]);
      c = static_cast<std::int32_t>(std::clamp(std::nearbyint(read), 0.0, static_cast<double>(calibration::kAdcMaxCount)));
      if (h.interfered) p.ir_interfered_mask = static_cast<std::uint8_t>(p.ir_interfered_mask | (1U << k));
    }
    p.counts[telemetry::kIrX1 + ks] = c;
  }
  for (std::uint8_t a = 0; a < kAddressCount; ++a) {
    if (on_rail(a, p.counts[a])) ++counters_.clipped_values;
  }
  std::uint8_t bad = 0;
  p.size = telemetry::pack_bytes(config_.downlink_check);
  const telemetry::EncodeStatus st = telemetry::encode_pack(p.counts.data(), config_.downlink_check, p.bytes.data(), &bad);
  if (st != telemetry::EncodeStatus::kOk) {
    // Every held value comes from a clipping conversion: this is a bug, not bad input.
    throw std::logic_error("raw stream: value of address " + std::to_string(bad) + " outside its format");
  }
  if (config_.byte_error_rate > 0.0) {
    for (std::size_t i = 0; i < p.size; ++i) {
      if (math::uniform01(damage_gen_) >= config_.byte_error_rate) continue;
      // Uniform over the 255 other values.
      const auto shift = static_cast<unsigned>(std::floor(math::uniform01(damage_gen_) * 255.0)) + 1U;
      p.bytes[i] = static_cast<std::uint8_t>((p.bytes[i] + shift) & 0xFFU);
      p.corrupted.set(i);
      ++counters_.corrupted_bytes;
    }
  }
  ++counters_.packs;
  counters_.bytes += p.size;
  ++next_pack_;
  if (sink_) sink_(p.sent());
  if (observer_) observer_(p);
}

RawBinRecorder::RawBinRecorder(const sim::Scenario& scenario, const std::string& path)
    : file_(std::make_unique<io::AtomicFile>(path)),
      stream_(raw_stream_config(scenario), scenario.sensors, scenario.seed,
              [file = file_.get()](std::span<const std::uint8_t> bytes) {
                file->write(std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
              }) {}

void RawBinRecorder::finish(std::uint64_t end_time_us) {
  stream_.finish(end_time_us);
  file_->commit();
}

void RawBinRecorder::add_to_summary(io::JsonObject& summary) const {
  const RawStreamCounters& c = stream_.counters();
  io::JsonObject t;
  t.add("downlink_rate_hz", stream_.config().downlink_rate_hz);
  // Only for the checked format, so that a thesis-format flight's summary is unchanged.
  if (stream_.config().downlink_check != telemetry::DownlinkCheck::kNone) {
    t.add("downlink_check", telemetry::downlink_check_name(stream_.config().downlink_check));
  }
  t.add("packs", static_cast<unsigned long long>(c.packs));
  t.add("bytes", static_cast<unsigned long long>(c.bytes));
  t.add("byte_error_rate", stream_.config().byte_error_rate);
  t.add("corrupted_bytes", static_cast<unsigned long long>(c.corrupted_bytes));
  t.add("clipped_values", static_cast<unsigned long long>(c.clipped_values));
  t.add("ir_interference_p", stream_.config().interference.p_start);
  unsigned long long updates = 0, interfered = 0, no_target = 0;
  for (std::size_t k = 0; k < c.ir_updates.size(); ++k) {
    updates += c.ir_updates[k];
    interfered += c.ir_interfered[k];
    no_target += c.ir_no_target[k];
  }
  t.add("ir_updates", updates).add("ir_interfered", interfered).add("ir_no_target", no_target);
  summary.add("telemetry", t);
}

std::unique_ptr<sim::FlightRecorder> raw_bin_recorder(const sim::Scenario& scenario, const std::string& out_dir) {
  if (!scenario.telemetry.raw_bin || out_dir.empty()) return nullptr;
  return std::make_unique<RawBinRecorder>(scenario, out_dir + "/raw.bin");
}

}  // namespace quadnav::hil
