#include "quadnav/sweep/sweep_config.hpp"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include <yaml-cpp/yaml.h>

#include "quadnav/io/config.hpp"
#include "quadnav/io/error.hpp"
#include "quadnav/io/input_file.hpp"
#include "quadnav/replay/setup.hpp"

namespace quadnav::sweep {
namespace {

std::string read_text(const std::string& path, const std::string& config_file, std::size_t line, const std::string& key) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw io::InputError(config_file, line, key, "cannot open '" + path + "'");
  return io::read_input_file(path, io::kYamlLimits);
}

std::string resolve(const std::string& path, const std::string& base_dir) {
  const std::filesystem::path p(path);
  if (p.is_absolute() || base_dir.empty()) return path;
  return (std::filesystem::path(base_dir) / p).string();
}

std::size_t key_line(const YAML::Node& map, const char* key) {
  const YAML::Node n = map[key];
  return n.IsDefined() && !n.Mark().is_null() ? static_cast<std::size_t>(n.Mark().line) + 1 : 0;
}

std::vector<estimation::IrMask> all_sets() {
  std::vector<estimation::IrMask> s;
  for (estimation::IrMask m = 1; m <= estimation::kAllIr; ++m) s.push_back(m);
  return s;
}

}  // namespace

std::string fnv1a_hex(const std::string& bytes) {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  for (const char c : bytes) {
    h ^= static_cast<unsigned char>(c);
    h *= 0x100000001b3ULL;
  }
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

SweepConfig default_sweep_config() {
  SweepConfig c;
  const records::LogMetadata meta = sim::log_metadata(c.scenario);
  replay::resolve_setup(c.estimate, &meta, nullptr, replay::IrRequest{}, false);
  c.estimate.filter = replay::FilterKind::kFull;
  c.sets = all_sets();
  c.estimate.score_after_s = c.score_after_s;
  c.config_hash = fnv1a_hex(std::string("sweep:built-in") + '\0' + "scenario:built-in" + '\0' + "estimator:defaults");
  return c;
}

SweepConfig load_sweep_config(const std::string& path) {
  return load_sweep_config_string(io::read_input_file(path, io::kYamlLimits), path,
                                  std::filesystem::path(path).parent_path().string());
}

SweepConfig load_sweep_config_string(const std::string& yaml, const std::string& source_name,
                                     const std::string& base_dir) {
  const io::ConfigNode root = io::ConfigNode::load_string(yaml, source_name);
  const YAML::Node raw = YAML::Load(yaml);  // parsed already above; for the set names' text
  SweepConfig c;
  c.source = source_name;
  std::string hash_input = "sweep:" + yaml;

  root.read_string("scenario", c.scenario_path);
  if (!c.scenario_path.empty()) {
    const std::string p = resolve(c.scenario_path, base_dir);
    const std::string text = read_text(p, source_name, key_line(raw, "scenario"), "scenario");
    c.scenario = sim::load_scenario_string(text, p);
    c.scenario_path = p;
    hash_input += std::string("\0scenario:", 10) + text;
  } else {
    hash_input += std::string("\0scenario:built-in", 18);
  }
  try {
    sim::validate(c.scenario);
  } catch (const std::invalid_argument& e) {
    root.fail("scenario", e.what());
  }

  root.read_string("estimator", c.estimator_path);
  if (!c.estimator_path.empty()) {
    const std::string p = resolve(c.estimator_path, base_dir);
    const std::string text = read_text(p, source_name, key_line(raw, "estimator"), "estimator");
    c.estimate = replay::load_estimate_config(p);
    c.estimator_path = p;
    hash_input += std::string("\0estimator:", 11) + text;
  } else {
    hash_input += std::string("\0estimator:defaults", 19);
  }
  // The flights' world is the scenario's, as their logs' metadata says: an estimator config that
  // contradicts it (room, field, IMU limits) is an input error naming both.
  const records::LogMetadata meta = sim::log_metadata(c.scenario);
  replay::resolve_setup(c.estimate, &meta, nullptr, replay::IrRequest{}, false);
  c.estimate.filter = replay::FilterKind::kFull;

  if (root.has("ir_sets") && raw["ir_sets"].IsSequence()) {
    const io::ConfigNode list = root.child("ir_sets");
    const auto elems = list.elements();
    if (elems.empty()) list.fail("", "the list of IR sets is empty");
    // A set is written as `--ir` writes it (X1,Y1,Z1 or X1-Y1-Z1) or as a list of names
    // ([X1, Y1, Z1]). A flat list of single names, [X1, Y1, Z1], would be as many one-sensor sets:
    // read as `--ir X1,Y1,Z1` reads, that is one set, so such a list is refused as ambiguous.
    std::size_t single_scalars = 0;
    for (std::size_t i = 0; i < elems.size(); ++i) {
      const YAML::Node e = raw["ir_sets"][i];
      const std::string where = "ir_sets[" + std::to_string(i) + "]";
      std::string text;
      if (e.IsScalar()) {
        text = e.Scalar();
      } else if (e.IsSequence()) {
        for (const YAML::Node& name : e) {
          if (!name.IsScalar()) throw io::InputError(source_name, elems[i].line(), where, "expected sensor names such as [X1, Y1, Z1]");
          text += (text.empty() ? "" : ",") + name.Scalar();
        }
      } else {
        throw io::InputError(source_name, elems[i].line(), where, "expected a set such as X1-Y1-Z1, X1,Y1,Z1 or [X1, Y1, Z1]");
      }
      estimation::IrMask m = 0;
      try {
        m = estimation::parse_ir_mask(text);
      } catch (const std::invalid_argument& ex) {
        throw io::InputError(source_name, elems[i].line(), where, ex.what());
      }
      if (e.IsScalar() && (m & (m - 1)) == 0) ++single_scalars;
      if (m == 0) throw io::InputError(source_name, elems[i].line(), where, "a set needs at least one sensor");
      for (const auto prev : c.sets) {
        if (prev == m) throw io::InputError(source_name, elems[i].line(), where, "set " + estimation::ir_mask_name(m) + " given twice");
      }
      c.sets.push_back(m);
    }
    if (elems.size() > 1 && single_scalars == elems.size()) {
      std::string names;
      for (const auto m : c.sets) names += (names.empty() ? "" : ",") + estimation::ir_mask_name(m);
      list.fail("", "[" + names + "] reads as " + std::to_string(elems.size()) + " sets of one sensor each; write one set as ['" +
                        names + "'] or [[" + names + "]] (as --ir " + names + "), one-sensor sets as [[X1], [Y1], ...]");
    }
  } else {
    std::string all = "all";
    root.read_string("ir_sets", all);
    if (all != "all") root.fail("ir_sets", "expected 'all' or a list of set names such as [X1-Y1-Z1, X1-X2-Y1-Y2-Z1-Z2]");
    c.sets = all_sets();
  }
  for (const auto m : c.sets) {
    for (std::size_t s = 0; s < records::kIrCount; ++s) {
      if (((m >> s) & 1u) && !c.scenario.sensors.ir[s].enabled) {
        root.fail("ir_sets", "set " + estimation::ir_mask_name(m) + " uses " + estimation::ir_mask_name(static_cast<estimation::IrMask>(1u << s)) +
                                 ", which the scenario disables");
      }
    }
  }
  if (!c.scenario.sensors.mag.enabled) root.fail("scenario", "the full filter needs the magnetometer, which the scenario disables");

  std::int64_t runs = static_cast<std::int64_t>(c.runs);
  root.read_int("runs", runs, 1, 1000000);
  c.runs = static_cast<std::uint64_t>(runs);
  root.read_uint64("base_seed", c.base_seed);
  root.read_double("score_after_s", c.score_after_s, io::Range::non_negative());
  if (!(c.score_after_s < c.scenario.duration_s)) {
    root.fail("score_after_s", "must be shorter than the flight (" + std::to_string(c.scenario.duration_s) + " s)");
  }
  root.read_double("observability_every_s", c.observability_every_s, io::Range::spacing_s());
  if (!(c.observability_every_s <= c.scenario.duration_s)) {
    root.fail("observability_every_s", "must not exceed the flight's duration");
  }
  root.check_unknown_keys();
  c.estimate.score_after_s = c.score_after_s;
  c.config_hash = fnv1a_hex(hash_input);
  return c;
}

}  // namespace quadnav::sweep
