// quadnav fit ir|mag-throttle|inclination|room: the calibration constants a user measures on their
// own vehicle (9-1, App. C, 5-3-3, 10-2). Each prints the fitted constants as a YAML snippet that
// pastes into configs/calibration.yaml (inclination: into an estimation config); the fit's
// diagnostics are YAML comments, so the whole output pastes. docs/calibration.md.

#include <cmath>
#include <numbers>
#include <optional>
#include <string>
#include <vector>

#include <fmt/core.h>

#include "commands.hpp"
#include "quadnav/calibration/calibrate.hpp"
#include "quadnav/calibration/calibration_config.hpp"
#include "quadnav/calibration/fit.hpp"
#include "quadnav/io/csv.hpp"
#include "quadnav/io/error.hpp"
#include "quadnav/io/output.hpp"
#include "quadnav/math/time.hpp"

namespace quadnav::app {
namespace {

constexpr double kDeg = 180.0 / std::numbers::pi;

/// Options every fit of a raw log shares.
struct RawFitOptions {
  std::string raw;
  std::string calib;
  std::optional<double> from_s;
  std::optional<double> to_s;
  std::string out;
};

void add_raw_options(CLI::App* sub, RawFitOptions& o, const char* what) {
  sub->add_option("raw", o.raw, what)->required();
  sub->add_option("--calib", o.calib, "Calibration constants (default: the App. C values of configs/calibration.yaml)");
  sub->add_option("--from-s", o.from_s, "Use the raw log from this time on [s]");
  sub->add_option("--to-s", o.to_s, "Use the raw log up to this time [s]");
}

void add_out_option(CLI::App* sub, std::string& out) {
  sub->add_option("--out", out, "Also write the YAML snippet to this file (atomically)");
}

calibration::CalibrationConfig load_config(const RawFitOptions& o) {
  return o.calib.empty() ? calibration::CalibrationConfig{} : calibration::load_calibration_config_file(o.calib);
}

/// The log's time span restricted by --from-s/--to-s; throws when it is empty.
std::pair<double, double> segment(const calibration::RawLog& log, const RawFitOptions& o) {
  if (log.samples.empty()) throw io::InputError(o.raw, 0, "RAW.csv", "no readable rows");
  const double first = math::to_seconds(log.samples.front().time_us);
  const double last = math::to_seconds(log.samples.back().time_us);
  const double a = o.from_s.value_or(first), b = o.to_s.value_or(last);
  if (!(b > a)) throw io::InputError("", 0, "--to-s", fmt::format("the segment [{}, {}] s is empty", a, b));
  return {a, b};
}

/// With --from-s/--to-s the static segment is that range (mode range), else the config's.
void restrict_static_segment(calibration::CalibrationConfig& config, const calibration::RawLog& log,
                             const RawFitOptions& o) {
  if (!o.from_s && !o.to_s) return;
  const auto [a, b] = segment(log, o);
  config.static_segment.mode = calibration::StaticMode::kRange;
  config.static_segment.t_start_s = a;
  config.static_segment.t_end_s = b;
}

/// Prints the snippet (diagnostics first, as comments) and writes it to --out if given.
int emit(const GlobalOptions& global, const std::string& comments, const std::string& yaml, const std::string& out) {
  if (!out.empty()) io::write_text_file(out, comments + yaml);
  if (!global.quiet) {
    fmt::print("{}{}", comments, yaml);
  } else if (out.empty()) {
    fmt::print("{}", yaml);  // the result itself is not progress: printed even when quiet
  }
  return 0;
}

calibration::IrType parse_type(const std::string& s) {
  for (int t = 0; t < calibration::kIrTypeCount; ++t) {
    const auto type = static_cast<calibration::IrType>(t);
    if (s == calibration::ir_type_name(type)) return type;
  }
  throw io::InputError("", 0, "--type", "unknown IR type '" + s + "' (gp2y0a02yk or gp2y0a700k0f)");
}

void add_fit_ir(CLI::App* fit, const GlobalOptions& global, Command& run) {
  struct Options {
    std::string pairs, type, method{"nonlinear"}, raw_column{"raw_counts"}, distance_column{"distance_m"}, out;
  };
  auto opt = std::make_shared<Options>();
  CLI::App* sub = fit->add_subcommand(
      "ir", "IR curve (9-1) d = a / IR + b from (raw counts, distance) pairs of one sensor held at known distances");
  sub->add_option("pairs", opt->pairs, "CSV with a column of raw counts and one of distances [m] from the sensor's face")
      ->required();
  sub->add_option("--type", opt->type, "Sensor type the curve is for: gp2y0a02yk | gp2y0a700k0f")
      ->required()
      ->check(CLI::IsMember({"gp2y0a02yk", "gp2y0a700k0f"}));
  sub->add_option("--method", opt->method,
                  "nonlinear (least squares in counts, default) | weighted (line in 1/IR, weights IR^4) | "
                  "linear (the thesis's plain line in 1/IR)")
      ->check(CLI::IsMember({"nonlinear", "weighted", "linear"}));
  sub->add_option("--raw-column", opt->raw_column, "Column of raw counts")->capture_default_str();
  sub->add_option("--distance-column", opt->distance_column, "Column of distances [m]")->capture_default_str();
  add_out_option(sub, opt->out);
  sub->callback([opt, &global, &run] {
    run = [opt, &global] {
      const calibration::IrType type = parse_type(opt->type);
      const calibration::IrFitMethod method = opt->method == "linear"     ? calibration::IrFitMethod::kLinearInverse
                                              : opt->method == "weighted" ? calibration::IrFitMethod::kWeightedLinearInverse
                                                                          : calibration::IrFitMethod::kNonlinearCounts;
      const io::CsvTable table = io::read_csv(opt->pairs);
      const std::vector<calibration::IrPair> pairs =
          calibration::ir_pairs_from_table(table, opt->raw_column, opt->distance_column);
      const calibration::IrFitResult r = calibration::fit_ir_curve(pairs, method);
      const std::string comments = fmt::format(
          "# quadnav fit ir {} ({} method): {} pairs, {} rows skipped; {} iterations\n"
          "# residuals: rms {:.4f} m, max {:.4f} m, rms {:.3f} counts\n",
          opt->pairs, opt->method, r.pairs, table.skipped.size(), r.iterations, r.rms_residual_m,
          r.max_abs_residual_m, r.rms_residual_counts);
      return emit(global, comments, calibration::ir_fit_yaml(r, type), opt->out);
    };
  });
}

void add_fit_mag_throttle(CLI::App* fit, const GlobalOptions& global, Command& run) {
  struct Options {
    RawFitOptions raw;
    std::vector<double> baseline;
    double baseline_max_throttle{0.02};
  };
  auto opt = std::make_shared<Options>();
  CLI::App* sub = fit->add_subcommand(
      "mag-throttle",
      "Magnetometer throttle polynomials (9-1-3) from a throttle sweep with the vehicle tied down at one attitude");
  add_raw_options(sub, opt->raw, "raw.csv of the sweep (rc_throttle and mag_x/y/z)");
  sub->add_option("--baseline-counts", opt->baseline,
                  "Undisturbed field X,Y,Z [counts] (e.g. motors disconnected); default: the mean of the "
                  "samples at throttle <= --baseline-max-throttle")
      ->expected(3)
      ->delimiter(',');
  sub->add_option("--baseline-max-throttle", opt->baseline_max_throttle,
                  "Throttle at or below which a sample is baseline [0..1]")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1.0));
  add_out_option(sub, opt->raw.out);
  sub->callback([opt, &global, &run] {
    run = [opt, &global] {
      const calibration::CalibrationConfig config = load_config(opt->raw);
      calibration::RawLog log = calibration::read_raw_csv(opt->raw.raw);
      const auto [a, b] = segment(log, opt->raw);
      std::erase_if(log.samples, [a = a, b = b](const calibration::RawSample& s) {
        const double t = math::to_seconds(s.time_us);
        return t < a || t > b;
      });
      const std::vector<calibration::ThrottleSample> sweep = calibration::throttle_sweep_from_raw(log, config);
      calibration::ThrottleFitOptions fo;
      fo.baseline_max_throttle = opt->baseline_max_throttle;
      if (!opt->baseline.empty()) fo.baseline_counts = std::array<double, 3>{opt->baseline[0], opt->baseline[1], opt->baseline[2]};
      const calibration::ThrottleFitResult r = calibration::fit_throttle_polynomial(sweep, fo);
      const std::string comments = fmt::format(
          "# quadnav fit mag-throttle {}: {} samples over throttle {:.3f}..{:.3f}, {:.3f} s to {:.3f} s\n"
          "# baseline {} [{:.2f}, {:.2f}, {:.2f}] counts ({} samples)\n"
          "# rms residual x {:.2f}, y {:.2f}, z {:.2f} counts\n",
          opt->raw.raw, r.samples, r.throttle_min, r.throttle_max, a, b, fo.baseline_counts ? "given" : "measured",
          r.baseline_counts[0], r.baseline_counts[1], r.baseline_counts[2], r.baseline_samples,
          r.rms_residual_counts[0], r.rms_residual_counts[1], r.rms_residual_counts[2]);
      return emit(global, comments, calibration::throttle_fit_yaml(r), opt->raw.out);
    };
  });
}

void add_fit_inclination(CLI::App* fit, const GlobalOptions& global, Command& run) {
  auto opt = std::make_shared<RawFitOptions>();
  CLI::App* sub = fit->add_subcommand(
      "inclination",
      "Magnetic inclination i = asin(M_z) (5-3-3) from a static segment (the config's static_segment, or "
      "--from-s/--to-s), tilt from static_segment.roll_deg/pitch_deg");
  add_raw_options(sub, *opt, "raw.csv holding a static segment");
  add_out_option(sub, opt->out);
  sub->callback([opt, &global, &run] {
    run = [opt, &global] {
      calibration::CalibrationConfig config = load_config(*opt);
      const calibration::RawLog log = calibration::read_raw_csv(opt->raw);
      restrict_static_segment(config, log, *opt);
      const calibration::InclinationResult r = calibration::fit_inclination_from_raw(log, config);
      const std::string comments = fmt::format(
          "# quadnav fit inclination {}: {} magnetometer samples, spread {:.3f} deg\n"
          "# for the estimation config (quadnav estimate --config):\n",
          opt->raw, r.samples, r.spread_rad * kDeg);
      const std::string yaml =
          "magnetometer:\n  inclination_deg: " + io::format_double(r.inclination_rad * kDeg) + "\n";
      return emit(global, comments, yaml, opt->out);
    };
  });
}

void add_fit_room(CLI::App* fit, const GlobalOptions& global, Command& run) {
  struct Options {
    RawFitOptions raw;
    double heading_deg{0.0};
    double declination_deg{0.0};
  };
  auto opt = std::make_shared<Options>();
  CLI::App* sub = fit->add_subcommand(
      "room", "Room size and heading (10-2) from a static measurement with the vehicle square to a wall");
  add_raw_options(sub, opt->raw, "raw.csv holding the static measurement");
  sub->add_option("--heading-deg", opt->heading_deg,
                  "Heading of the vehicle's x axis in the room frame: 0, 90, 180 or 270 (-90)")
      ->required();
  sub->add_option("--declination-deg", opt->declination_deg, "Magnetic declination d (5-7) [deg]")
      ->capture_default_str();
  add_out_option(sub, opt->raw.out);
  sub->callback([opt, &global, &run] {
    run = [opt, &global] {
      calibration::CalibrationConfig config = load_config(opt->raw);
      const calibration::RawLog log = calibration::read_raw_csv(opt->raw.raw);
      restrict_static_segment(config, log, opt->raw);
      const calibration::RoomFitResult r =
          calibration::fit_room_from_raw(log, config, opt->heading_deg / kDeg, opt->declination_deg / kDeg);
      std::string comments = fmt::format(
          "# quadnav fit room {}: heading {} deg, roll {:.2f} deg, pitch {:.2f} deg, {} magnetometer samples\n"
          "# mean ranges [m]:",
          opt->raw.raw, opt->heading_deg, r.roll_rad * kDeg, r.pitch_rad * kDeg, r.mag_samples);
      for (int k = 0; k < calibration::kIrChannelCount; ++k) {
        const auto ks = static_cast<std::size_t>(k);
        comments += fmt::format(" {} {:.3f} ({})", calibration::ir_channel_name(static_cast<calibration::IrChannel>(k)),
                                r.ir_mean_m[ks], r.ir_samples[ks]);
      }
      comments += "\n";
      if (!r.z_room_m) comments += "# z_room_m needs an upward sensor (ir.downward_pair: false): not fitted\n";
      comments += "# the same room block pastes into an estimation config\n";
      return emit(global, comments, calibration::room_fit_yaml(r), opt->raw.out);
    };
  });
}

}  // namespace

void add_fit(CLI::App& app, const GlobalOptions& global, Command& run) {
  CLI::App* fit = app.add_subcommand("fit", "Fit calibration constants; print them as YAML for calibration.yaml");
  fit->require_subcommand(1);
  add_fit_ir(fit, global, run);
  add_fit_mag_throttle(fit, global, run);
  add_fit_inclination(fit, global, run);
  add_fit_room(fit, global, run);
}

}  // namespace quadnav::app
