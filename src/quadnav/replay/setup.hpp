#pragma once
// Which world a run estimates in (docs/log-format.md, "Who reads it"): the log's metadata is the
// authority on its own setup (room, magnetic reference, gravity, the IR sensors and their
// mounting, the IMU's rate and full scale). A config value that says otherwise is an input error
// naming both places, unless the user asked to override the metadata, in which case the config's
// value is used and the run reports it. A log without metadata runs on the config and the thesis
// defaults, and the run says so.

#include <optional>
#include <string>
#include <vector>

#include "quadnav/estimation/observability.hpp"
#include "quadnav/io/output.hpp"
#include "quadnav/records/metadata.hpp"
#include "quadnav/records/sensors_csv.hpp"
#include "quadnav/replay/estimate.hpp"

namespace quadnav::replay {

/// Where a run's setup came from (summary.json "setup").
struct SetupReport {
  std::string metadata_file;           // the metadata read; "" when the log has none
  std::vector<std::string> overrides;  // config values used over the metadata's (allow_override)
  std::vector<std::string> notes;      // what was assumed, or chosen instead of the metadata
  io::JsonObject json(const EstimateConfig& config) const;
};

/// What the user said about the IR sensors: the set (IrMask) and whether it was given (--ir),
/// or the default "every sensor the log has".
struct IrRequest {
  estimation::IrMask mask{estimation::kAllIr};
  bool given{false};
};

/// The IR set a user asked for as text (e.g. "X1,Y1,Z1"; "" = not given: every sensor the log has).
/// Throws io::InputError naming `key` (the option, e.g. "--ir") when the text is not an IR set.
IrRequest ir_request(const std::string& text, const std::string& key);

/// The config a run starts from, as `quadnav estimate` builds it from its options: the defaults
/// of `profile` ("" = robust), `filter`, then the config file at `config_path` ("" = none) read
/// over them (load_estimate_config, checked for this filter).
EstimateConfig base_estimate_config(FilterKind filter, const std::string& profile, const std::string& config_path);

/// Puts `meta` (if any) into `config`'s setup (estimation::apply_metadata) and checks it against
/// the config file's keys (EstimateConfig::setup_keys), the log's columns (`log`, if given) and
/// the IR request; sets config.ir. Throws io::InputError (file, line, key) on a contradiction
/// unless `allow_override` (then the config's value stays and is listed in the report), and on a
/// log whose columns disagree with its metadata (always) or an IR sensor the log does not have.
SetupReport resolve_setup(EstimateConfig& config, const records::LogMetadata* meta, const records::SensorLog* log,
                          const IrRequest& ir, bool allow_override);

/// The IR set of a request against the sensors on the vehicle: the request itself when given
/// (an io::InputError naming `what` and the missing sensors if the log lacks one), else `present`.
estimation::IrMask requested_ir(const IrRequest& ir, estimation::IrMask present, const std::string& what);

}  // namespace quadnav::replay
