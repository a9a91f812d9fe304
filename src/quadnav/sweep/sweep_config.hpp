#pragma once
// The configuration of a Monte Carlo sweep over IR sensor sets (`quadnav sweep CONFIG.yaml`):
// which flight, which filter tuning, which sets, how many runs. configs/sweep.yaml is the
// commented template with every key; unknown, mistyped or out-of-range keys are io::InputError
// naming the file, the key and the line.

#include <cstdint>
#include <string>
#include <vector>

#include "quadnav/estimation/observability.hpp"
#include "quadnav/replay/estimate.hpp"
#include "quadnav/sim/scenario.hpp"

namespace quadnav::sweep {

struct SweepConfig {
  std::string source{"built-in"};  // the sweep config file
  // Scenario flown by every run (its seed replaced by the run's seed); empty path: the built-in
  // default flight (sim::default_scenario()).
  std::string scenario_path{};
  sim::Scenario scenario{sim::default_scenario()};
  // Estimation config (docs/configuration.md, `quadnav estimate --config`) loaded over the
  // scenario's world (room, field, gravity, IR mounting offsets); empty path: the defaults.
  std::string estimator_path{};
  replay::EstimateConfig estimate{};
  std::vector<estimation::IrMask> sets{};  // default: all 63, ordered by mask
  std::uint64_t runs{20};                  // N runs per set
  std::uint64_t base_seed{1};
  double score_after_s{5.0};              // errors before this time are not scored [s]
  double observability_every_s{1.0};      // spacing of the points of the rank/condition analysis [s]
  // FNV-1a 64 of the sweep, scenario and estimator files' bytes: shards of one sweep carry it.
  std::string config_hash{};
};

/// The default sweep: the built-in flight, default filter, all 63 sets, 20 runs, seed 1.
SweepConfig default_sweep_config();

/// Loads a sweep config file. Relative `scenario` / `estimator` paths are relative to the file's
/// directory. Throws io::InputError (file, key, line).
SweepConfig load_sweep_config(const std::string& path);
/// Same from YAML text; `source_name` stands in for the file name, `base_dir` resolves paths.
SweepConfig load_sweep_config_string(const std::string& yaml, const std::string& source_name,
                                     const std::string& base_dir);

/// 64-bit FNV-1a as 16 lower-case hex digits.
std::string fnv1a_hex(const std::string& bytes);

}  // namespace quadnav::sweep
