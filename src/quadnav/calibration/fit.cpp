#include "quadnav/calibration/fit.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>

#include <Eigen/Dense>

#include "quadnav/calibration/adc.hpp"
#include "quadnav/io/error.hpp"
#include "quadnav/io/output.hpp"
#include "quadnav/math/rotation.hpp"
#include "quadnav/math/time.hpp"

namespace quadnav::calibration {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

[[noreturn]] void bad(const std::string& key, const std::string& what, std::size_t line = 0) {
  throw io::InputError("", line, key, what);
}

void ir_residuals(std::span<const IrPair> pairs, IrFitResult& r) {
  double sm = 0.0;
  double sc = 0.0;
  double mx = 0.0;
  for (const IrPair& p : pairs) {
    const double em = p.distance_m - (r.curve.a_count_m / p.raw_counts + r.curve.b_m);
    const double ec = p.raw_counts - r.curve.a_count_m / (p.distance_m - r.curve.b_m);
    sm += em * em;
    sc += ec * ec;
    mx = std::max(mx, std::fabs(em));
  }
  const double n = static_cast<double>(pairs.size());
  r.rms_residual_m = std::sqrt(sm / n);
  r.rms_residual_counts = std::sqrt(sc / n);
  r.max_abs_residual_m = mx;
}

}  // namespace

Eigen::Vector2d ir_counts_jacobian(const IrCurve& curve, double distance_m) {
  const double q = 1.0 / (distance_m - curve.b_m);
  return {q, curve.a_count_m * q * q};
}

IrFitResult fit_ir_curve(std::span<const IrPair> pairs, IrFitMethod method) {
  if (pairs.size() < 3) bad("ir pairs", std::string("need at least 3 (raw, distance) pairs, got ").append(std::to_string(pairs.size())));
  std::set<double> distances;
  double d_min = std::numeric_limits<double>::infinity();
  for (const IrPair& p : pairs) {
    if (!std::isfinite(p.raw_counts) || !(p.raw_counts > 0.0)) {
      bad("raw_counts", "every raw count must be a finite number > 0", p.line);
    }
    if (!std::isfinite(p.distance_m) || !(p.distance_m > 0.0)) {
      bad("distance_m", "every distance must be a finite number > 0", p.line);
    }
    distances.insert(p.distance_m);
    d_min = std::min(d_min, p.distance_m);
  }
  if (distances.size() < 2) bad("distance_m", "need at least 2 distinct distances");

  // 9-1-4: d linear in 1/IR; weighted by IR^4 unless the thesis's plain fit is asked for.
  const bool weighted = method != IrFitMethod::kLinearInverse;
  double w_max = 0.0;
  for (const IrPair& p : pairs) w_max = std::max(w_max, p.raw_counts);
  const auto n = static_cast<Eigen::Index>(pairs.size());
  Eigen::MatrixXd A(n, 2);
  Eigen::VectorXd y(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const IrPair& p = pairs[static_cast<std::size_t>(i)];
    const double sw = weighted ? (p.raw_counts / w_max) * (p.raw_counts / w_max) : 1.0;  // sqrt of IR^4, scaled
    A(i, 0) = sw / p.raw_counts;
    A(i, 1) = sw;
    y(i) = sw * p.distance_m;
  }
  const Eigen::Vector2d lin = A.colPivHouseholderQr().solve(y);
  IrFitResult r;
  r.pairs = pairs.size();
  r.method = method;
  r.curve = IrCurve{lin(0), lin(1)};

  if (method == IrFitMethod::kNonlinearCounts) {
    // Levenberg-Marquardt on r_i = IR_i - a / (d_i - b).
    double a = lin(0);
    double b = std::min(lin(1), d_min - 1e-3);
    auto cost = [&](double aa, double bb) {
      double s = 0.0;
      for (const IrPair& p : pairs) {
        const double e = p.raw_counts - aa / (p.distance_m - bb);
        s += e * e;
      }
      return s;
    };
    double c = cost(a, b);
    double lambda = 1e-3;
    bool done = false;
    for (int it = 0; it < 200 && !done; ++it) {
      Eigen::Matrix2d JtJ = Eigen::Matrix2d::Zero();
      Eigen::Vector2d Jtr = Eigen::Vector2d::Zero();
      for (const IrPair& p : pairs) {
        const double e = p.raw_counts - a / (p.distance_m - b);
        const Eigen::Vector2d J = -ir_counts_jacobian(IrCurve{a, b}, p.distance_m);  // d e / d(a, b)
        JtJ += J * J.transpose();
        Jtr += J * e;
      }
      bool accepted = false;
      for (int tries = 0; tries < 30 && !accepted; ++tries) {
        Eigen::Matrix2d M = JtJ;
        M.diagonal() *= 1.0 + lambda;
        const Eigen::Vector2d step = -M.ldlt().solve(Jtr);
        const double a1 = a + step(0);
        const double b1 = b + step(1);
        const double c1 = (b1 < d_min && a1 > 0.0) ? cost(a1, b1) : std::numeric_limits<double>::infinity();
        if (c1 <= c) {
          done = std::fabs(step(0)) <= 1e-12 * std::fabs(a) && std::fabs(step(1)) <= 1e-12;
          a = a1;
          b = b1;
          c = c1;
          lambda = std::max(lambda / 10.0, 1e-12);
          accepted = true;
          r.iterations = it + 1;
        } else {
          lambda *= 10.0;
        }
      }
      if (!accepted) done = true;  // no step lowers the cost: a minimum to machine precision
    }
    r.curve = IrCurve{a, b};
  }
  if (!(r.curve.a_count_m > 0.0) || !(r.curve.b_m < d_min)) {
    bad("ir pairs", "the fit is degenerate (a <= 0 or the pole b at or beyond the nearest distance)");
  }
  ir_residuals(pairs, r);
  return r;
}

std::vector<IrPair> ir_pairs_from_table(const io::CsvTable& table, const std::string& raw_column,
                                        const std::string& distance_column) {
  const auto rc = table.column(raw_column);
  const auto dc = table.column(distance_column);
  if (!rc) throw io::InputError(table.file, 1, raw_column, "no column '" + raw_column + "'");
  if (!dc) throw io::InputError(table.file, 1, distance_column, "no column '" + distance_column + "'");
  std::vector<IrPair> pairs;
  for (std::size_t i = 0; i < table.rows.size(); ++i) {
    const double raw = table.rows[i][*rc];
    const double d = table.rows[i][*dc];
    if (std::isnan(raw) || std::isnan(d)) continue;
    pairs.push_back({raw, d, i < table.row_lines.size() ? table.row_lines[i] : 0});
  }
  return pairs;
}

// ---------------------------------------------------------------------------------------------

ThrottleFitResult fit_throttle_polynomial(std::span<const ThrottleSample> samples, const ThrottleFitOptions& options) {
  if (samples.size() < 3) bad("throttle sweep", std::string("need at least 3 samples, got ").append(std::to_string(samples.size())));
  ThrottleFitResult r;
  r.samples = samples.size();
  r.throttle_min = std::numeric_limits<double>::infinity();
  r.throttle_max = -std::numeric_limits<double>::infinity();
  std::set<double> distinct;
  for (const ThrottleSample& s : samples) {
    if (!std::isfinite(s.throttle) || !std::isfinite(s.mag_counts[0]) || !std::isfinite(s.mag_counts[1]) ||
        !std::isfinite(s.mag_counts[2])) {
      bad("throttle sweep", "non-finite sample");
    }
    r.throttle_min = std::min(r.throttle_min, s.throttle);
    r.throttle_max = std::max(r.throttle_max, s.throttle);
    if (distinct.size() < 3) distinct.insert(s.throttle);
  }
  if (distinct.size() < 3) bad("throttle sweep", "need at least 3 distinct throttle values for a quadratic");
  if (r.throttle_max - r.throttle_min < 0.2) {
    bad("throttle sweep", "the throttle spans only " + std::to_string(r.throttle_max - r.throttle_min) +
                              " (need >= 0.2 of full scale)");
  }
  if (options.baseline_counts) {
    r.baseline_counts = *options.baseline_counts;
  } else {
    std::array<double, 3> sum{};
    for (const ThrottleSample& s : samples) {
      if (s.throttle > options.baseline_max_throttle) continue;
      for (std::size_t k = 0; k < 3; ++k) sum[k] += s.mag_counts[k];
      ++r.baseline_samples;
    }
    if (r.baseline_samples == 0) {
      bad("throttle sweep", "no samples at throttle <= " + std::to_string(options.baseline_max_throttle) +
                                " for the baseline; give the baseline field");
    }
    for (std::size_t k = 0; k < 3; ++k) r.baseline_counts[k] = sum[k] / static_cast<double>(r.baseline_samples);
  }
  const auto n = static_cast<Eigen::Index>(samples.size());
  Eigen::MatrixXd A(n, 3);
  Eigen::MatrixXd Y(n, 3);
  for (Eigen::Index i = 0; i < n; ++i) {
    const ThrottleSample& s = samples[static_cast<std::size_t>(i)];
    A(i, 0) = s.throttle * s.throttle;
    A(i, 1) = s.throttle;
    A(i, 2) = 1.0;
    for (Eigen::Index k = 0; k < 3; ++k) {
      Y(i, k) = s.mag_counts[static_cast<std::size_t>(k)] - r.baseline_counts[static_cast<std::size_t>(k)];
    }
  }
  const Eigen::MatrixXd C = A.colPivHouseholderQr().solve(Y);  // 9-1-3: second-order polynomial per axis
  const Eigen::MatrixXd E = Y - A * C;
  for (std::size_t k = 0; k < 3; ++k) {
    const auto kk = static_cast<Eigen::Index>(k);
    for (std::size_t c = 0; c < 3; ++c) r.poly_counts[k][c] = C(static_cast<Eigen::Index>(c), kk);
    r.rms_residual_counts[k] = std::sqrt(E.col(kk).squaredNorm() / static_cast<double>(n));
  }
  return r;
}

std::vector<ThrottleSample> throttle_sweep_from_raw(const RawLog& log, const CalibrationConfig& config) {
  using namespace telemetry;
  std::vector<ThrottleSample> out;
  std::optional<double> throttle;
  std::int64_t throttle_us = 0;
  const auto max_age_us = math::to_signed_microseconds(config.magnetometer.throttle_max_age_s);
  for (const RawSample& s : log.samples) {
    if (classify_sample(kRcThrottle, s.value[kRcThrottle]) == SampleFault::kNone) {
      throttle = rc_ticks_to_throttle(config.rc, s.value[kRcThrottle]);
      throttle_us = s.time_us;
    }
    bool mag_ok = true;
    for (std::uint8_t a = kMagX; a <= kMagZ; ++a) mag_ok = mag_ok && classify_sample(a, s.value[a]) == SampleFault::kNone;
    if (!mag_ok || !throttle || s.time_us - throttle_us > max_age_us) continue;
    out.push_back({*throttle, {s.value[kMagX], s.value[kMagY], s.value[kMagZ]}});
  }
  return out;
}

// ---------------------------------------------------------------------------------------------

InclinationResult fit_inclination(std::span<const Eigen::Vector3d> mag_body, double roll_rad, double pitch_rad) {
  const Eigen::Matrix3d R_level_body = math::dcm_from_euler(roll_rad, pitch_rad, 0.0);
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  std::vector<double> per_sample;
  per_sample.reserve(mag_body.size());
  for (const Eigen::Vector3d& m : mag_body) {
    const std::optional<Eigen::Vector3d> u = normalised(m);
    if (!u) continue;
    const Eigen::Vector3d level = R_level_body * *u;
    sum += level;
    per_sample.push_back(std::asin(std::clamp(level(2), -1.0, 1.0)));
  }
  if (per_sample.empty()) bad("magnetometer", "no valid magnetometer samples in the static segment");
  const std::optional<Eigen::Vector3d> mean = normalised(sum);
  if (!mean) bad("magnetometer", "the mean field is zero");
  InclinationResult r;
  r.samples = per_sample.size();
  r.inclination_rad = std::asin(std::clamp((*mean)(2), -1.0, 1.0));  // 5-3-3: i = asin(M_z)
  double s2 = 0.0;
  double m = 0.0;
  for (double v : per_sample) m += v;
  m /= static_cast<double>(per_sample.size());
  for (double v : per_sample) s2 += (v - m) * (v - m);
  r.spread_rad = per_sample.size() > 1 ? std::sqrt(s2 / static_cast<double>(per_sample.size() - 1)) : 0.0;
  return r;
}

InclinationResult fit_inclination(const std::vector<records::SensorSample>& rows, double roll_rad, double pitch_rad) {
  std::vector<Eigen::Vector3d> mag;
  for (const records::SensorSample& r : rows) {
    if (r.mag && r.mag->allFinite()) mag.push_back(*r.mag);
  }
  return fit_inclination(std::span<const Eigen::Vector3d>(mag), roll_rad, pitch_rad);
}

// ---------------------------------------------------------------------------------------------

RoomFitOptions room_fit_options(const CalibrationConfig& config) {
  RoomFitOptions o;
  if (config.ir.lever_arm_correction) {
    o.spacing_m = {0.0, 0.0, 0.0};
  } else {
    o.spacing_m = {2.0 * config.ir.offset_x_m, 2.0 * config.ir.offset_y_m, 2.0 * config.ir.offset_z_m};
  }
  return o;
}

RoomFitResult fit_room(const std::vector<records::SensorSample>& rows, const RoomFitOptions& options) {
  const double quarter = options.vehicle_psi_rad / (std::numbers::pi / 2.0);
  const double k_round = std::nearbyint(quarter);
  if (!std::isfinite(quarter) || std::fabs(quarter - k_round) > 1e-9) {
    bad("vehicle_psi", "the vehicle must stand square to a wall: its heading a multiple of 90 deg");
  }
  const bool swapped = (static_cast<long long>(std::fabs(k_round)) % 2) == 1;

  RoomFitResult r;
  std::array<double, kIrChannelCount> sum{};
  Eigen::Vector3d acc_sum = Eigen::Vector3d::Zero();
  std::vector<Eigen::Vector3d> mag;
  for (const records::SensorSample& row : rows) {
    for (std::size_t k = 0; k < static_cast<std::size_t>(kIrChannelCount); ++k) {
      const std::optional<double>& v = row.ir_m[k];
      if (!v || std::isnan(*v)) continue;
      sum[k] += *v;
      ++r.ir_samples[k];
    }
    if (row.acc_m_s2 && row.acc_m_s2->allFinite()) {
      acc_sum += *row.acc_m_s2;
      ++r.acc_samples;
    }
    if (row.mag && row.mag->allFinite()) mag.push_back(*row.mag);
  }
  for (std::size_t k = 0; k < sum.size(); ++k) {
    r.ir_mean_m[k] = r.ir_samples[k] > 0 ? sum[k] / static_cast<double>(r.ir_samples[k]) : kNaN;
  }
  if (options.tilt_from_accelerometer && r.acc_samples > 0) {
    const Eigen::Vector3d f = acc_sum / static_cast<double>(r.acc_samples);
    // (8-1): f = [g sin(theta), -g cos(theta) sin(phi), -g cos(theta) cos(phi)].
    r.pitch_rad = std::atan2(f(0), std::hypot(f(1), f(2)));
    r.roll_rad = std::atan2(-f(1), -f(2));
  }
  if (mag.empty()) bad("magnetometer", "no magnetometer samples in the static measurement");

  // (5-10): the ray's direction cosine on its wall's normal, for a heading of k x 90 deg.
  const double cx = std::cos(r.pitch_rad);
  const double cy = std::cos(r.roll_rad);
  const double cz = std::cos(r.roll_rad) * std::cos(r.pitch_rad);
  auto pair_sum = [&](int first, double spacing, double cosine) -> std::optional<double> {
    const double a = r.ir_mean_m[static_cast<std::size_t>(first)];
    const double b = r.ir_mean_m[static_cast<std::size_t>(first + 1)];
    if (std::isnan(a) || std::isnan(b)) return std::nullopt;
    return (a + b + spacing) * cosine;  // 10-2: x_room = X1 + X2 + sensor spacing
  };
  const std::optional<double> along_x_body = pair_sum(0, options.spacing_m[0], cx);
  const std::optional<double> along_y_body = pair_sum(2, options.spacing_m[1], cy);
  r.x_room_m = swapped ? along_y_body : along_x_body;
  r.y_room_m = swapped ? along_x_body : along_y_body;
  r.z_room_m = pair_sum(4, options.spacing_m[2], cz);

  // Tilt-compensated magnetic heading of the body x axis, then psi_room = h - psi + d.
  const Eigen::Matrix3d R_level_body = math::dcm_from_euler(r.roll_rad, r.pitch_rad, 0.0);
  Eigen::Vector3d m_sum = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& m : mag) {
    const std::optional<Eigen::Vector3d> u = normalised(m);
    if (u) m_sum += R_level_body * *u;
  }
  r.mag_samples = mag.size();
  const double heading = -std::atan2(m_sum(1), m_sum(0));
  r.psi_room_rad = math::wrap_pi(heading - options.vehicle_psi_rad + options.declination_rad);
  return r;
}

// ---------------------------------------------------------------------------------------------

namespace {

std::vector<records::SensorSample> static_rows(const RawLog& log, const CalibrationConfig& config) {
  const CalibrationResult r = calibrate(log, config);
  if (!r.segment) return r.rows;
  return rows_between(r.rows, r.segment->start_us, r.segment->end_us);
}

std::string yaml_number(double v) { return io::format_double(v); }

}  // namespace

InclinationResult fit_inclination_from_raw(const RawLog& log, const CalibrationConfig& config) {
  return fit_inclination(static_rows(log, config), config.static_segment.roll_rad, config.static_segment.pitch_rad);
}

RoomFitResult fit_room_from_raw(const RawLog& log, const CalibrationConfig& config, double vehicle_psi_rad,
                                double declination_rad) {
  RoomFitOptions o = room_fit_options(config);
  o.vehicle_psi_rad = vehicle_psi_rad;
  o.declination_rad = declination_rad;
  return fit_room(static_rows(log, config), o);
}

std::string ir_fit_yaml(const IrFitResult& fit, IrType type) {
  return "ir:\n  " + std::string(ir_type_name(type)) + ":\n    a_count_m: " + yaml_number(fit.curve.a_count_m) +
         "\n    b_m: " + yaml_number(fit.curve.b_m) + "\n";
}

std::string throttle_fit_yaml(const ThrottleFitResult& fit) {
  std::string s = "magnetometer:\n";
  const char* axis = "xyz";
  for (std::size_t k = 0; k < 3; ++k) {
    s += std::string("  throttle_poly_") + axis[k] + "_counts: [" + yaml_number(fit.poly_counts[k][0]) + ", " +
         yaml_number(fit.poly_counts[k][1]) + ", " + yaml_number(fit.poly_counts[k][2]) + "]\n";
  }
  return s;
}

std::string room_fit_yaml(const RoomFitResult& fit) {
  std::string s = "room:\n";
  if (fit.x_room_m) s += "  x_room_m: " + yaml_number(*fit.x_room_m) + "\n";
  if (fit.y_room_m) s += "  y_room_m: " + yaml_number(*fit.y_room_m) + "\n";
  if (fit.z_room_m) s += "  z_room_m: " + yaml_number(*fit.z_room_m) + "\n";
  s += "  psi_room_deg: " + yaml_number(math::rad_to_deg(fit.psi_room_rad)) + "\n";
  return s;
}

}  // namespace quadnav::calibration
