// quadnav decode RAW.bin --out DIR [--check none|crc7]  ->  DIR/raw.csv (counts, one column per
// table 8-2 address) and DIR/errors.json (every decoder and pack-assembly counter). docs/telemetry.md.

#include <algorithm>

#include <fmt/core.h>

#include "commands.hpp"
#include "quadnav/io/error.hpp"
#include "quadnav/io/input_file.hpp"
#include "quadnav/io/output.hpp"
#include "quadnav/telemetry/raw_log.hpp"

namespace quadnav::app {

void add_decode(CLI::App& app, const GlobalOptions& global, Command& run) {
  struct Options {
    std::string raw;
    std::string out;
    double rate_hz{100.8065};
    bool no_positions{false};
    std::string check{"none"};
  };
  auto opt = std::make_shared<Options>();
  CLI::App* sub = app.add_subcommand(
      "decode", "Decode a downlink byte stream (8-1, table 8-2); write raw.csv of counts and errors.json");
  sub->add_option("raw", opt->raw, "RAW.bin: the bytes exactly as the downlink sent them")->required();
  sub->add_option("--out", opt->out, "Output directory")->required();
  sub->add_option("--rate-hz", opt->rate_hz,
                  "Downlink reset rate, the time step of the packs [Hz] (1 ... 10000; default 100.8065, 8-1)")
      ->check(CLI::Range(telemetry::kMinDownlinkRate_hz, telemetry::kMaxDownlinkRate_hz));
  sub->add_option("--check", opt->check,
                  "Frame format: none (the thesis's 8-1 frame, default) | crc7 (a CRC-7 check byte a frame, "
                  "telemetry.downlink_check: crc7)")
      ->check(CLI::IsMember({"none", "crc7"}));
  sub->add_flag("--no-byte-positions", opt->no_positions,
                "Find pack boundaries from the address sequence only (for a stream that is not 60 bytes a pack)");
  sub->callback([opt, &global, &run] {
    run = [opt, &global] {
      telemetry::PackConfig cfg;
      cfg.downlink_rate_hz = opt->rate_hz;
      cfg.use_byte_positions = !opt->no_positions;
      cfg.check = *telemetry::downlink_check_from_name(opt->check);  // CLI::IsMember checked the name
      telemetry::DecodedLog log;
      io::check_input_file(opt->raw, io::kRawBinLimits);
      try {
        log = telemetry::decode_file(opt->raw, cfg, io::kRawBinLimits.max_bytes);
      } catch (const telemetry::FileError& e) {
        const std::string what = e.what();  // "PATH: what"
        throw io::InputError(e.path(), 0, "RAW.bin", what.substr(std::min(what.size(), e.path().size() + 2)));
      }
      const auto& d = log.stats.decoder;
      if (log.records.empty()) {
        if (cfg.check != telemetry::DownlinkCheck::kNone) {
          // A thesis-format log read with --check crc7: every 3-byte frame is cut short by the next header.
          throw io::InputError(opt->raw, 0, "RAW.bin",
                               fmt::format("no {} frame in {} bytes ({} cut short, {} failed the check): a "
                                           "thesis-format log needs --check none",
                                           opt->check, d.bytes, d.truncated_frames, d.check_failed));
        }
        throw io::InputError(opt->raw, 0, "RAW.bin",
                             fmt::format("no downlink frame in {} bytes: not a quadnav raw log", d.bytes));
      }
      make_output_dir(opt->out);
      // Through io's atomic files: hidden until complete, removed on SIGINT/SIGTERM, and named in
      // the interrupt's "completed" list like every other output.
      io::AtomicOstream raw_csv(opt->out + "/raw.csv");
      telemetry::write_raw_csv(raw_csv, log.records);
      io::AtomicOstream errors(opt->out + "/errors.json");
      telemetry::write_error_summary_json(errors, log.stats, cfg);
      raw_csv.commit();
      errors.commit();
      if (!global.quiet) {
        const auto& p = log.stats.packs;
        fmt::print("decoded {}: {} bytes, {} frames ok\n", opt->raw, d.bytes, d.frames_ok);
        fmt::print("packs: {} records ({} complete, {} partial), {} lost, {:.3f} s to {:.3f} s\n", p.records,
                   p.complete, p.partial, p.lost, log.records.front().t_s, log.records.back().t_s);
        fmt::print("errors: {} bad-header bytes, {} truncated frames ({} bytes), {} unknown address, "
                   "{} value out of format, {} frames out of place, {} realignments\n",
                   d.bad_header_bytes, d.truncated_frames, d.truncated_bytes, d.unknown_address,
                   d.value_out_of_format, p.frames_out_of_place, p.realignments);
        if (cfg.check != telemetry::DownlinkCheck::kNone) {
          fmt::print("check ({}): {} frames failed and were dropped\n", opt->check, d.check_failed);
        } else if (d.frames_ok > 0 && d.bad_header_bytes >= d.frames_ok) {
          // A checked stream read as the thesis format: every check byte is a stray data byte.
          fmt::print("note: a bad-header byte for every frame: if the log was written with "
                     "telemetry.downlink_check: crc7, decode it with --check crc7\n");
        }
        fmt::print("wrote {0}/raw.csv {0}/errors.json\n", opt->out);
      }
      return 0;
    };
  });
}

}  // namespace quadnav::app
