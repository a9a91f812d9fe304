// quadnav import ulog FLIGHT.ulg --out DIR [--mag-topic T] [--mag-instance N] [--distance-instance N]
// A PX4 flight log as a quadnav log: DIR/sensors.csv (gyro, accelerometer, magnetometer in uT, a
// downward distance sensor as IR Z1), DIR/reference.csv (PX4's attitude, position, velocity),
// DIR/meta.yaml (where each column came from, its unit, the PX4 time of t = 0) and DIR/import.json
// (the counts below). docs/log-format.md, "Importing a PX4 ULog".

#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include <fmt/core.h>

#include "commands.hpp"
#include "quadnav/ulog/px4_import.hpp"
#include "quadnav/ulog/reader.hpp"

namespace quadnav::app {
namespace {

void print_import_summary(const ulog::Import& imp, const std::string& out) {
  const ulog::LogCounts& c = imp.log;
  fmt::print("imported {}: ULog version {}, {} messages, {} topic instances ({} with data){}\n", imp.file, c.version,
             c.messages, c.topics, c.topics_with_data, c.appended_data ? ", appended data" : "");
  for (const ulog::StreamCount& s : imp.streams) {
    std::string rejected;
    const auto add = [&](std::uint64_t n, const char* what) {
      if (n > 0) rejected += fmt::format("{}{} {}", rejected.empty() ? "" : ", ", n, what);
    };
    add(s.time_not_increasing, "time not increasing");
    add(s.non_finite, "not finite");
    add(s.beyond_limit, "beyond the limit or range");
    add(s.invalid, "invalid");
    fmt::print("  {:<13} {:<24} {:>7} of {:>7} messages written{}{}\n", s.role, s.topic, s.written, s.messages,
               s.repeated > 0 ? fmt::format(" ({} repeated readings)", s.repeated) : "",
               rejected.empty() ? "" : "; rejected: " + rejected);
  }
  fmt::print("rows: sensors.csv {}, reference.csv {}; t = 0 is PX4 time {} us\n", imp.sensors.size(),
             imp.reference.size(), imp.time_origin_us);
  fmt::print("dropouts: {} ({} ms lost); logged strings: {}; unknown messages skipped: {}\n", c.dropouts, c.dropout_ms,
             c.strings, c.unknown_messages);
  for (const ulog::Truncation& t : c.truncations) {
    fmt::print("truncated: a message cut at byte {} ({} bytes discarded){}\n", t.offset, t.bytes,
               t.resumed_at ? fmt::format(", read on from the appended data at byte {}", *t.resumed_at) : "");
  }
  std::string unused;
  for (std::size_t i = 0; i < imp.unused_topics.size() && i < 8; ++i) unused += (i ? ", " : "") + imp.unused_topics[i];
  if (imp.unused_topics.size() > 8) unused += fmt::format(", ... ({} in all)", imp.unused_topics.size());
  fmt::print("unused topics with data: {}\n", unused.empty() ? "none" : unused);
  for (const std::string& n : imp.notes) fmt::print("note: {}\n", n);
  fmt::print("wrote {0}/sensors.csv{1} {0}/meta.yaml {0}/import.json\n", out,
             imp.reference.empty() ? "" : fmt::format(" {}/reference.csv", out));
}

}  // namespace

void add_import(CLI::App& app, const GlobalOptions& global, Command& run) {
  struct Options {
    std::string ulg, out, mag_topic{"auto"};
    int mag_instance{0};
    std::optional<int> distance_instance;
  };
  auto opt = std::make_shared<Options>();
  CLI::App* sub = app.add_subcommand("import", "Import another tool's flight log as a quadnav log");
  sub->require_subcommand(1);
  sub->fallthrough();  // -q after `import ulog ...` is import's (main.cpp adds it to every subcommand)
  CLI::App* ulg = sub->add_subcommand(
      "ulog", "A PX4 ULog (.ulg): sensors.csv, reference.csv (PX4's estimate), meta.yaml, import.json");
  ulg->add_option("ulg", opt->ulg, "FLIGHT.ulg: the PX4 log")->required();
  ulg->add_option("--out", opt->out, "Output directory")->required();
  ulg->add_option("--mag-topic", opt->mag_topic,
                  "Magnetometer: auto (default: sensor_combined's magnetometer fields if it has them, else "
                  "vehicle_magnetometer, else sensor_mag) | sensor_combined | vehicle_magnetometer | sensor_mag")
      ->check(CLI::IsMember({"auto", "sensor_combined", "vehicle_magnetometer", "sensor_mag"}));
  ulg->add_option("--mag-instance", opt->mag_instance,
                  "Instance (multi_id) of vehicle_magnetometer or sensor_mag (0 ... 255; default 0)")
      ->check(CLI::Range(0, 255));
  ulg->add_option("--distance-instance", opt->distance_instance,
                  "Instance of distance_sensor used as IR Z1 (0 ... 255; default: the first with downward readings)")
      ->check(CLI::Range(0, 255));
  ulg->callback([opt, &global, &run] {
    run = [opt, &global] {
      ulog::ImportOptions options;
      for (const ulog::MagTopic t : {ulog::MagTopic::kAuto, ulog::MagTopic::kSensorCombined,
                                     ulog::MagTopic::kVehicleMagnetometer, ulog::MagTopic::kSensorMag}) {
        if (opt->mag_topic == ulog::mag_topic_name(t)) options.mag_topic = t;
      }
      options.mag_instance = static_cast<std::uint8_t>(opt->mag_instance);
      if (opt->distance_instance) options.distance_instance = static_cast<std::uint8_t>(*opt->distance_instance);
      // Read and convert everything before anything is created on disk.
      const ulog::Log log = ulog::read_file(opt->ulg);
      const ulog::Import imported = ulog::import_px4(log, options);
      make_output_dir(opt->out);
      ulog::write_import(imported, opt->out);
      if (!global.quiet) print_import_summary(imported, opt->out);
      return 0;
    };
  });
}

}  // namespace quadnav::app
