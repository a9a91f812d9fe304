#include "quadnav/calibration/calibrate.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "quadnav/calibration/adc.hpp"
#include "quadnav/io/error.hpp"
#include "quadnav/math/kinematics.hpp"
#include "quadnav/math/time.hpp"

namespace quadnav::calibration {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::size_t sz(int k) { return static_cast<std::size_t>(k); }

bool triad_ok(const std::array<SampleFault, kAddressCount>& f, int first) {
  return f[sz(first)] == SampleFault::kNone && f[sz(first + 1)] == SampleFault::kNone &&
         f[sz(first + 2)] == SampleFault::kNone;
}
bool triad_any(const std::array<SampleFault, kAddressCount>& f, int first) {
  return f[sz(first)] != SampleFault::kAbsent || f[sz(first + 1)] != SampleFault::kAbsent ||
         f[sz(first + 2)] != SampleFault::kAbsent;
}

std::array<SampleFault, kAddressCount> classify_all(const RawSample& s) {
  std::array<SampleFault, kAddressCount> f{};
  for (std::size_t a = 0; a < kAddressCount; ++a) f[a] = classify_sample(static_cast<std::uint8_t>(a), s.value[a]);
  return f;
}

// Running sums relative to a reference value (keeps the variance free of cancellation).
struct Moments {
  std::array<double, 3> ref{};
  std::array<double, 3> sum{};
  std::array<double, 3> sum2{};
  std::size_t n{0};
  void add(const double* v) {
    if (n == 0) {
      for (std::size_t k = 0; k < 3; ++k) ref[k] = v[k];
    }
    for (std::size_t k = 0; k < 3; ++k) {
      const double d = v[k] - ref[k];
      sum[k] += d;
      sum2[k] += d * d;
    }
    ++n;
  }
  std::array<double, 3> mean() const {
    std::array<double, 3> m{};
    for (std::size_t k = 0; k < 3; ++k) m[k] = ref[k] + sum[k] / static_cast<double>(n);
    return m;
  }
  std::array<double, 3> stddev() const {
    std::array<double, 3> s{};
    if (n < 2) return s;
    for (std::size_t k = 0; k < 3; ++k) {
      const double nn = static_cast<double>(n);
      const double var = (sum2[k] - sum[k] * sum[k] / nn) / (nn - 1.0);
      s[k] = std::sqrt(std::max(var, 0.0));
    }
    return s;
  }
};

}  // namespace

// ---------------------------------------------------------------------------------------------

RawLog raw_log_from_records(const std::vector<telemetry::PackRecord>& records, std::string source) {
  RawLog log;
  log.source = std::move(source);
  log.samples.reserve(records.size());
  for (const telemetry::PackRecord& r : records) {
    RawSample s;
    s.time_us = r.time_us;
    for (std::uint8_t a = 0; a < kAddressCount; ++a) {
      s.value[a] = r.has(a) ? static_cast<double>(r.values[a]) : kNaN;
    }
    log.samples.push_back(s);
  }
  return log;
}

RawLog raw_log_from_table(const io::CsvTable& table) {
  RawLog log;
  log.source = table.file;
  const std::optional<std::size_t> t_col = table.column("t_s");
  if (!t_col) throw io::InputError(table.file, 1, "t_s", "a raw.csv needs a t_s column");
  std::array<std::optional<std::size_t>, kAddressCount> col{};
  for (const telemetry::AddressInfo& info : telemetry::kAddressMap) {
    col[info.address] = table.column(std::string(info.name));
    if (!col[info.address]) log.missing_columns.emplace_back(info.name);
  }
  for (const std::string& c : table.columns) {
    if (c != "t_s" && !telemetry::address_from_name(c)) log.ignored_columns.push_back(c);
  }
  log.unreadable_rows = table.skipped;
  log.samples.reserve(table.rows.size());
  for (std::size_t i = 0; i < table.rows.size(); ++i) {
    const std::vector<double>& row = table.rows[i];
    const std::size_t line = i < table.row_lines.size() ? table.row_lines[i] : 0;
    const double t_s = row[*t_col];
    if (!std::isfinite(t_s) || std::fabs(t_s) > 9.0e12) {
      log.unreadable_rows.push_back({line, "t_s empty or out of range"});
      continue;
    }
    RawSample s;
    s.time_us = math::to_signed_microseconds(t_s);
    s.line = line;
    for (std::size_t a = 0; a < kAddressCount; ++a) s.value[a] = col[a] ? row[*col[a]] : kNaN;
    log.samples.push_back(s);
  }
  return log;
}

RawLog read_raw_csv(const std::string& path) { return raw_log_from_table(io::read_csv(path)); }

SampleFault classify_sample(std::uint8_t address, double v) {
  if (std::isnan(v)) return SampleFault::kAbsent;
  if (address >= kAddressCount || !std::isfinite(v) || v != std::floor(v)) return SampleFault::kOutOfFormat;
  const telemetry::DataFormat format = telemetry::address_format(address);
  const double lo = static_cast<double>(telemetry::format_min(format));
  const double hi = static_cast<double>(telemetry::format_max(format));
  if (v < lo || v > hi) return SampleFault::kOutOfFormat;
  if (format != telemetry::DataFormat::kUnsigned16 && (v == lo || v == hi)) return SampleFault::kClipped;
  return SampleFault::kNone;
}

std::uint64_t CalibrationCounters::faulty_samples() const {
  std::uint64_t n = 0;
  for (const AddressCounters& a : address) n += a.out_of_format + a.clipped;
  return n;
}

// ---------------------------------------------------------------------------------------------
// Static segment.

std::optional<StaticSegment> detect_static_segment(const RawLog& log, const StaticSegmentConfig& cfg,
                                                   double max_gap_s) {
  const bool use_acc = std::isfinite(cfg.acc_std_max_counts);
  // The usable samples, as offsets from the first (exact prefix sums of small numbers).
  std::vector<std::int64_t> t;
  std::vector<std::array<double, 6>> v;
  for (const RawSample& s : log.samples) {
    const auto f = classify_all(s);
    if (!triad_ok(f, telemetry::kGyroX)) continue;
    if (use_acc && !triad_ok(f, telemetry::kAccX)) continue;
    t.push_back(s.time_us);
    std::array<double, 6> x{s.value[telemetry::kGyroX], s.value[telemetry::kGyroY], s.value[telemetry::kGyroZ],
                            use_acc ? s.value[telemetry::kAccX] : 0.0, use_acc ? s.value[telemetry::kAccY] : 0.0,
                            use_acc ? s.value[telemetry::kAccZ] : 0.0};
    v.push_back(x);
  }
  const std::size_t n = t.size();
  if (n < 2) return std::nullopt;
  const std::array<double, 6> ref = v[0];
  std::vector<std::array<double, 6>> s1(n + 1), s2(n + 1);
  std::vector<std::size_t> gaps(n, 0);  // gaps[k]: number of gaps between samples 0..k
  s1[0].fill(0.0);
  s2[0].fill(0.0);
  const auto max_gap_us = math::to_signed_microseconds(max_gap_s);
  for (std::size_t k = 0; k < n; ++k) {
    for (std::size_t c = 0; c < 6; ++c) {
      const double d = v[k][c] - ref[c];
      s1[k + 1][c] = s1[k][c] + d;
      s2[k + 1][c] = s2[k][c] + d * d;
    }
    if (k > 0) gaps[k] = gaps[k - 1] + (t[k] - t[k - 1] > max_gap_us ? 1U : 0U);
  }
  const auto window_us = math::to_signed_microseconds(cfg.min_duration_s);
  // Window [i, j]: j the first sample at least min_duration after i.
  auto window_end = [&](std::size_t i, std::size_t from) -> std::optional<std::size_t> {
    std::size_t j = std::max(from, i + 1);
    while (j < n && t[j] - t[i] < window_us) ++j;
    if (j >= n) return std::nullopt;
    return j;
  };
  auto is_static = [&](std::size_t i, std::size_t j) {
    if (gaps[j] != gaps[i]) return false;
    const double m = static_cast<double>(j - i + 1);
    for (std::size_t c = 0; c < 6; ++c) {
      if (c >= 3 && !use_acc) break;
      const double sum = s1[j + 1][c] - s1[i][c];
      const double sum2 = s2[j + 1][c] - s2[i][c];
      const double var = std::max((sum2 - sum * sum / m) / (m - 1.0), 0.0);
      const double limit = c < 3 ? cfg.gyro_std_max_counts : cfg.acc_std_max_counts;
      if (std::sqrt(var) > limit) return false;
    }
    return true;
  };
  std::size_t j = 1;
  for (std::size_t i = 0; i + 1 < n; ++i) {
    const std::optional<std::size_t> ji = window_end(i, j);
    if (!ji) return std::nullopt;
    j = *ji;
    if (!is_static(i, j)) continue;
    // Extend while the next windows are static too, up to max_duration.
    std::size_t end = j;
    std::size_t jj = j;
    for (std::size_t k = i + 1; k + 1 < n; ++k) {
      const std::optional<std::size_t> jk = window_end(k, jj);
      if (!jk || !is_static(k, *jk)) break;
      if (std::isfinite(cfg.max_duration_s) &&
          static_cast<double>(t[*jk] - t[i]) > cfg.max_duration_s * 1e6) {
        break;
      }
      jj = *jk;
      end = jj;
    }
    StaticSegment seg = measure_static_segment(log, t[i], t[end]);
    seg.detected = true;
    return seg;
  }
  return std::nullopt;
}

StaticSegment measure_static_segment(const RawLog& log, std::int64_t start_us, std::int64_t end_us) {
  Moments gyro;
  Moments acc;
  for (const RawSample& s : log.samples) {
    if (s.time_us < start_us || s.time_us > end_us) continue;
    const auto f = classify_all(s);
    if (triad_ok(f, telemetry::kGyroX)) gyro.add(&s.value[telemetry::kGyroX]);
    if (triad_ok(f, telemetry::kAccX)) acc.add(&s.value[telemetry::kAccX]);
  }
  if (gyro.n < 2) {
    throw io::InputError(log.source, 0, "static_segment.t_start_s",
                         "the static segment [" + std::to_string(math::to_seconds(start_us)) + ", " +
                             std::to_string(math::to_seconds(end_us)) +
                             "] s holds fewer than two valid gyro samples");
  }
  StaticSegment seg;
  seg.start_us = start_us;
  seg.end_us = end_us;
  seg.gyro_samples = gyro.n;
  seg.gyro_mean_counts = gyro.mean();
  seg.gyro_std_counts = gyro.stddev();
  seg.acc_samples = acc.n;
  if (acc.n > 0) {
    seg.acc_mean_counts = acc.mean();
    seg.acc_std_counts = acc.stddev();
  }
  return seg;
}

CalibrationConfig apply_static_segment(const CalibrationConfig& config, const StaticSegment& segment) {
  CalibrationConfig c = config;
  c.gyro.zero_counts = segment.gyro_mean_counts;  // 9-1-1: rate zero at rest (earth rate < 0.01 count)
  if (segment.acc_samples > 0) {
    const Eigen::Vector3d f = math::specific_force_at_rest(config.static_segment.roll_rad, config.static_segment.pitch_rad,
                                                           config.accelerometer.gravity_m_s2);  // (8-1)
    for (std::size_t k = 0; k < 3; ++k) {
      // 9-1-2: the reading at rest minus what the static specific force (8-1) explains.
      c.accelerometer.zero_counts[k] =
          segment.acc_mean_counts[k] - f(static_cast<Eigen::Index>(k)) / config.accelerometer.scale_m_s2_per_count[k];
    }
  }
  return c;
}

// ---------------------------------------------------------------------------------------------
// Streaming.

StreamCalibrator::StreamCalibrator(const CalibrationConfig& config) : config_(config) {
  validate(config_);
  for (int k = 0; k < kIrChannelCount; ++k) {
    const IrTypeParams& t = config_.ir.params(static_cast<IrChannel>(k));
    ir_.emplace_back(t.max_window, t.median_window);
  }
  if (config_.ir.downward_pair) {
    const double r4 = config_.ir.params(IrChannel::kZ1).max_range_m;
    const double r5 = config_.ir.params(IrChannel::kZ2).max_range_m;
    near_channel_ = r5 <= r4 ? 5 : 4;
    far_channel_ = near_channel_ == 5 ? 4 : 5;
  }
}

double StreamCalibrator::ir_channel(int k, const RawSample& s, SampleFault fault) {
  if (fault != SampleFault::kNone) return kNaN;
  IrChannelCounters& c = counters_.ir[sz(k)];
  const auto max_gap_us = math::to_signed_microseconds(config_.ir.max_gap_s);
  std::optional<std::int64_t>& last = ir_last_us_[sz(k)];
  if (last && s.time_us - *last > max_gap_us) {
    ir_[sz(k)].reset();
    ++c.gap_resets;
  }
  last = s.time_us;
  ++c.pushed;
  const std::optional<double> pre = ir_[sz(k)].push(s.value[sz(telemetry::kIrX1 + k)]);  // 9-1-4
  if (!pre) {
    ++c.warmup;
    return kNaN;
  }
  const IrTypeParams& type = config_.ir.params(static_cast<IrChannel>(k));
  std::optional<double> d = ir_counts_to_distance(type.curve, *pre);  // (9-1)
  if (d) *d += type.bias_correction_m;
  if (!d || !std::isfinite(*d) || *d < type.min_range_m || *d > type.max_range_m) {
    ++c.out_of_range;
    return kNaN;
  }
  ++c.ok;
  return *d;
}

std::optional<records::SensorSample> StreamCalibrator::push(const RawSample& s) {
  using namespace telemetry;
  ++counters_.rows_in;
  if (s.time_us < 0) {
    ++counters_.rows_time_negative;
    return std::nullopt;
  }
  if (last_time_us_ && s.time_us <= *last_time_us_) {
    ++counters_.rows_time_not_increasing;
    return std::nullopt;
  }
  last_time_us_ = s.time_us;

  const auto f = classify_all(s);
  for (std::size_t a = 0; a < kAddressCount; ++a) {
    AddressCounters& c = counters_.address[a];
    if (f[a] == SampleFault::kAbsent) continue;
    ++c.present;
    if (f[a] == SampleFault::kNone) ++c.accepted;
    if (f[a] == SampleFault::kOutOfFormat) ++c.out_of_format;
    if (f[a] == SampleFault::kClipped) ++c.clipped;
  }

  records::SensorSample row;
  row.time_us = static_cast<std::uint64_t>(s.time_us);
  row.line = s.line;

  if (f[kRcThrottle] == SampleFault::kNone) {
    throttle_ = rc_ticks_to_throttle(config_.rc, s.value[kRcThrottle]);
    throttle_us_ = s.time_us;
  }

  // Gyro (9-1-1) and accelerometer (9-1-2): zero removed, App. C scale.
  if (triad_ok(f, kGyroX)) {
    Eigen::Vector3d w;
    for (int k = 0; k < 3; ++k) w(k) = gyro_to_si(config_.gyro, k, s.value[sz(kGyroX + k)]);
    // The config's ranges keep every product finite; a value that is not is never written.
    if (w.allFinite()) {
      row.gyro_rad_s = w;
      ++counters_.gyro.ok;
    } else {
      ++counters_.gyro.rejected;
    }
  } else if (triad_any(f, kGyroX)) {
    ++counters_.gyro.rejected;
  }
  if (triad_ok(f, kAccX)) {
    Eigen::Vector3d acc;
    for (int k = 0; k < 3; ++k) acc(k) = accel_to_si(config_.accelerometer, k, s.value[sz(kAccX + k)]);
    if (acc.allFinite()) {
      row.acc_m_s2 = acc;
      ++counters_.accelerometer.ok;
    } else {
      ++counters_.accelerometer.rejected;
    }
  } else if (triad_any(f, kAccX)) {
    ++counters_.accelerometer.rejected;
  }

  // Magnetometer (9-1-3): throttle effect removed, then normalised.
  if (triad_ok(f, kMagX)) {
    const auto max_age_us = math::to_signed_microseconds(config_.magnetometer.throttle_max_age_s);
    const bool need_throttle = config_.magnetometer.throttle_correction;
    if (need_throttle && (!throttle_ || s.time_us - throttle_us_ > max_age_us)) {
      ++counters_.mag_no_throttle;
      ++counters_.magnetometer.rejected;
    } else {
      const Eigen::Vector3d counts(s.value[kMagX], s.value[kMagY], s.value[kMagZ]);
      const std::optional<Eigen::Vector3d> m =
          normalised(mag_corrected_counts(config_.magnetometer, counts, throttle_.value_or(0.0)));
      if (m) {
        row.mag = *m;
        ++counters_.magnetometer.ok;
      } else {
        ++counters_.mag_zero_norm;
        ++counters_.magnetometer.rejected;
      }
    }
  } else if (triad_any(f, kMagX)) {
    ++counters_.magnetometer.rejected;
  }

  // IR (9-1-4).
  std::array<double, kIrChannelCount> d{};
  for (int k = 0; k < kIrChannelCount; ++k) d[sz(k)] = ir_channel(k, s, f[sz(kIrX1 + k)]);
  if (config_.ir.downward_pair) {
    const double near = d[sz(near_channel_)];
    const double far = d[sz(far_channel_)];
    double fused = kNaN;
    if (!std::isnan(near) && near < config_.ir.fuse_switch_m) {
      fused = near;  // below the switch distance: the GP2Y0A02YK
      ++counters_.fused_near;
    } else if (!std::isnan(far)) {
      fused = far;
      ++counters_.fused_far;
    } else if (!std::isnan(near)) {
      fused = near;  // the long-range sensor has nothing: the short one up to its own range
      ++counters_.fused_near;
    }
    d[4] = fused;
    d[5] = kNaN;
  }
  for (int k = 0; k < kIrChannelCount; ++k) {
    double v = d[sz(k)];
    if (!std::isnan(v) && config_.ir.lever_arm_correction) {
      v += ir_lever_arm_m(config_.ir, static_cast<IrChannel>(k));  // App. C: range from the CoG
    }
    if (!std::isnan(v)) row.ir_m[sz(k)] = v;
  }

  if (row.any()) {
    ++counters_.rows_out;
  } else {
    ++counters_.rows_empty;
  }
  return row;
}

// ---------------------------------------------------------------------------------------------
// Batch and files.

CalibrationResult calibrate(const RawLog& log, const CalibrationConfig& config) {
  try {
    validate(config);
  } catch (const std::invalid_argument& e) {
    throw io::InputError("", 0, "", e.what());
  }
  CalibrationResult result;
  result.source = log.source;
  const StaticSegmentConfig& sc = config.static_segment;
  switch (sc.mode) {
    case StaticMode::kNone: break;
    case StaticMode::kRange:
      result.segment = measure_static_segment(log, math::to_signed_microseconds(sc.t_start_s), math::to_signed_microseconds(sc.t_end_s));
      break;
    case StaticMode::kAuto:
      result.segment = detect_static_segment(log, sc);
      if (!result.segment) {
        throw io::InputError(log.source, 0, "static_segment.mode",
                             "no static segment found (no " + std::to_string(sc.min_duration_s) +
                                 " s with every gyro axis's standard deviation <= " +
                                 std::to_string(sc.gyro_std_max_counts) +
                                 " counts); give static_segment.mode: range with t_start_s and t_end_s, "
                                 "or mode: none to use the configured zero_counts");
      }
      break;
  }
  result.applied = result.segment ? apply_static_segment(config, *result.segment) : config;
  StreamCalibrator cal(result.applied);
  result.rows.reserve(log.samples.size());
  for (const RawSample& s : log.samples) {
    std::optional<records::SensorSample> row = cal.push(s);
    if (row && row->any()) result.rows.push_back(*row);
  }
  result.counters = cal.counters();
  result.counters.rows_unreadable = log.unreadable_rows.size();
  result.columns.mag_unit = "norm";
  for (std::size_t k = 0; k < records::kIrCount; ++k) result.columns.ir[k] = true;
  if (result.applied.ir.downward_pair) result.columns.ir[static_cast<std::size_t>(math::IrSensor::kZ2)] = false;  // fused into Z1 (9-1-4)
  return result;
}

void write_sensors_csv(const std::string& path, const CalibrationResult& result) {
  records::SensorCsvWriter w(path, result.columns);
  for (const records::SensorSample& r : result.rows) w.write(r);
  w.commit();
}

io::JsonObject calibration_summary_json(const CalibrationResult& r) {
  using ull = unsigned long long;
  auto vec = [](const std::array<double, 3>& a) { return std::vector<double>(a.begin(), a.end()); };
  const CalibrationCounters& c = r.counters;
  io::JsonObject j;
  j.add("source", r.source);
  j.add("rows_in", static_cast<ull>(c.rows_in));
  j.add("rows_out", static_cast<ull>(c.rows_out));
  j.add("rows_empty", static_cast<ull>(c.rows_empty));
  j.add("rows_time_not_increasing", static_cast<ull>(c.rows_time_not_increasing));
  j.add("rows_time_negative", static_cast<ull>(c.rows_time_negative));
  j.add("rows_unreadable", static_cast<ull>(c.rows_unreadable));
  j.add("faulty_samples", static_cast<ull>(c.faulty_samples()));

  io::JsonObject seg;
  seg.add("mode", std::string(static_mode_name(r.applied.static_segment.mode)));
  if (r.segment) {
    seg.add("detected", r.segment->detected);
    seg.add("t_start_s", math::to_seconds(r.segment->start_us));
    seg.add("t_end_s", math::to_seconds(r.segment->end_us));
    seg.add("gyro_samples", static_cast<ull>(r.segment->gyro_samples));
    seg.add("acc_samples", static_cast<ull>(r.segment->acc_samples));
    seg.add("gyro_mean_counts", vec(r.segment->gyro_mean_counts));
    seg.add("gyro_std_counts", vec(r.segment->gyro_std_counts));
    seg.add("acc_mean_counts", vec(r.segment->acc_mean_counts));
    seg.add("acc_std_counts", vec(r.segment->acc_std_counts));
  }
  j.add("static_segment", seg);

  io::JsonObject zeros;
  zeros.add("gyro_zero_counts", vec(r.applied.gyro.zero_counts));
  zeros.add("acc_zero_counts", vec(r.applied.accelerometer.zero_counts));
  j.add("zeros", zeros);

  io::JsonObject addresses;
  for (const telemetry::AddressInfo& info : telemetry::kAddressMap) {
    const AddressCounters& a = c.address[info.address];
    io::JsonObject o;
    o.add("present", static_cast<ull>(a.present));
    o.add("accepted", static_cast<ull>(a.accepted));
    o.add("out_of_format", static_cast<ull>(a.out_of_format));
    o.add("clipped", static_cast<ull>(a.clipped));
    addresses.add(std::string(info.name), o);
  }
  j.add("addresses", addresses);

  auto triad = [](const TriadCounters& t) {
    io::JsonObject o;
    o.add("ok", static_cast<ull>(t.ok));
    o.add("rejected", static_cast<ull>(t.rejected));
    return o;
  };
  j.add("gyro", triad(c.gyro));
  j.add("accelerometer", triad(c.accelerometer));
  io::JsonObject mag = triad(c.magnetometer);
  mag.add("no_throttle", static_cast<ull>(c.mag_no_throttle));
  mag.add("zero_norm", static_cast<ull>(c.mag_zero_norm));
  j.add("magnetometer", mag);

  io::JsonObject ir;
  for (int k = 0; k < kIrChannelCount; ++k) {
    const IrChannelCounters& ic = c.ir[sz(k)];
    io::JsonObject o;
    o.add("type", std::string(ir_type_name(r.applied.ir.channel_type[sz(k)])));
    o.add("pushed", static_cast<ull>(ic.pushed));
    o.add("warmup", static_cast<ull>(ic.warmup));
    o.add("out_of_range", static_cast<ull>(ic.out_of_range));
    o.add("ok", static_cast<ull>(ic.ok));
    o.add("gap_resets", static_cast<ull>(ic.gap_resets));
    ir.add("ir_" + std::string(ir_channel_name(static_cast<IrChannel>(k))), o);
  }
  ir.add("downward_pair", r.applied.ir.downward_pair);
  ir.add("fused_near", static_cast<ull>(c.fused_near));
  ir.add("fused_far", static_cast<ull>(c.fused_far));
  ir.add("lever_arm_correction", r.applied.ir.lever_arm_correction);
  j.add("ir", ir);
  return j;
}

void write_calibration_summary(const std::string& path, const CalibrationResult& result) {
  io::write_text_file(path, calibration_summary_json(result).str(2) + "\n");
}

void write_calibration_outputs(const std::string& dir, const CalibrationResult& result, const std::string& raw_file,
                               const std::string& calib_file) {
  write_sensors_csv(dir + "/sensors.csv", result);
  records::write_metadata(dir + "/meta.yaml", calibration_metadata(result, raw_file, calib_file));
  write_calibration_summary(dir + "/calibration.json", result);
}

CalibrationResult calibrate_files(const std::string& raw_csv, const std::string& calib_yaml,
                                  const std::string& out_dir) {
  const CalibrationConfig config = calib_yaml.empty() ? CalibrationConfig{} : load_calibration_config_file(calib_yaml);
  const RawLog log = read_raw_csv(raw_csv);
  CalibrationResult result = calibrate(log, config);
  write_calibration_outputs(out_dir.empty() ? std::string(".") : out_dir, result, raw_csv, calib_yaml);
  return result;
}

std::vector<records::SensorSample> rows_between(const std::vector<records::SensorSample>& rows, std::int64_t start_us,
                                                std::int64_t end_us) {
  std::vector<records::SensorSample> out;
  for (const records::SensorSample& r : rows) {
    const auto t = static_cast<std::int64_t>(r.time_us);
    if (t >= start_us && t <= end_us) out.push_back(r);
  }
  return out;
}

namespace {

// The median interval between the samples that have `has` [Hz as its inverse]; nullopt if fewer
// than two.
template <class Has>
std::optional<double> median_rate_hz(const std::vector<records::SensorSample>& rows, Has has) {
  std::vector<std::uint64_t> dt;
  std::optional<std::uint64_t> last;
  for (const records::SensorSample& r : rows) {
    if (!has(r)) continue;
    if (last) dt.push_back(r.time_us - *last);
    last = r.time_us;
  }
  if (dt.empty()) return std::nullopt;
  std::nth_element(dt.begin(), dt.begin() + static_cast<std::ptrdiff_t>(dt.size() / 2), dt.end());
  const std::uint64_t mid = dt[dt.size() / 2];
  return mid > 0 ? std::optional<double>(1.0 / math::to_seconds(mid)) : std::nullopt;
}

// |value| at the nearer rail of a 10-bit channel, the smallest over the three axes.
template <class ToSi>
double full_scale(ToSi to_si) {
  double fs = std::numeric_limits<double>::infinity();
  for (int k = 0; k < 3; ++k) fs = std::min({fs, std::abs(to_si(k, 0.0)), std::abs(to_si(k, 1023.0))});
  return fs;
}

// The part name as printed on the sensor (table 7-2), e.g. "GP2Y0A700K0F".
std::string part_name(IrType type) {
  std::string s(ir_type_name(type));
  for (char& c : s) {
    if (c >= 'a' && c <= 'z') c = static_cast<char>(c - 'a' + 'A');
  }
  return s;
}

}  // namespace

records::LogMetadata calibration_metadata(const CalibrationResult& result, const std::string& raw_file,
                                          const std::string& calib_file) {
  const CalibrationConfig& c = result.applied;
  records::LogMetadata m;
  m.source.tool = "quadnav calibrate";
  m.source.version = records::quadnav_version();
  m.source.description = "raw downlink counts calibrated to SI (9-1, App. C)";
  m.source.inputs.push_back(raw_file);
  if (!calib_file.empty()) m.source.inputs.push_back(calib_file);
  m.room = c.room;  // the calibration's room (App. C test room unless measured, `quadnav fit room`)
  records::MagnetometerMetadata mag;
  mag.unit = "norm";
  mag.normalised = true;  // 9-1-3
  mag.rate_hz = median_rate_hz(result.rows, [](const records::SensorSample& r) { return r.mag.has_value(); });
  m.magnetometer = mag;
  m.gyro.rate_hz = median_rate_hz(result.rows, [](const records::SensorSample& r) { return r.gyro_rad_s.has_value(); });
  m.gyro.full_scale = full_scale([&c](int k, double counts) { return gyro_to_si(c.gyro, k, counts); });
  m.accelerometer.rate_hz =
      median_rate_hz(result.rows, [](const records::SensorSample& r) { return r.acc_m_s2.has_value(); });
  m.accelerometer.full_scale =
      full_scale([&c](int k, double counts) { return accel_to_si(c.accelerometer, k, counts); });
  for (std::size_t k = 0; k < records::kIrCount; ++k) {
    if (!result.columns.ir[k]) continue;
    const auto channel = static_cast<IrChannel>(k);
    const IrTypeParams& p = c.ir.params(channel);
    records::IrSensorMetadata d;
    d.type = part_name(c.ir.channel_type[k]);
    d.min_range_m = p.min_range_m;
    d.max_range_m = p.max_range_m;
    d.rate_hz = p.update_rate_hz;
    if (k == static_cast<std::size_t>(math::IrSensor::kZ1) && c.ir.downward_pair) {  // 9-1-4: Z1 and Z2 fused
      const IrTypeParams& q = c.ir.params(IrChannel::kZ2);
      d.type += "+" + part_name(c.ir.channel_type[static_cast<std::size_t>(IrChannel::kZ2)]);
      d.min_range_m = std::min(p.min_range_m, q.min_range_m);
      d.max_range_m = std::max(p.max_range_m, q.max_range_m);
      d.rate_hz = std::max(p.update_rate_hz, q.update_rate_hz);
    }
    // Ranges from the sensor's mounting point unless the lever arm was added (App. C).
    const double arm = c.ir.lever_arm_correction ? 0.0 : ir_lever_arm_m(c.ir, channel);
    d.offset_body_m = arm * math::ir_axis_body<double>(static_cast<math::IrSensor>(k));
    m.ir[k] = d;
  }
  return m;
}

}  // namespace quadnav::calibration
