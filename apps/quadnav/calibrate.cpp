// quadnav calibrate RAW.csv [--calib CALIB.yaml] --out DIR  ->  DIR/sensors.csv (SI, ready for
// `quadnav estimate`) and DIR/calibration.json (segment, zeros, every rejected sample counted).
// docs/calibration.md.

#include <string>

#include <fmt/core.h>

#include "commands.hpp"
#include "quadnav/calibration/calibrate.hpp"
#include "quadnav/calibration/calibration_config.hpp"
#include "quadnav/math/time.hpp"

namespace quadnav::app {

void add_calibrate(CLI::App& app, const GlobalOptions& global, Command& run) {
  struct Options {
    std::string raw;
    std::string calib;
    std::string out;
  };
  auto opt = std::make_shared<Options>();
  CLI::App* sub = app.add_subcommand(
      "calibrate", "Raw counts (raw.csv of `quadnav decode`) to SI sensors.csv (9-1, App. C); write calibration.json");
  sub->add_option("raw", opt->raw, "raw.csv: t_s and one column of counts per table 8-2 address")->required();
  sub->add_option("--calib", opt->calib,
                  "Calibration constants (template configs/calibration.yaml; default: its App. C values)");
  sub->add_option("--out", opt->out, "Output directory")->required();
  sub->callback([opt, &global, &run] {
    run = [opt, &global] {
      // Read and compute everything before anything is created on disk.
      const calibration::CalibrationConfig config = opt->calib.empty()
                                                        ? calibration::CalibrationConfig{}
                                                        : calibration::load_calibration_config_file(opt->calib);
      const calibration::RawLog log = calibration::read_raw_csv(opt->raw);
      const calibration::CalibrationResult r = calibration::calibrate(log, config);
      make_output_dir(opt->out);
      calibration::write_calibration_outputs(opt->out, r, opt->raw, opt->calib);
      if (!global.quiet) {
        const calibration::CalibrationCounters& c = r.counters;
        fmt::print("calibrated {} with {}: {} packs in, {} rows out ({} empty, {} time not increasing, {} time negative, "
                   "{} unreadable)\n",
                   opt->raw, opt->calib.empty() ? std::string("the App. C defaults") : opt->calib, c.rows_in,
                   c.rows_out, c.rows_empty, c.rows_time_not_increasing, c.rows_time_negative, c.rows_unreadable);
        if (r.segment) {
          fmt::print("static segment {:.3f} s to {:.3f} s ({}): gyro zeros {:.2f} {:.2f} {:.2f} counts\n",
                     math::to_seconds(r.segment->start_us), math::to_seconds(r.segment->end_us),
                     r.segment->detected ? "detected" : "given", r.applied.gyro.zero_counts[0],
                     r.applied.gyro.zero_counts[1], r.applied.gyro.zero_counts[2]);
        } else {
          fmt::print("static segment: none (configured zero counts)\n");
        }
        fmt::print("rejected: {} faulty samples (out of format or clipped); triads rejected: gyro {}, "
                   "accelerometer {}, magnetometer {} (+{} without throttle, {} zero field)\n",
                   c.faulty_samples(), c.gyro.rejected, c.accelerometer.rejected, c.magnetometer.rejected,
                   c.mag_no_throttle, c.mag_zero_norm);
        std::string ir;
        for (int k = 0; k < calibration::kIrChannelCount; ++k) {
          const auto& ic = c.ir[static_cast<std::size_t>(k)];
          ir += fmt::format(" {} {}/{} ({} out of range)", calibration::ir_channel_name(static_cast<calibration::IrChannel>(k)),
                            ic.ok, ic.pushed, ic.out_of_range);
        }
        fmt::print("IR ranges written/valid counts:{}\n", ir);
        for (const auto& col : log.missing_columns) fmt::print("  column {} missing: all absent\n", col);
        for (const auto& col : log.ignored_columns) fmt::print("  column {} ignored\n", col);
        fmt::print("wrote {0}/sensors.csv {0}/meta.yaml {0}/calibration.json\n", opt->out);
      }
      return 0;
    };
  });
}

}  // namespace quadnav::app
