#include "quadnav/ulog/reader.hpp"

#include <algorithm>
#include <bit>
#include <cstring>
#include <limits>
#include <set>
#include <sstream>
#include <utility>

namespace quadnav::ulog {
namespace {

// The header (16 bytes): the magic, the format version, the logging start [us].
constexpr std::array<std::uint8_t, 7> kMagic{0x55, 0x4c, 0x6f, 0x67, 0x01, 0x12, 0x35};
constexpr std::uint64_t kHeaderBytes = 16;
// Every message: uint16 size of what follows the 3-byte header, uint8 type.
constexpr std::uint64_t kMessageHeaderBytes = 3;
// The largest data part a message can have, so the largest format a data message can carry.
constexpr std::uint64_t kMaxMessageBytes = std::numeric_limits<std::uint16_t>::max();
// The flag bits message: compat_flags[8], incompat_flags[8], appended_offsets[3] (uint64).
constexpr std::uint64_t kFlagBitsBytes = 40;
constexpr std::uint8_t kIncompatDataAppended = 0x01;  // incompat_flags[0] bit 0
constexpr std::array<std::uint8_t, 8> kSyncMagic{0x2F, 0x73, 0x13, 0x20, 0x25, 0x0C, 0xBB, 0x12};
// Nested formats deeper than this are refused (the specification allows any depth without
// cycles; PX4's deepest is 2): a chain of thousands of formats would otherwise recurse as deep.
constexpr int kMaxNesting = 32;

// A little-endian unsigned integer of N bytes.
template <class T>
T load_le(const std::uint8_t* p) {
  T v = 0;
  for (std::size_t i = 0; i < sizeof(T); ++i) v = static_cast<T>(v | (static_cast<T>(p[i]) << (8 * i)));
  return v;
}

std::string hex_bytes(const std::uint8_t* p, std::size_t n) {
  static const char* const kDigits = "0123456789abcdef";
  std::string s;
  for (std::size_t i = 0; i < n; ++i) {
    if (i > 0) s += ' ';
    s += kDigits[p[i] >> 4];
    s += kDigits[p[i] & 0xF];
  }
  return s;
}

// A message type for a message: 'F', or its code when it is not printable.
std::string type_text(char type) {
  const auto c = static_cast<unsigned char>(type);
  if (c >= 0x20 && c < 0x7F) return std::string("'") + type + "'";
  return "type 0x" + hex_bytes(&c, 1);
}

bool is_timestamp_type(BaseType t) {
  return t == BaseType::kUint64 || t == BaseType::kUint32 || t == BaseType::kUint16 || t == BaseType::kUint8;
}

// Narrow timestamps (uint32/uint16 us, uint8 ms) unrolled over their wrap-arounds.
struct TimeUnroller {
  std::uint64_t last_raw{0};
  std::uint64_t epochs{0};
  bool started{false};
  std::uint64_t unroll(BaseType type, std::uint64_t raw) {
    if (type == BaseType::kUint64) return raw;
    const int bits = static_cast<int>(8 * base_size(type));
    if (started && raw < last_raw) ++epochs;
    started = true;
    last_raw = raw;
    const std::uint64_t t = (epochs << bits) | raw;
    return type == BaseType::kUint8 ? t * 1000 : t;  // uint8: milliseconds
  }
};

class Parser {
 public:
  explicit Parser(Log& log)
      : log_(log), p_(reinterpret_cast<const std::uint8_t*>(log.bytes.data())), size_(log.bytes.size()) {}

  void run() {
    header();
    const std::vector<std::uint64_t> starts = segment_starts();
    for (std::size_t k = 0; k < starts.size(); ++k) {
      const bool last = k + 1 == starts.size();
      const std::uint64_t end = last ? size_ : std::min(size_, starts[k + 1]);
      read_segment(starts[k], end, last ? std::nullopt : std::optional<std::uint64_t>(starts[k + 1]));
    }
  }

 private:
  [[noreturn]] void fail(std::uint64_t offset, const std::string& what) const { throw FormatError(log_.file, offset, what); }

  void header() {
    if (size_ < kHeaderBytes || !std::equal(kMagic.begin(), kMagic.end(), p_)) {
      const std::size_t n = static_cast<std::size_t>(std::min<std::uint64_t>(size_, kMagic.size()));
      if (size_ >= kMagic.size() && std::equal(kMagic.begin(), kMagic.end(), p_)) {
        fail(0, "not a whole ULog file: " + std::to_string(size_) + " bytes, shorter than the 16-byte header");
      }
      fail(0, "not a ULog file: it starts with [" + hex_bytes(p_, n) + "], not the ULog magic [" +
                  hex_bytes(kMagic.data(), kMagic.size()) + "]");
    }
    log_.version = p_[7];
    log_.start_time_us = load_le<std::uint64_t>(p_ + 8);
  }

  // The flag bits message, when the file has one, is the first message (so at byte 16): read it
  // first, since its appended-data offsets cut the rest of the file into segments.
  std::vector<std::uint64_t> segment_starts() {
    std::vector<std::uint64_t> starts{kHeaderBytes};
    if (size_ < kHeaderBytes + kMessageHeaderBytes || p_[kHeaderBytes + 2] != 'B') return starts;
    const std::uint64_t offset = kHeaderBytes;
    const std::uint16_t n = load_le<std::uint16_t>(p_ + offset);
    if (offset + kMessageHeaderBytes + n > size_) return starts;  // cut: read_segment says so
    if (n < kFlagBitsBytes) {
      fail(offset, "flag bits message ('B') of " + std::to_string(n) + " bytes: it has " +
                       std::to_string(kFlagBitsBytes) + " (compat and incompat flags, appended offsets)");
    }
    const std::uint8_t* m = p_ + offset + kMessageHeaderBytes;
    log_.has_flag_bits = true;
    std::copy(m, m + 8, log_.compat_flags.begin());
    std::copy(m + 8, m + 16, log_.incompat_flags.begin());
    for (std::size_t k = 0; k < 3; ++k) log_.appended_offsets[k] = load_le<std::uint64_t>(m + 16 + 8 * k);
    // The specification: a parser must refuse a log with an incompatible flag it does not know.
    for (std::size_t byte = 0; byte < 8; ++byte) {
      const std::uint8_t known = byte == 0 ? kIncompatDataAppended : 0;
      const auto unknown = static_cast<std::uint8_t>(log_.incompat_flags[byte] & ~known);
      if (unknown != 0) {
        fail(offset, "unknown incompatible flag bits 0x" + hex_bytes(&unknown, 1) + " in incompat_flags[" +
                         std::to_string(byte) + "]: the log uses a ULog feature this reader does not know, and "
                         "such a log must not be read");
      }
    }
    if ((log_.incompat_flags[0] & kIncompatDataAppended) == 0) return starts;
    const std::uint64_t after_flags = offset + kMessageHeaderBytes + n;
    for (const std::uint64_t a : log_.appended_offsets) {
      if (a == 0) break;  // the offsets are filled in order: the first zero ends them
      if (a < after_flags || a <= starts.back()) {
        fail(offset + kMessageHeaderBytes + 16, "appended-data offset " + std::to_string(a) +
                                                    " is not after the flag bits message and the offsets before it");
      }
      starts.push_back(a);
    }
    return starts;
  }

  void read_segment(std::uint64_t begin, std::uint64_t end, std::optional<std::uint64_t> next) {
    std::uint64_t pos = begin;
    while (pos < end) {
      const std::uint64_t left = end - pos;
      const std::uint64_t n = left >= 2 ? load_le<std::uint16_t>(p_ + pos) : 0;
      if (left < kMessageHeaderBytes || kMessageHeaderBytes + n > left) {
        log_.truncations.push_back(Truncation{pos, left, next});
        return;
      }
      const char type = static_cast<char>(p_[pos + 2]);
      message(type, pos, p_ + pos + kMessageHeaderBytes, static_cast<std::uint16_t>(n));
      ++log_.messages;
      pos += kMessageHeaderBytes + n;
    }
  }

  void message(char type, std::uint64_t offset, const std::uint8_t* m, std::uint16_t n) {
    switch (type) {
      case 'B':
        if (offset != kHeaderBytes) fail(offset, "flag bits message ('B') not first: it must be at byte 16");
        return;  // read by segment_starts
      case 'F': return format(offset, m, n);
      case 'I': return info(offset, m, n);
      case 'M': return multi_info(offset, m, n);
      case 'P': return parameter(offset, m, n, false);
      case 'Q': return parameter(offset, m, n, true);
      case 'A': return add_logged(offset, m, n);
      case 'R': return remove_logged(offset, m, n);
      case 'D': return data(offset, m, n);
      case 'L': return logged_string(offset, m, n, false);
      case 'C': return logged_string(offset, m, n, true);
      case 'S': return sync(offset, m, n);
      case 'O': return dropout(offset, m, n);
      default:
        ++log_.unknown_messages[type];  // the specification: ignore unknown messages
        return;
    }
  }

  void need(std::uint64_t offset, char type, std::uint16_t n, std::uint64_t at_least, const char* what) const {
    if (n < at_least) {
      fail(offset, type_text(type) + " message of " + std::to_string(n) + " bytes: it needs at least " +
                       std::to_string(at_least) + " (" + what + ")");
    }
  }

  // `type name` or `type[length] name`, as in a format definition or an info key.
  FieldDef field_def(std::string_view text, std::uint64_t offset, const std::string& where) const {
    const std::size_t space = text.find(' ');
    if (space == std::string_view::npos || space == 0 || space + 1 >= text.size()) {
      fail(offset, where + ": field '" + printable(text) + "' is not 'type name'");
    }
    FieldDef f;
    std::string_view type = text.substr(0, space);
    f.name = std::string(text.substr(space + 1));
    if (f.name.find(' ') != std::string::npos) fail(offset, where + ": field '" + printable(text) + "' is not 'type name'");
    const std::size_t bracket = type.find('[');
    if (bracket != std::string_view::npos) {
      const std::string_view len = type.substr(bracket + 1);
      if (len.size() < 2 || len.back() != ']') fail(offset, where + ": field '" + printable(text) + "': bad array type");
      std::uint64_t count = 0;
      for (const char c : len.substr(0, len.size() - 1)) {
        if (c < '0' || c > '9') fail(offset, where + ": field '" + printable(text) + "': bad array length");
        count = count * 10 + static_cast<std::uint64_t>(c - '0');
        if (count > kMaxMessageBytes) {
          fail(offset, where + ": field '" + printable(text) + "': array longer than a message can hold (field overflow)");
        }
      }
      if (count == 0) fail(offset, where + ": field '" + printable(text) + "': array of length 0");
      f.array_length = static_cast<std::uint32_t>(count);
      type = type.substr(0, bracket);
    }
    if (type.empty()) fail(offset, where + ": field '" + printable(text) + "' has no type");
    f.type = std::string(type);
    return f;
  }

  void format(std::uint64_t offset, const std::uint8_t* m, std::uint16_t n) {
    const std::string_view text(reinterpret_cast<const char*>(m), n);
    const std::size_t colon = text.find(':');
    if (colon == std::string_view::npos || colon == 0) {
      fail(offset, "format definition ('F') '" + printable(text) + "' is not 'name:type field;...'");
    }
    FormatDef def;
    def.name = std::string(text.substr(0, colon));
    def.offset = offset;
    const std::string where = "format '" + printable(def.name) + "'";
    std::string_view rest = text.substr(colon + 1);
    while (!rest.empty()) {
      const std::size_t semi = rest.find(';');
      const std::string_view item = rest.substr(0, semi);
      if (item.empty()) fail(offset, where + ": an empty field");
      def.fields.push_back(field_def(item, offset, where));
      if (!is_identifier(def.fields.back().name)) {
        // A C name, as PX4's fields are: the flattened names ("a.b", "a[2].b") stay unambiguous.
        fail(offset, where + ": field name '" + printable(def.fields.back().name) + "' is not a C identifier");
      }
      rest = semi == std::string_view::npos ? std::string_view() : rest.substr(semi + 1);
    }
    if (def.fields.empty()) fail(offset, where + " has no field");
    const auto [it, inserted] = log_.formats.emplace(def.name, def);
    if (!inserted) {
      fail(offset, where + " defined twice (first at byte " + std::to_string(it->second.offset) + ")");
    }
  }

  // The key and value of an info or parameter message starting at m (key_len first).
  std::pair<FieldDef, InfoValue> key_value(std::uint64_t offset, char type, const std::uint8_t* m, std::uint16_t n) const {
    const std::uint8_t key_len = m[0];
    if (1u + key_len > n) {
      fail(offset, type_text(type) + " message: key of " + std::to_string(key_len) + " bytes in a message of " +
                       std::to_string(n) + " (field overflow)");
    }
    const std::string_view key(reinterpret_cast<const char*>(m + 1), key_len);
    const FieldDef f = field_def(key, offset, type_text(type) + " key");
    InfoValue v;
    v.type = f.type;
    v.array_length = f.array_length;
    v.raw.assign(reinterpret_cast<const char*>(m + 1 + key_len), n - 1u - key_len);
    v.offset = offset;
    if (const auto base = base_type(f.type); base && *base != BaseType::kChar) {
      const std::uint64_t want = base_size(*base) * std::max<std::uint32_t>(1, f.array_length);
      if (v.raw.size() != want) {
        fail(offset, type_text(type) + " message '" + printable(key) + "': value of " + std::to_string(v.raw.size()) +
                         " bytes where its type has " + std::to_string(want));
      }
    }
    return {f, v};
  }

  void info(std::uint64_t offset, const std::uint8_t* m, std::uint16_t n) {
    need(offset, 'I', n, 1, "key length");
    auto [f, v] = key_value(offset, 'I', m, n);
    log_.info[f.name] = std::move(v);
  }

  void multi_info(std::uint64_t offset, const std::uint8_t* m, std::uint16_t n) {
    need(offset, 'M', n, 2, "is_continued, key length");
    const bool continued = m[0] != 0;
    auto [f, v] = key_value(offset, 'M', m + 1, static_cast<std::uint16_t>(n - 1));
    std::vector<InfoValue>& list = log_.multi_info[f.name];
    if (continued && !list.empty()) {
      list.back().raw += v.raw;
    } else {
      list.push_back(std::move(v));
    }
  }

  void parameter(std::uint64_t offset, const std::uint8_t* m, std::uint16_t n, bool is_default) {
    const char type = is_default ? 'Q' : 'P';
    need(offset, type, n, is_default ? 2 : 1, is_default ? "default types, key length" : "key length");
    const std::uint8_t default_types = is_default ? m[0] : 0;
    const std::uint8_t* kv = is_default ? m + 1 : m;
    const auto [f, v] = key_value(offset, type, kv, static_cast<std::uint16_t>(is_default ? n - 1 : n));
    const auto base = base_type(f.type);
    if (!base || (*base != BaseType::kInt32 && *base != BaseType::kFloat) || f.array_length != 0) {
      fail(offset, type_text(type) + " parameter '" + printable(f.name) + "' of type '" + printable(f.type) +
                       "': a parameter is int32_t or float");
    }
    Parameter p;
    p.name = f.name;
    p.type = *base;
    p.value = *base == BaseType::kInt32
                  ? static_cast<double>(static_cast<std::int32_t>(load_le<std::uint32_t>(
                        reinterpret_cast<const std::uint8_t*>(v.raw.data()))))
                  : static_cast<double>(std::bit_cast<float>(load_le<std::uint32_t>(
                        reinterpret_cast<const std::uint8_t*>(v.raw.data()))));
    p.offset = offset;
    p.default_types = default_types;
    if (is_default) {
      log_.default_parameters.push_back(p);
      return;
    }
    if (in_data_) log_.parameter_changes.push_back(p);
    log_.parameters[p.name] = p;
  }

  // The resolved layout of format `name` (memoised); `offset` is the message that needs it.
  const Layout& layout(const std::string& name, std::uint64_t offset, int depth) {
    if (const auto it = layouts_.find(name); it != layouts_.end()) return it->second;
    const auto def = log_.formats.find(name);
    if (def == log_.formats.end()) fail(offset, "unknown type '" + printable(name) + "': no format definition of it");
    if (depth > kMaxNesting || !resolving_.insert(name).second) {
      fail(def->second.offset, "format '" + printable(name) + "' nests itself or is nested deeper than " +
                                   std::to_string(kMaxNesting) + " levels");
    }
    Layout out;
    out.name = name;
    std::uint64_t size = 0;
    std::uint64_t trailing_padding = 0;
    const auto grow = [&](std::uint64_t bytes) {
      size += bytes;
      if (size > kMaxMessageBytes) {
        fail(def->second.offset, "format '" + printable(name) + "' is larger than a message can hold (" +
                                     std::to_string(kMaxMessageBytes) + " bytes; field overflow)");
      }
    };
    for (const FieldDef& f : def->second.fields) {
      const std::uint32_t count = std::max<std::uint32_t>(1, f.array_length);
      const std::uint64_t start = size;
      if (const auto base = base_type(f.type)) {
        grow(base_size(*base) * count);
        if (!f.padding()) {
          out.fields.push_back(Field{f.name, *base, count, static_cast<std::uint32_t>(start), f.array_length != 0});
        }
      } else {
        const Layout& inner = layout(f.type, def->second.offset, depth + 1);
        grow(static_cast<std::uint64_t>(inner.size) * count);
        if (!f.padding()) {
          for (std::uint32_t k = 0; k < count; ++k) {
            const std::string prefix = f.array_length != 0 ? f.name + "[" + std::to_string(k) + "]." : f.name + ".";
            for (const Field& g : inner.fields) {
              Field leaf = g;
              leaf.name = prefix + g.name;
              leaf.offset = static_cast<std::uint32_t>(start + static_cast<std::uint64_t>(k) * inner.size + g.offset);
              out.fields.push_back(std::move(leaf));
            }
          }
        }
      }
      trailing_padding = f.padding() ? size - start : 0;
    }
    out.size = static_cast<std::uint32_t>(size);
    out.logged_size = static_cast<std::uint32_t>(size - trailing_padding);
    resolving_.erase(name);
    return layouts_.emplace(name, std::move(out)).first->second;
  }

  void add_logged(std::uint64_t offset, const std::uint8_t* m, std::uint16_t n) {
    in_data_ = true;
    need(offset, 'A', n, 4, "multi_id, msg_id, a topic name");
    Subscription s;
    s.multi_id = m[0];
    s.msg_id = load_le<std::uint16_t>(m + 1);
    s.name.assign(reinterpret_cast<const char*>(m + 3), n - 3u);
    s.offset = offset;
    if (const auto it = by_msg_id_.find(s.msg_id); it != by_msg_id_.end()) {
      fail(offset, "add-logged message ('A'): msg_id " + std::to_string(s.msg_id) + " already names topic '" +
                       printable(log_.subscriptions[it->second].name) + "' (byte " +
                       std::to_string(log_.subscriptions[it->second].offset) + ")");
    }
    s.layout = layout(s.name, offset, 0);
    const Field* ts = s.layout.find("timestamp");
    if (ts == nullptr || ts->array || !is_timestamp_type(ts->type)) {
      fail(offset, "topic '" + printable(s.name) + "' has no timestamp field (uint64_t, uint32_t, uint16_t or uint8_t)");
    }
    if (ts->offset + base_size(ts->type) > s.layout.logged_size) {
      fail(offset, "topic '" + printable(s.name) + "': its timestamp lies in the padding that is not logged");
    }
    by_msg_id_[s.msg_id] = log_.subscriptions.size();
    timestamps_.push_back(*ts);
    unrollers_.emplace_back();
    log_.subscriptions.push_back(std::move(s));
  }

  void remove_logged(std::uint64_t offset, const std::uint8_t* m, std::uint16_t n) {
    need(offset, 'R', n, 2, "msg_id");
    const auto it = by_msg_id_.find(load_le<std::uint16_t>(m));
    if (it != by_msg_id_.end()) log_.subscriptions[it->second].removed = true;
  }

  void data(std::uint64_t offset, const std::uint8_t* m, std::uint16_t n) {
    need(offset, 'D', n, 2, "msg_id");
    const std::uint16_t msg_id = load_le<std::uint16_t>(m);
    const auto it = by_msg_id_.find(msg_id);
    if (it == by_msg_id_.end()) {
      fail(offset, "data message ('D') of msg_id " + std::to_string(msg_id) + ", which no add-logged message defined");
    }
    Subscription& s = log_.subscriptions[it->second];
    const std::uint64_t bytes = n - 2u;
    if (bytes != s.layout.logged_size && bytes != s.layout.size) {
      fail(offset, "data message ('D') of topic '" + printable(s.name) + "' holds " + std::to_string(bytes) +
                       " bytes, but its format has " + std::to_string(s.layout.logged_size) + " (message size mismatch)");
    }
    const Field& ts = timestamps_[it->second];
    const std::uint64_t raw = *read_unsigned(std::span<const std::uint8_t>(m + 2, bytes), ts);
    const std::uint64_t t = unrollers_[it->second].unroll(ts.type, raw);
    s.time_us.push_back(t);
    s.data_offset.push_back(offset + kMessageHeaderBytes + 2);
    last_time_us_ = t;
    ++log_.data_messages;
  }

  void logged_string(std::uint64_t offset, const std::uint8_t* m, std::uint16_t n, bool tagged) {
    in_data_ = true;
    const char type = tagged ? 'C' : 'L';
    const std::uint16_t head = tagged ? 11 : 9;
    need(offset, type, n, head, tagged ? "log level, tag, timestamp" : "log level, timestamp");
    LoggedString s;
    s.level = m[0];
    if (tagged) s.tag = load_le<std::uint16_t>(m + 1);
    s.time_us = load_le<std::uint64_t>(m + (tagged ? 3 : 1));
    s.text.assign(reinterpret_cast<const char*>(m + head), n - head);
    s.offset = offset;
    log_.strings.push_back(std::move(s));
  }

  void sync(std::uint64_t offset, const std::uint8_t* m, std::uint16_t n) {
    need(offset, 'S', n, kSyncMagic.size(), "the sync magic");
    if (!std::equal(kSyncMagic.begin(), kSyncMagic.end(), m)) {
      fail(offset, "sync message ('S') with [" + hex_bytes(m, kSyncMagic.size()) + "], not the sync magic [" +
                       hex_bytes(kSyncMagic.data(), kSyncMagic.size()) + "]");
    }
    ++log_.sync_messages;
  }

  void dropout(std::uint64_t offset, const std::uint8_t* m, std::uint16_t n) {
    need(offset, 'O', n, 2, "duration");
    log_.dropouts.push_back(Dropout{offset, load_le<std::uint16_t>(m), last_time_us_});
  }

  Log& log_;
  const std::uint8_t* p_;
  std::uint64_t size_;
  bool in_data_{false};  // after the first add-logged or logged-string message
  std::uint64_t last_time_us_{0};
  std::map<std::uint16_t, std::size_t> by_msg_id_;
  std::map<std::string, Layout> layouts_;
  std::set<std::string> resolving_;
  std::vector<Field> timestamps_;         // per subscription
  std::vector<TimeUnroller> unrollers_;   // per subscription
};

std::string error_text(std::uint64_t offset, const std::string& what) {
  std::ostringstream s;
  s << "byte " << offset << ": " << what;
  return s.str();
}

}  // namespace

bool is_identifier(std::string_view name) {
  const auto letter = [](char c) { return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || c == '_'; };
  if (name.empty() || !letter(name[0])) return false;
  return std::all_of(name.begin(), name.end(), [&](char c) { return letter(c) || (c >= '0' && c <= '9'); });
}

FormatError::FormatError(const std::string& file, std::uint64_t offset, const std::string& what)
    : io::InputError(file, 0, "", error_text(offset, what)), offset_(offset) {}

std::optional<BaseType> base_type(std::string_view name) {
  static constexpr std::pair<std::string_view, BaseType> kTypes[] = {
      {"int8_t", BaseType::kInt8},     {"uint8_t", BaseType::kUint8},   {"int16_t", BaseType::kInt16},
      {"uint16_t", BaseType::kUint16}, {"int32_t", BaseType::kInt32},   {"uint32_t", BaseType::kUint32},
      {"int64_t", BaseType::kInt64},   {"uint64_t", BaseType::kUint64}, {"float", BaseType::kFloat},
      {"double", BaseType::kDouble},   {"bool", BaseType::kBool},       {"char", BaseType::kChar}};
  for (const auto& [n, t] : kTypes) {
    if (n == name) return t;
  }
  return std::nullopt;
}

std::size_t base_size(BaseType type) {
  switch (type) {
    case BaseType::kInt8:
    case BaseType::kUint8:
    case BaseType::kBool:
    case BaseType::kChar: return 1;
    case BaseType::kInt16:
    case BaseType::kUint16: return 2;
    case BaseType::kInt32:
    case BaseType::kUint32:
    case BaseType::kFloat: return 4;
    case BaseType::kInt64:
    case BaseType::kUint64:
    case BaseType::kDouble: return 8;
  }
  return 1;
}

std::string_view base_name(BaseType type) {
  switch (type) {
    case BaseType::kInt8: return "int8_t";
    case BaseType::kUint8: return "uint8_t";
    case BaseType::kInt16: return "int16_t";
    case BaseType::kUint16: return "uint16_t";
    case BaseType::kInt32: return "int32_t";
    case BaseType::kUint32: return "uint32_t";
    case BaseType::kInt64: return "int64_t";
    case BaseType::kUint64: return "uint64_t";
    case BaseType::kFloat: return "float";
    case BaseType::kDouble: return "double";
    case BaseType::kBool: return "bool";
    case BaseType::kChar: return "char";
  }
  return "?";
}

const Field* Layout::find(std::string_view field_name) const {
  for (const Field& f : fields) {
    if (f.name == field_name) return &f;
  }
  return nullptr;
}

double read_number(std::span<const std::uint8_t> data, const Field& field, std::uint32_t element) {
  const std::size_t at = field.offset + element * base_size(field.type);
  QUADNAV_DEMAND(element < field.count && at + base_size(field.type) <= data.size(), "ULog field read outside its message");
  const std::uint8_t* p = data.data() + at;
  switch (field.type) {
    case BaseType::kInt8: return static_cast<double>(static_cast<std::int8_t>(p[0]));
    case BaseType::kUint8:
    case BaseType::kChar: return static_cast<double>(p[0]);
    case BaseType::kBool: return p[0] != 0 ? 1.0 : 0.0;
    case BaseType::kInt16: return static_cast<double>(static_cast<std::int16_t>(load_le<std::uint16_t>(p)));
    case BaseType::kUint16: return static_cast<double>(load_le<std::uint16_t>(p));
    case BaseType::kInt32: return static_cast<double>(static_cast<std::int32_t>(load_le<std::uint32_t>(p)));
    case BaseType::kUint32: return static_cast<double>(load_le<std::uint32_t>(p));
    case BaseType::kInt64: return static_cast<double>(static_cast<std::int64_t>(load_le<std::uint64_t>(p)));
    case BaseType::kUint64: return static_cast<double>(load_le<std::uint64_t>(p));
    case BaseType::kFloat: return static_cast<double>(std::bit_cast<float>(load_le<std::uint32_t>(p)));
    case BaseType::kDouble: return std::bit_cast<double>(load_le<std::uint64_t>(p));
  }
  return 0.0;
}

std::optional<std::uint64_t> read_unsigned(std::span<const std::uint8_t> data, const Field& field) {
  QUADNAV_DEMAND(field.offset + base_size(field.type) <= data.size(), "ULog field read outside its message");
  const std::uint8_t* p = data.data() + field.offset;
  switch (field.type) {
    case BaseType::kUint8: return p[0];
    case BaseType::kUint16: return load_le<std::uint16_t>(p);
    case BaseType::kUint32: return load_le<std::uint32_t>(p);
    case BaseType::kUint64: return load_le<std::uint64_t>(p);
    default: return std::nullopt;
  }
}

std::string printable(std::string_view bytes, std::size_t max_chars) {
  std::string out;
  for (const char ch : bytes.substr(0, max_chars)) {
    const auto c = static_cast<unsigned char>(ch);
    if (c >= 0x20 && c < 0x7F) {
      out += ch;
    } else {
      out += "\\x" + hex_bytes(&c, 1);
    }
  }
  if (bytes.size() > max_chars) out += "...";
  return out;
}

std::string read_text(std::span<const std::uint8_t> data, const Field& field) {
  QUADNAV_DEMAND(field.offset + field.count * base_size(field.type) <= data.size(), "ULog field read outside its message");
  const char* p = reinterpret_cast<const char*>(data.data() + field.offset);
  const std::string_view s(p, field.count * base_size(field.type));
  return std::string(s.substr(0, s.find('\0')));
}

std::optional<std::string> InfoValue::text() const {
  if (type != "char") return std::nullopt;
  return raw.substr(0, raw.find('\0'));
}

std::optional<double> InfoValue::number() const {
  const auto base = base_type(type);
  if (!base || *base == BaseType::kChar || array_length != 0 || raw.size() != base_size(*base)) return std::nullopt;
  const Field f{"", *base, 1, 0, false};
  return read_number(std::span<const std::uint8_t>(reinterpret_cast<const std::uint8_t*>(raw.data()), raw.size()), f);
}

const Subscription* Log::find(std::string_view name, std::uint8_t multi_id) const {
  for (const Subscription& s : subscriptions) {
    if (s.name == name && s.multi_id == multi_id) return &s;
  }
  return nullptr;
}

std::vector<const Subscription*> Log::instances(std::string_view name) const {
  std::vector<const Subscription*> out;
  for (const Subscription& s : subscriptions) {
    if (s.name == name) out.push_back(&s);
  }
  std::sort(out.begin(), out.end(), [](const Subscription* a, const Subscription* b) { return a->multi_id < b->multi_id; });
  return out;
}

std::span<const std::uint8_t> Log::data(const Subscription& s, std::size_t i) const {
  QUADNAV_DEMAND(i < s.data_offset.size() && s.data_offset[i] + s.layout.logged_size <= bytes.size(),
                 "ULog data message index out of range");
  return {reinterpret_cast<const std::uint8_t*>(bytes.data()) + s.data_offset[i], s.layout.logged_size};
}

std::uint64_t Log::total_dropout_ms() const {
  std::uint64_t ms = 0;
  for (const Dropout& d : dropouts) ms += d.duration_ms;
  return ms;
}

Log parse(std::string bytes, const std::string& file) {
  Log log;
  log.file = file;
  log.bytes = std::move(bytes);
  Parser(log).run();
  return log;
}

Log read_file(const std::string& path) { return parse(io::read_input_file(path, kUlogLimits), path); }

}  // namespace quadnav::ulog
