#include "quadnav/io/config.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>
#include <string_view>

#include "quadnav/io/error.hpp"
#include "quadnav/io/input_file.hpp"

namespace quadnav::io {
namespace {

// An infinite end of a range stands for limits::kMaxMagnitude (for finite values).
double effective_min(const Range& r) { return std::isinf(r.min) ? -limits::kMaxMagnitude : r.min; }
double effective_max(const Range& r) { return std::isinf(r.max) ? limits::kMaxMagnitude : r.max; }

std::string describe_range(const Range& r) {
  std::ostringstream s;
  s << (r.min_exclusive ? "(" : "[") << effective_min(r) << ", " << effective_max(r) << (r.max_exclusive ? ")" : "]");
  if (r.allow_infinity && std::isinf(r.max)) s << " or .inf";
  if (r.allow_infinity && std::isinf(r.min)) s << " or -.inf";
  return s.str();
}

bool in_range(double v, const Range& r) {
  if (std::isinf(v)) return r.allow_infinity && (v > 0 ? std::isinf(r.max) && r.max > 0 : std::isinf(r.min) && r.min < 0);
  const double lo = effective_min(r), hi = effective_max(r);
  if (r.min_exclusive ? !(v > lo) : !(v >= lo)) return false;
  if (r.max_exclusive ? !(v < hi) : !(v <= hi)) return false;
  return true;
}

std::size_t mark_line(const YAML::Node& n) {
  const YAML::Mark m = n.Mark();
  return m.is_null() ? 0 : static_cast<std::size_t>(m.line) + 1;
}

// Nodes a file may expand to. An alias is the node it names, so "billion laughs" (anchors of
// anchors) expands exponentially while the text stays small; the walks over the tree stop here.
constexpr std::size_t kMaxNodes = 1'000'000;

// yaml-cpp keeps both entries of a duplicated key and every lookup finds the first: the second
// would be silently ignored. A duplicate is an error at its own line.
// Deeper than any quadnav file nests (3-4 levels); a recursive alias (&a {k: *a}) is a cycle.
constexpr int kMaxDepth = 64;

void check_duplicate_keys(const YAML::Node& n, const std::string& path, const std::string& file, std::size_t& budget,
                          int depth = 0) {
  if (depth > kMaxDepth) {
    throw InputError(file, mark_line(n), path,
                     "YAML nested deeper than " + std::to_string(kMaxDepth) + " levels (a recursive alias?)");
  }
  if (budget == 0) {
    throw InputError(file, mark_line(n), path,
                     "more than " + std::to_string(kMaxNodes) + " YAML nodes (anchors and aliases expanding?)");
  }
  --budget;
  if (n.IsMap()) {
    std::map<std::string, std::size_t> seen;  // key -> line
    for (const auto& kv : n) {
      const std::string key = kv.first.IsScalar() ? kv.first.Scalar() : std::string("?");
      const std::string full = path.empty() ? key : path + "." + key;
      const std::size_t line = mark_line(kv.first);
      if (kv.first.IsScalar()) {
        const auto [it, inserted] = seen.emplace(key, line);
        if (!inserted) {
          throw InputError(file, line, full, "duplicate key (first given at line " + std::to_string(it->second) + ")");
        }
      }
      check_duplicate_keys(kv.second, full, file, budget, depth + 1);
    }
  } else if (n.IsSequence()) {
    for (std::size_t i = 0; i < n.size(); ++i) {
      check_duplicate_keys(n[i], path + "[" + std::to_string(i) + "]", file, budget, depth + 1);
    }
  }
}

}  // namespace

ConfigNode ConfigNode::load_file(const std::string& path) {
  return load_string(read_input_file(path, kYamlLimits), path);
}

ConfigNode ConfigNode::load_string(const std::string& text, const std::string& source_name) {
  auto state = std::make_shared<State>();
  state->file = source_name;
  if (text.size() > kYamlLimits.max_bytes) {
    throw InputError(source_name, 0, "", "larger than " + describe_bytes(kYamlLimits.max_bytes) + ", the limit for a YAML file");
  }
  // A second document: a line that starts one ('---') or ends the first ('...') after content.
  // Found in the text: yaml-cpp 0.7's LoadAll can loop forever on malformed input (fuzzing).
  {
    std::size_t line_no = 0, pos = 0;
    bool content = false, ended = false;  // content seen; a '---' or '...' after it
    while (pos <= text.size()) {
      const std::size_t end = std::min(text.find('\n', pos), text.size());
      const std::string_view line(text.data() + pos, end - pos);
      ++line_no;
      const auto marker = [&](std::string_view m) {
        return line.substr(0, 3) == m && (line.size() == 3 || line[3] == ' ' || line[3] == '\t' || line[3] == '\r');
      };
      const std::size_t first = line.find_first_not_of(" \t\r");
      const bool is_marker = marker("---") || marker("...");
      if (is_marker) {
        ended = ended || content;
      } else if (first != std::string_view::npos && line[first] != '#') {
        if (ended) {
          throw InputError(source_name, line_no, "",
                           "a second YAML document (after '---'): a quadnav file holds one; remove the '---' line or "
                           "split the file");
        }
        content = true;
      }
      if (end == text.size()) break;
      pos = end + 1;
    }
  }
  std::vector<YAML::Node> documents;
  try {
    documents.push_back(YAML::Load(text));
  } catch (const YAML::Exception& e) {
    throw InputError(source_name, e.mark.is_null() ? 0 : static_cast<std::size_t>(e.mark.line) + 1, "",
                     "YAML syntax error: " + e.msg);
  }
  // yaml-cpp would read the first document and drop the rest without a word.
  if (documents.size() > 1) {
    throw InputError(source_name, mark_line(documents[1]), "",
                     "a second YAML document (after '---'): a quadnav file holds one; remove the '---' line or "
                     "split the file");
  }
  YAML::Node root = documents.empty() ? YAML::Node() : documents.front();
  if (!root.IsDefined() || root.IsNull()) root = YAML::Node(YAML::NodeType::Map);
  if (!root.IsMap()) throw InputError(source_name, 1, "", "the top level must be a map of keys");
  std::size_t budget = kMaxNodes;
  check_duplicate_keys(root, "", source_name, budget);
  return ConfigNode(root, "", state);
}

bool ConfigNode::has(const std::string& key) const {
  return node_.IsMap() && node_[key].IsDefined() && !node_[key].IsNull();
}

std::size_t ConfigNode::line_of(const YAML::Node& n) const {
  if (!n.IsDefined()) return 0;
  const YAML::Mark m = n.Mark();
  return m.is_null() ? 0 : static_cast<std::size_t>(m.line) + 1;
}

std::size_t ConfigNode::line() const { return line_of(node_); }

std::size_t ConfigNode::child_line(const std::string& key) const {
  if (!node_.IsMap()) return 0;
  return line_of(node_[key]);
}

std::string ConfigNode::key_path(const std::string& key) const {
  return path_.empty() ? key : path_ + "." + key;
}

void ConfigNode::fail(const std::string& key, const std::string& what) const {
  std::size_t line = this->line();
  if (!key.empty() && node_.IsMap() && node_[key].IsDefined()) line = line_of(node_[key]);
  throw InputError(state_->file, line, key.empty() ? path_ : key_path(key), what);
}

YAML::Node ConfigNode::lookup(const std::string& key) const {
  if (!node_.IsMap()) fail("", "expected a map of keys");
  state_->used.insert(key_path(key));
  YAML::Node n = node_[key];
  return n;
}

void ConfigNode::mark_used(const std::string& key) const { state_->used.insert(key_path(key)); }

ConfigNode ConfigNode::child(const std::string& key) const {
  YAML::Node n = lookup(key);
  if (!n.IsDefined() || n.IsNull()) fail("", "missing required key '" + key + "'");
  if (!n.IsMap() && !n.IsSequence()) fail(key, "expected a map or a list");
  return ConfigNode(n, key_path(key), state_);
}

std::optional<ConfigNode> ConfigNode::optional_child(const std::string& key) const {
  YAML::Node n = lookup(key);
  if (!n.IsDefined() || n.IsNull()) return std::nullopt;
  if (!n.IsMap() && !n.IsSequence()) fail(key, "expected a map or a list");
  return ConfigNode(n, key_path(key), state_);
}

std::vector<ConfigNode> ConfigNode::elements() const {
  if (!node_.IsSequence()) fail("", "expected a list");
  std::vector<ConfigNode> out;
  out.reserve(node_.size());
  for (std::size_t i = 0; i < node_.size(); ++i) {
    out.push_back(ConfigNode(node_[i], path_ + "[" + std::to_string(i) + "]", state_));
  }
  return out;
}

double ConfigNode::parse_double(const YAML::Node& n, const std::string& key, Range range) const {
  const std::size_t line = line_of(n);
  const std::string where = key.empty() ? path_ : key_path(key);
  if (!n.IsScalar()) throw InputError(state_->file, line, where, "expected a number");
  double v = 0.0;
  try {
    v = n.as<double>();
  } catch (const YAML::Exception&) {
    throw InputError(state_->file, line, where, "expected a number, got '" + n.Scalar() + "'");
  }
  if (std::isnan(v) || (std::isinf(v) && !range.allow_infinity)) throw InputError(state_->file, line, where, "must be finite, got '" + n.Scalar() + "'");
  if (!in_range(v, range)) {
    throw InputError(state_->file, line, where, "value " + n.Scalar() + " outside " + describe_range(range));
  }
  return v;
}

void ConfigNode::read_double(const std::string& key, double& target, Range range) const {
  YAML::Node n = lookup(key);
  if (!n.IsDefined() || n.IsNull()) return;
  target = parse_double(n, key, range);
}

double ConfigNode::require_double(const std::string& key, Range range) const {
  YAML::Node n = lookup(key);
  if (!n.IsDefined() || n.IsNull()) fail("", "missing required key '" + key + "'");
  return parse_double(n, key, range);
}

double ConfigNode::as_double(Range range) const { return parse_double(node_, "", range); }

std::string ConfigNode::as_string() const {
  if (!node_.IsScalar()) throw InputError(state_->file, line_of(node_), path_, "expected a string");
  return node_.Scalar();
}

void ConfigNode::read_bool(const std::string& key, bool& target) const {
  YAML::Node n = lookup(key);
  if (!n.IsDefined() || n.IsNull()) return;
  bool v = false;
  if (!n.IsScalar() || !YAML::convert<bool>::decode(n, v)) {
    throw InputError(state_->file, line_of(n), key_path(key), "expected true or false");
  }
  target = v;
}

void ConfigNode::read_int(const std::string& key, std::int64_t& target, std::int64_t min, std::int64_t max) const {
  YAML::Node n = lookup(key);
  if (!n.IsDefined() || n.IsNull()) return;
  std::int64_t v = 0;
  if (!n.IsScalar() || !YAML::convert<std::int64_t>::decode(n, v)) {
    throw InputError(state_->file, line_of(n), key_path(key), "expected an integer, got '" + n.Scalar() + "'");
  }
  if (v < min || v > max) {
    throw InputError(state_->file, line_of(n), key_path(key),
                     "value " + n.Scalar() + " outside [" + std::to_string(min) + ", " + std::to_string(max) + "]");
  }
  target = v;
}

void ConfigNode::read_uint64(const std::string& key, std::uint64_t& target) const {
  YAML::Node n = lookup(key);
  if (!n.IsDefined() || n.IsNull()) return;
  std::uint64_t v = 0;
  const std::string& s = n.IsScalar() ? n.Scalar() : std::string();
  if (!n.IsScalar() || s.empty() || s[0] == '-' || !YAML::convert<std::uint64_t>::decode(n, v)) {
    throw InputError(state_->file, line_of(n), key_path(key), "expected a non-negative integer, got '" + s + "'");
  }
  target = v;
}

void ConfigNode::read_string(const std::string& key, std::string& target) const {
  YAML::Node n = lookup(key);
  if (!n.IsDefined() || n.IsNull()) return;
  if (!n.IsScalar()) throw InputError(state_->file, line_of(n), key_path(key), "expected a string");
  target = n.Scalar();
}

void ConfigNode::read_choice(const std::string& key, std::string& target,
                             const std::vector<std::string>& allowed) const {
  std::string v = target;
  read_string(key, v);
  for (const auto& a : allowed) {
    if (a == v) {
      target = v;
      return;
    }
  }
  std::string list;
  for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
  throw InputError(state_->file, line_of(node_[key]), key_path(key), "'" + v + "' is not one of: " + list);
}

void ConfigNode::read_vector(const std::string& key, double* target, std::size_t n, Range range) const {
  YAML::Node node = lookup(key);
  if (!node.IsDefined() || node.IsNull()) return;
  if (!node.IsSequence() || node.size() != n) {
    throw InputError(state_->file, line_of(node), key_path(key), "expected a list of " + std::to_string(n) + " numbers");
  }
  for (std::size_t i = 0; i < n; ++i) {
    target[i] = parse_double(node[i], key + "[" + std::to_string(i) + "]", range);
  }
}

void ConfigNode::check_unknown(const YAML::Node& n, const std::string& path) const {
  if (n.IsMap()) {
    for (const auto& kv : n) {
      const std::string key = kv.first.Scalar();
      const std::string full = path.empty() ? key : path + "." + key;
      if (state_->used.count(full) == 0) {
        throw InputError(state_->file, line_of(kv.first), full, "unknown key");
      }
      check_unknown(kv.second, full);
    }
  } else if (n.IsSequence()) {
    for (std::size_t i = 0; i < n.size(); ++i) check_unknown(n[i], path + "[" + std::to_string(i) + "]");
  }
}

void ConfigNode::check_unknown_keys() const { check_unknown(node_, path_); }

}  // namespace quadnav::io
