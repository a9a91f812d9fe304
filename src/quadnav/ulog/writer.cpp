#include "quadnav/ulog/writer.hpp"

#include <bit>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "quadnav/io/output.hpp"

namespace quadnav::ulog {
namespace {

// The specification's header: the magic "ULog" 01 12 35, then the format version (1).
constexpr char kMagic[] = {0x55, 0x4c, 0x6f, 0x67, 0x01, 0x12, 0x35};
constexpr std::uint8_t kVersion = 1;
// A message's size is a uint16 after its 3-byte header.
constexpr std::size_t kMaxPayload = std::numeric_limits<std::uint16_t>::max();
constexpr std::size_t kFlagBitsBytes = 40;  // compat_flags[8], incompat_flags[8], appended_offsets[3]

template <class U>
void put_le(std::string& s, U v) {
  for (std::size_t i = 0; i < sizeof(U); ++i) {
    s += static_cast<char>(v & 0xFF);
    if constexpr (sizeof(U) > 1) v = static_cast<U>(v >> 8);
  }
}

// An integral value of the field's type, two's complement; out of range or not integral: misuse.
template <class T>
void put_integer(std::string& s, double v, const std::string& field) {
  if (!(std::isfinite(v) && v == std::trunc(v) && v >= static_cast<double>(std::numeric_limits<T>::min()) &&
        v <= static_cast<double>(std::numeric_limits<T>::max()))) {
    throw std::logic_error("ulog::Writer: field '" + field + "': " + std::to_string(v) + " is not a value of its type");
  }
  put_le(s, static_cast<std::make_unsigned_t<T>>(static_cast<T>(v)));
}

void put_value(std::string& s, BaseType type, double v, const std::string& field) {
  switch (type) {
    case BaseType::kInt8: return put_integer<std::int8_t>(s, v, field);
    case BaseType::kUint8: return put_integer<std::uint8_t>(s, v, field);
    case BaseType::kInt16: return put_integer<std::int16_t>(s, v, field);
    case BaseType::kUint16: return put_integer<std::uint16_t>(s, v, field);
    case BaseType::kInt32: return put_integer<std::int32_t>(s, v, field);
    case BaseType::kUint32: return put_integer<std::uint32_t>(s, v, field);
    case BaseType::kInt64: return put_integer<std::int64_t>(s, v, field);
    case BaseType::kUint64: return put_integer<std::uint64_t>(s, v, field);
    case BaseType::kFloat: return put_le(s, std::bit_cast<std::uint32_t>(static_cast<float>(v)));
    case BaseType::kDouble: return put_le(s, std::bit_cast<std::uint64_t>(v));
    case BaseType::kBool:
      if (v != 0.0 && v != 1.0) throw std::logic_error("ulog::Writer: bool field '" + field + "' given " + std::to_string(v));
      s += static_cast<char>(v == 1.0 ? 1 : 0);
      return;
    case BaseType::kChar: throw std::logic_error("ulog::Writer: char field '" + field + "' takes no number");
  }
}

void check_name(const std::string& name, const char* what) {
  if (!is_identifier(name)) throw std::logic_error(std::string("ulog::Writer: ") + what + " '" + name + "' is not a C identifier");
}

// An info or parameter message's key and value: uint8 key length, key "type name", value.
std::string key_value(const std::string& type, const std::string& name, std::string_view value) {
  const std::string key = type + " " + name;
  if (key.size() > 255) throw std::logic_error("ulog::Writer: key '" + key + "' longer than 255 bytes");
  std::string p(1, static_cast<char>(key.size()));
  p += key;
  p.append(value);
  return p;
}

}  // namespace

Writer::Writer(std::uint64_t start_time_us) {
  bytes_.append(kMagic, sizeof kMagic);
  bytes_ += static_cast<char>(kVersion);
  put_le(bytes_, start_time_us);
  // The flag bits message must come first (at byte 16): nothing set, no appended data.
  message('B', std::string(kFlagBitsBytes, '\0'));
}

void Writer::message(char type, std::string_view payload) {
  if (payload.size() > kMaxPayload) {
    throw std::logic_error(std::string("ulog::Writer: a '") + type + "' message of " + std::to_string(payload.size()) +
                           " bytes (at most 65535)");
  }
  put_le(bytes_, static_cast<std::uint16_t>(payload.size()));
  bytes_ += type;
  bytes_.append(payload);
}

void Writer::definitions_only(const char* what) const {
  if (data_started_) throw std::logic_error(std::string("ulog::Writer: ") + what + " after the data section began");
}

std::size_t field_values(const std::vector<FieldSpec>& fields) {
  std::size_t n = 0;
  for (const FieldSpec& f : fields) n += f.count();
  return n;
}

void Writer::define(const std::string& topic, const std::vector<FieldSpec>& fields) {
  definitions_only("a format");
  check_name(topic, "topic");
  if (topics_.contains(topic)) throw std::logic_error("ulog::Writer: topic '" + topic + "' defined twice");
  Topic t;
  t.fields = fields;
  t.values = field_values(fields);
  t.size = 8;
  std::string text = topic + ":uint64_t timestamp;";
  for (const FieldSpec& f : fields) {
    check_name(f.name, "field");
    if (f.name == "timestamp" || f.name.starts_with("_padding") || f.type == BaseType::kChar) {
      throw std::logic_error("ulog::Writer: field '" + f.name + "' of '" + topic + "' cannot be written");
    }
    text += std::string(base_name(f.type));
    if (f.array_length > 0) text += "[" + std::to_string(f.array_length) + "]";
    text += " " + f.name + ";";
    t.size += f.count() * base_size(f.type);
  }
  if (t.size + 2 > kMaxPayload) throw std::logic_error("ulog::Writer: topic '" + topic + "' larger than a message");
  message('F', text);
  topics_.emplace(topic, std::move(t));
}

void Writer::info(const std::string& key, std::string_view text) {
  definitions_only("an info message");
  check_name(key, "info key");
  // A char[0] value is no array (our reader refuses it, PX4 never writes one): leave the key out.
  if (text.empty()) throw std::logic_error("ulog::Writer: info '" + key + "' with an empty text");
  message('I', key_value("char[" + std::to_string(text.size()) + "]", key, text));
}

// An int32_t info value, and PX4's two parameter types: 4 bytes each.
void Writer::four_bytes(char type, const char* what, const std::string& type_name, const std::string& name,
                        std::uint32_t bits) {
  definitions_only(what);
  check_name(name, what);
  std::string v;
  put_le(v, bits);
  message(type, key_value(type_name, name, v));
}

void Writer::info_int32(const std::string& key, std::int32_t value) {
  four_bytes('I', "an info message", "int32_t", key, static_cast<std::uint32_t>(value));
}

void Writer::parameter(const std::string& name, std::int32_t value) {
  four_bytes('P', "a parameter", "int32_t", name, static_cast<std::uint32_t>(value));
}

void Writer::parameter(const std::string& name, float value) {
  four_bytes('P', "a parameter", "float", name, std::bit_cast<std::uint32_t>(value));
}

std::uint16_t Writer::subscribe(const std::string& topic, std::uint8_t multi_id) {
  const auto it = topics_.find(topic);
  if (it == topics_.end()) throw std::logic_error("ulog::Writer: topic '" + topic + "' subscribed before its format");
  if (subscribed_.size() > std::numeric_limits<std::uint16_t>::max()) throw std::logic_error("ulog::Writer: too many subscriptions");
  data_started_ = true;
  const auto id = static_cast<std::uint16_t>(subscribed_.size());
  subscribed_.push_back(&it->second);
  // 'A': uint8 multi_id, uint16 msg_id, the format's name.
  std::string p(1, static_cast<char>(multi_id));
  put_le(p, id);
  p += topic;
  message('A', p);
  return id;
}

void Writer::data(std::uint16_t msg_id, std::uint64_t timestamp_us, std::span<const double> values) {
  if (msg_id >= subscribed_.size()) throw std::logic_error("ulog::Writer: data of msg_id " + std::to_string(msg_id) + " not subscribed");
  const Topic& t = *subscribed_[msg_id];
  if (values.size() != t.values) {
    throw std::logic_error("ulog::Writer: " + std::to_string(values.size()) + " values for a format of " +
                           std::to_string(t.values));
  }
  std::string p;
  p.reserve(2 + t.size);
  put_le(p, msg_id);
  put_le(p, timestamp_us);
  std::size_t k = 0;
  for (const FieldSpec& f : t.fields) {
    for (std::uint32_t e = 0; e < f.count(); ++e) put_value(p, f.type, values[k++], f.name);
  }
  message('D', p);
}

void Writer::log(char level, std::uint64_t time_us, std::string_view text) {
  if (level < '0' || level > '7') throw std::logic_error("ulog::Writer: log level outside '0' ... '7'");
  data_started_ = true;
  std::string p(1, level);
  put_le(p, time_us);
  p.append(text);
  message('L', p);
}

std::size_t Writer::value_count(const std::string& topic) const {
  const auto it = topics_.find(topic);
  if (it == topics_.end()) throw std::logic_error("ulog::Writer: no topic '" + topic + "'");
  return it->second.values;
}

void Writer::write_file(const std::string& path) const { io::write_text_file(path, bytes_); }

}  // namespace quadnav::ulog
