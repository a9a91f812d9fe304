// quadnav sense REFERENCE.csv --log SENSORS.csv --out DIR [--setup FILE] [--ir SET] [--seed N]
// The IR rangers of a setup along a recorded trajectory (sensors::sense_along, issue 15 item 6),
// merged into a log of the same flight: DIR/sensors.csv (the log's rows, the sensed rangers'
// columns replaced), DIR/meta.yaml (the log's metadata with the room and the sensed rangers) and
// DIR/summary.json (per ranger: ticks, readings, ticks without a pose or a reading, cells replaced).
// The room is the setup's (its `room` key), else the log's metadata's, else App. A-2's; a setup
// room that contradicts the metadata is an input error naming both (--override-metadata: reported).

#include <cmath>
#include <filesystem>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>

#include <fmt/core.h>

#include "commands.hpp"
#include "quadnav/estimation/observability.hpp"
#include "quadnav/io/error.hpp"
#include "quadnav/io/output.hpp"
#include "quadnav/math/rotation.hpp"
#include "quadnav/records/metadata.hpp"
#include "quadnav/records/reference.hpp"
#include "quadnav/records/sensors_csv.hpp"
#include "quadnav/sensors/sense.hpp"
#include "quadnav/sim/scenario.hpp"

namespace quadnav::app {
namespace {

namespace fs = std::filesystem;

std::string room_text(const math::Room& r) {
  return fmt::format("{} x {} x {} m, psi_room {} deg", io::format_double(r.x_room_m), io::format_double(r.y_room_m),
                     io::format_double(r.z_room_m), io::format_double(math::rad_to_deg(r.psi_room_rad)));
}

bool same_room(const math::Room& a, const math::Room& b) {
  return std::abs(a.x_room_m - b.x_room_m) < 1e-9 && std::abs(a.y_room_m - b.y_room_m) < 1e-9 &&
         std::abs(a.z_room_m - b.z_room_m) < 1e-9 && std::abs(a.psi_room_rad - b.psi_room_rad) < 1e-12;
}

io::JsonObject sense_counts_json(const sensors::SenseCounts& c) {
  io::JsonObject o;
  o.add("ticks", c.ticks).add("readings", c.readings).add("no_pose", c.no_pose).add("no_reading", c.no_reading);
  o.add("replaced", c.replaced).add("superseded", c.superseded);
  return o;
}

}  // namespace

void add_sense(CLI::App& app, const GlobalOptions& global, Command& run) {
  struct Options {
    std::string reference, log, out, setup, ir, meta;
    std::optional<std::uint64_t> seed;
    double max_pose_gap_s{0.05};
    bool override_metadata{false};
  };
  auto opt = std::make_shared<Options>();
  CLI::App* sub = app.add_subcommand("sense", "IR ranges of a sensor setup along a recorded trajectory, merged into its log");
  sub->add_option("reference", opt->reference, "reference.csv or truth.csv with position and attitude (docs/log-format.md)")
      ->required();
  sub->add_option("--log", opt->log, "sensors.csv of the same flight to merge the ranges into (its IMU and magnetometer kept)")
      ->required();
  sub->add_option("--out", opt->out, "Output directory (sensors.csv, meta.yaml, summary.json)")->required();
  sub->add_option("--setup", opt->setup,
                  "YAML of the keys room, sensors and seed of the scenario format (default: the built-in "
                  "default flight's; the room of the log's metadata when it has one)");
  sub->add_option("--ir", opt->ir, "IR sensors to sense, e.g. X1,Y1,Z1 (default: every enabled ranger of the setup)");
  sub->add_option("--seed", opt->seed, "Seed of the rangers' noise (default: the setup's)");
  sub->add_option("--max-pose-gap", opt->max_pose_gap_s,
                  "Seconds between reference rows beyond which no pose is interpolated (default 0.05)")
      ->check(CLI::Range(1e-6, 1e3));
  sub->add_option("--meta", opt->meta, "The log's metadata (default: beside it, e.g. meta.yaml; docs/log-format.md)");
  sub->add_flag("--override-metadata", opt->override_metadata,
                "Use the setup's room where it contradicts the log's metadata (reported)");
  sub->callback([opt, &global, &run] {
    run = [opt, &global] {
      check_summary_owner(opt->out, "sense");
      const bool have_setup = !opt->setup.empty();
      const sim::SensorSetup setup = have_setup ? sim::load_sensor_setup(opt->setup) : sim::default_sensor_setup();
      const records::ReferenceLog reference = records::read_reference_log(opt->reference);
      const records::SensorLog log = records::read_sensor_log(opt->log);
      const std::optional<records::LogMetadata> meta =
          opt->meta.empty() ? records::find_metadata(opt->log) : records::read_metadata(opt->meta);

      sensors::SenseConfig cfg;
      cfg.sensors = setup.sensors;  // its room: the setup's, else App. A-2's
      std::string room_from = setup.room ? "the setup " + opt->setup : "no room in the setup or the log's metadata: App. A-2's";
      if (meta && meta->room) {
        if (!setup.room) {
          cfg.sensors.room = *meta->room;
          room_from = "the log's metadata " + meta->file;
        } else if (!same_room(*meta->room, *setup.room)) {
          if (!opt->override_metadata) {
            throw io::InputError(opt->setup, 0, "room",
                                 room_text(*setup.room) + " contradicts the log's metadata " + meta->where("room.x_room_m") +
                                     ": " + room_text(*meta->room) +
                                     "; leave the room out of the setup, or add --override-metadata");
          }
          room_from += " (over the log's metadata " + meta->file + ": --override-metadata)";
        }
      }
      cfg.ir_mask = 0;
      for (int s = 0; s < math::kIrSensorCount; ++s) {
        if (cfg.sensors.ir[static_cast<std::size_t>(s)].enabled) cfg.ir_mask |= static_cast<std::uint8_t>(1u << s);
      }
      if (!opt->ir.empty()) {
        estimation::IrMask asked = 0;
        try {
          asked = estimation::parse_ir_mask(opt->ir);
        } catch (const std::invalid_argument& e) {
          throw io::InputError("", 0, "--ir", e.what());
        }
        if (asked == 0) throw io::InputError("", 0, "--ir", "at least one IR sensor is needed (X1, X2, Y1, Y2, Z1, Z2)");
        if ((asked & ~cfg.ir_mask) != 0) {
          throw io::InputError("", 0, "--ir",
                               estimation::ir_mask_name(static_cast<estimation::IrMask>(asked & ~cfg.ir_mask)) +
                                   " not enabled in the setup's sensors.ir");
        }
        cfg.ir_mask = asked;
      }
      cfg.seed = opt->seed.value_or(setup.seed);
      cfg.max_pose_gap_s = opt->max_pose_gap_s;

      sensors::SenseResult result;
      try {
        result = sensors::sense_along(reference, cfg, &log, meta ? &*meta : nullptr);
      } catch (const std::invalid_argument& e) {
        throw io::InputError(have_setup ? opt->setup : "", 0, "sensors", e.what());
      }
      result.meta.source.tool = "quadnav sense";
      result.meta.source.version = records::quadnav_version();
      result.meta.source.description = "IR ranges along " + opt->reference + " merged into " + opt->log;
      result.meta.source.inputs = {opt->reference, opt->log};
      result.meta.source.seed = cfg.seed;

      make_output_dir(opt->out);
      const fs::path dir(opt->out);
      records::SensorCsvWriter writer((dir / "sensors.csv").string(), result.log.columns);
      for (const records::SensorSample& r : result.log.rows) writer.write(r);
      io::JsonObject per_sensor;
      for (int s = 0; s < math::kIrSensorCount; ++s) {
        const auto& c = result.counts[static_cast<std::size_t>(s)];
        if (c) per_sensor.add(std::string(math::ir_sensor_name(static_cast<math::IrSensor>(s))), sense_counts_json(*c));
      }
      io::JsonObject summary;
      summary.add("sensed_along", opt->reference);  // the first key names the command (summary_writer)
      summary.add("log", opt->log);
      summary.add("room_from", room_from);
      summary.add("seed", cfg.seed);
      summary.add("ir", per_sensor);
      writer.commit();
      records::write_metadata((dir / "meta.yaml").string(), result.meta);
      io::write_text_file((dir / "summary.json").string(), summary.str(2) + "\n");
      if (!global.quiet) {
        fmt::print("sense: {} rows of {}; room {} ({})\n", result.log.rows.size(), opt->log, room_text(cfg.sensors.room),
                   room_from);
        for (int s = 0; s < math::kIrSensorCount; ++s) {
          const auto& c = result.counts[static_cast<std::size_t>(s)];
          if (!c) continue;
          fmt::print("  {}: {} readings of {} ticks ({} without a pose, {} out of the due channel's range){}\n",
                     math::ir_sensor_name(static_cast<math::IrSensor>(s)), c->readings, c->ticks, c->no_pose,
                     c->no_reading, c->replaced > 0 ? fmt::format("; {} cells of the log replaced", c->replaced) : "");
        }
        fmt::print("wrote {}/sensors.csv, meta.yaml, summary.json\n", opt->out);
      }
      return 0;
    };
  });
}

}  // namespace quadnav::app
