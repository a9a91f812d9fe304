#pragma once
// YAML configuration with errors that name the file, the key and the line (design: "Unknown
// keys, missing keys, wrong types, non-finite or out-of-range values are errors").
//
// A ConfigNode is a view of one YAML node plus its dotted key path. Every key a reader asks
// for is marked as used; check_unknown_keys() on the root then reports the first key nobody
// asked for, so a typo in a config file is an error rather than a silently ignored setting.

#include <cstddef>
#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

namespace quadnav::io {

/// Limits of the numbers in quadnav's files (docs/configuration.md, "Limits"), one place per kind
/// of quantity, so that a finite but absurd value (a 1e308 variance or room, a 1e-300 Hz rate)
/// stops at the edge with its file, line and key and never reaches an Eigen call or an llround.
namespace limits {
/// No number of any config is meaningful beyond this magnitude; an open (infinite) end of a Range
/// stands for it. A product of two such values (1e18) is far from overflow, and 1e9 s as
/// microseconds (1e15) is far inside an integer time's 2^63.
inline constexpr double kMaxMagnitude = 1e9;
/// Sample, update and loop rates: one sample per 1000 s up to one per microsecond (the time step).
inline constexpr double kMinRate_hz = 1e-3;
inline constexpr double kMaxRate_hz = 1e6;
/// Each side of the room (5-9): 1 cm to 10 km.
inline constexpr double kMinRoom_m = 0.01;
inline constexpr double kMaxRoom_m = 1e4;
/// A noise variance in any unit ((rad/s)^2, (m/s^2)^2, m^2, ...): a sigma of 1000 units is
/// already "do not trust this at all"; beyond it the filters' covariances lose every digit.
inline constexpr double kMaxVariance = 1e6;
inline constexpr double kMaxSigma = 1e3;  // sqrt(kMaxVariance), for keys given as a sigma
/// Inclination of the earth's field wherever a heading is taken from it: at +-90 deg the field
/// has no horizontal component and the magnetometer gives no heading (the filters' yaw_from_mag).
inline constexpr double kMaxInclination_deg = 89.9;
/// Spacing of evaluated points along a flight (observability): at least 1 ms (10x the log rate).
inline constexpr double kMinSpacing_s = 1e-3;
}  // namespace limits

/// Closed interval a value must lie in; open ends via the exclusive flags. An infinite end means
/// limits::kMaxMagnitude for finite values (infinity itself is accepted only with allow_infinity).
struct Range {
  double min{-std::numeric_limits<double>::infinity()};
  double max{std::numeric_limits<double>::infinity()};
  bool min_exclusive{false};
  bool max_exclusive{false};
  bool allow_infinity{false};  // accept .inf / -.inf (if inside the interval); NaN never

  static Range positive() { return {0.0, std::numeric_limits<double>::infinity(), true, false, false}; }
  static Range non_negative() { return {0.0, std::numeric_limits<double>::infinity(), false, false, false}; }
  static Range between(double lo, double hi) { return {lo, hi, false, false, false}; }
  /// [0, +inf], +inf included (e.g. "no limit").
  static Range non_negative_or_inf() {
    return {0.0, std::numeric_limits<double>::infinity(), false, false, true};
  }
  // The kinds of quantity that several files give (limits above).
  static Range rate_hz() { return between(limits::kMinRate_hz, limits::kMaxRate_hz); }
  static Range room_m() { return between(limits::kMinRoom_m, limits::kMaxRoom_m); }
  static Range variance() { return between(0.0, limits::kMaxVariance); }
  static Range positive_variance() { return {0.0, limits::kMaxVariance, true, false, false}; }
  static Range sigma() { return between(0.0, limits::kMaxSigma); }
  static Range spacing_s() { return between(limits::kMinSpacing_s, limits::kMaxMagnitude); }
};

class ConfigNode {
 public:
  /// Parses a YAML file; a syntax error becomes an InputError with the file and line.
  static ConfigNode load_file(const std::string& path);
  /// Parses YAML text; `source_name` stands in for the file name in messages.
  static ConfigNode load_string(const std::string& text, const std::string& source_name);

  bool is_map() const { return node_.IsMap(); }
  bool is_sequence() const { return node_.IsSequence(); }
  bool is_null() const { return !node_ || node_.IsNull(); }
  bool has(const std::string& key) const;

  /// 1-based line of this node in its file (0 if unknown).
  std::size_t line() const;
  /// 1-based line of the value of `key` (0 if absent or unknown); does not mark the key used.
  std::size_t child_line(const std::string& key) const;
  const std::string& file() const { return state_->file; }
  /// Dotted path of this node, e.g. "vehicle.mass_kg" or "waypoints[2].t_s".
  const std::string& path() const { return path_; }

  /// A required map or sequence child.
  ConfigNode child(const std::string& key) const;
  std::optional<ConfigNode> optional_child(const std::string& key) const;
  /// Elements of a sequence node.
  std::vector<ConfigNode> elements() const;
  std::size_t size() const { return node_.size(); }

  // Scalars. read_*(key, target): if the key is present, parse and range-check it into target;
  // if absent, leave target (its default) alone. require_*(key): the key must be present.
  void read_double(const std::string& key, double& target, Range range = {}) const;
  double require_double(const std::string& key, Range range = {}) const;
  void read_bool(const std::string& key, bool& target) const;
  void read_int(const std::string& key, std::int64_t& target, std::int64_t min = std::numeric_limits<std::int64_t>::min(),
                std::int64_t max = std::numeric_limits<std::int64_t>::max()) const;
  void read_uint64(const std::string& key, std::uint64_t& target) const;
  void read_string(const std::string& key, std::string& target) const;
  /// One of `allowed`; the message lists them.
  void read_choice(const std::string& key, std::string& target, const std::vector<std::string>& allowed) const;
  /// A fixed-length list of numbers, e.g. a 3-vector.
  void read_vector(const std::string& key, double* target, std::size_t n, Range range = {}) const;

  /// This node as a number (for sequence elements).
  double as_double(Range range = {}) const;
  /// This node as a string (for sequence elements).
  std::string as_string() const;

  /// Marks the key used without reading it (e.g. a documented but ignored key).
  void mark_used(const std::string& key) const;
  /// Throws an InputError naming the first key under this node that no reader asked for.
  void check_unknown_keys() const;

  /// Throws an InputError about `key` of this node (for checks that span several keys).
  [[noreturn]] void fail(const std::string& key, const std::string& what) const;

 private:
  struct State {
    std::string file;
    std::set<std::string> used;
  };
  ConfigNode(YAML::Node node, std::string path, std::shared_ptr<State> state)
      : node_(std::move(node)), path_(std::move(path)), state_(std::move(state)) {}

  std::string key_path(const std::string& key) const;
  YAML::Node lookup(const std::string& key) const;  // marks used; null node if absent
  std::size_t line_of(const YAML::Node& n) const;
  double parse_double(const YAML::Node& n, const std::string& key, Range range) const;
  void check_unknown(const YAML::Node& n, const std::string& path) const;

  YAML::Node node_;
  std::string path_;
  std::shared_ptr<State> state_;
};

}  // namespace quadnav::io
