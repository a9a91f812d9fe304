#pragma once
// A reader of PX4's ULog files, written after the public format specification (PX4 docs, "ULog
// File Format"; the subset read is in docs/log-format.md, "Importing a PX4 ULog"). The whole file
// is held in memory and indexed once: the header, the flag bits, the format definitions (nested
// types, arrays, padding), info and multi-info messages, parameters and default parameters, the
// subscriptions (add-logged messages: topic, multi-instance id, message id), every data message's
// time and place, the logged strings (plain and tagged), dropouts and sync messages.
//
// Bad bytes are a FormatError (an io::InputError: exit code 2) naming the file and the byte offset
// of the message at fault: not a ULog, an unknown incompatible flag, an unknown field type, a
// field or format larger than a message can hold, a message whose size does not fit its content.
// A log cut in the middle of a message (a crash, a full card, appended data that ends early) is
// read up to its last whole message and says so (Log::truncations). Unknown message types are
// skipped and counted, as the specification asks of a parser.

#include <array>
#include <cstddef>
#include <cstdint>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "quadnav/io/error.hpp"
#include "quadnav/io/input_file.hpp"

namespace quadnav::ulog {

/// A ULog file is read whole: at most 1 GiB (about 4 hours of a full PX4 log at 70 kB/s).
inline constexpr io::InputLimits kUlogLimits{"ULog file", 1024 * io::kMiB, 0, false};

/// Bad ULog bytes: an io::InputError whose message names the file and the byte offset.
class FormatError : public io::InputError {
 public:
  FormatError(const std::string& file, std::uint64_t offset, const std::string& what);
  std::uint64_t offset() const { return offset_; }

 private:
  std::uint64_t offset_;
};

enum class BaseType : std::uint8_t { kInt8, kUint8, kInt16, kUint16, kInt32, kUint32, kInt64, kUint64, kFloat, kDouble, kBool, kChar };

/// The base type named `name` ("float", "uint64_t", ...), if it is one.
std::optional<BaseType> base_type(std::string_view name);
std::size_t base_size(BaseType type);
std::string_view base_name(BaseType type);

/// A C identifier ([A-Za-z_][A-Za-z0-9_]*): what PX4's field and topic names are, and what the
/// reader accepts as a field name (and the writer writes).
bool is_identifier(std::string_view name);

/// One field of a format definition as written: `type name` or `type[length] name`.
struct FieldDef {
  std::string type;
  std::uint32_t array_length{0};  // 0: not an array
  std::string name;
  bool padding() const { return name.starts_with("_padding"); }
};

/// A format definition ('F' message): `name:field;field;...`.
struct FormatDef {
  std::string name;
  std::vector<FieldDef> fields;
  std::uint64_t offset{0};  // of its 'F' message in the file
};

/// A value (or array of values) of a base type inside a message, after the nested types are
/// flattened: "gyro_rad" (float[3]), "accel.x", "esc[2].rpm". Padding is not a field.
struct Field {
  std::string name;
  BaseType type{BaseType::kUint8};
  std::uint32_t count{1};   // array length; 1 for a scalar
  std::uint32_t offset{0};  // bytes from the start of the message's data
  bool array{false};
};

/// A format resolved into its fields' places.
struct Layout {
  std::string name;
  std::vector<Field> fields;
  std::uint32_t size{0};         // with every padding field
  std::uint32_t logged_size{0};  // what a data message holds: without a trailing padding field
  const Field* find(std::string_view field_name) const;
};

/// The number at `element` of a numeric (or bool/char) field of a message's data; the caller
/// checked element < field.count and that the data holds the layout (Log guarantees it).
double read_number(std::span<const std::uint8_t> data, const Field& field, std::uint32_t element = 0);
/// An unsigned integer field exactly (timestamps above 2^53 us too); nullopt for other types.
std::optional<std::uint64_t> read_unsigned(std::span<const std::uint8_t> data, const Field& field);
/// A char[] field as text, up to its first NUL.
std::string read_text(std::span<const std::uint8_t> data, const Field& field);
/// Bytes read from a log as printable ASCII for a message or a text file: other bytes as \xNN,
/// cut after `max_chars` with "...".
std::string printable(std::string_view bytes, std::size_t max_chars = 80);

/// One topic instance ('A' message) and where its data messages are.
struct Subscription {
  std::uint16_t msg_id{0};
  std::uint8_t multi_id{0};
  std::string name;
  Layout layout;
  std::uint64_t offset{0};   // of its 'A' message
  bool removed{false};       // an 'R' message unsubscribed it
  std::vector<std::uint64_t> time_us;      // each data message's timestamp (wrap-arounds of narrow types unrolled)
  std::vector<std::uint64_t> data_offset;  // file offset of each data message's data (after msg_id)
  std::size_t size() const { return time_us.size(); }
};

/// An info ('I'), multi-info ('M') or parameter ('P', 'Q') value: its key's type and the bytes.
struct InfoValue {
  std::string type;         // as in the key: "char[5]", "uint32_t", "float", a format name
  std::uint32_t array_length{0};
  std::string raw;          // the value's bytes (multi-info: the continued parts joined)
  std::uint64_t offset{0};  // of its (first) message
  /// A char[] value as text (up to a NUL), else nullopt.
  std::optional<std::string> text() const;
  /// A scalar numeric value, else nullopt.
  std::optional<double> number() const;
};

struct Parameter {
  std::string name;
  BaseType type{BaseType::kFloat};  // int32_t or float
  double value{0.0};
  std::uint64_t offset{0};
  std::uint8_t default_types{0};    // 'Q': bit 0 system default, bit 1 current setup's default
};

/// A logged string: 'L' (plain) or 'C' (tagged).
struct LoggedString {
  std::uint8_t level{0};  // '0' (emergency) ... '7' (debug), as in the Linux kernel
  std::optional<std::uint16_t> tag;
  std::uint64_t time_us{0};
  std::string text;
  std::uint64_t offset{0};
};

/// A dropout ('O'): messages the logger lost, of this duration.
struct Dropout {
  std::uint64_t offset{0};
  std::uint16_t duration_ms{0};
  std::uint64_t after_time_us{0};  // the last data timestamp read before it (0: none yet)
};

/// Where the data ended inside a message: read up to there, the rest of the message discarded.
struct Truncation {
  std::uint64_t offset{0};  // start of the unfinished message
  std::uint64_t bytes{0};   // its bytes that were there
  std::optional<std::uint64_t> resumed_at;  // an appended-data offset the reading went on from
};

struct Log {
  std::string file;
  std::string bytes;  // the whole file; Subscription::data_offset points into it

  std::uint8_t version{0};
  std::uint64_t start_time_us{0};  // the header's timestamp: logging started
  bool has_flag_bits{false};
  std::array<std::uint8_t, 8> compat_flags{};
  std::array<std::uint8_t, 8> incompat_flags{};
  std::array<std::uint64_t, 3> appended_offsets{};

  std::map<std::string, FormatDef> formats;
  std::map<std::string, InfoValue> info;
  std::map<std::string, std::vector<InfoValue>> multi_info;
  std::map<std::string, Parameter> parameters;        // as in the definitions, then as changed
  std::vector<Parameter> parameter_changes;           // 'P' in the data section, in file order
  std::vector<Parameter> default_parameters;          // 'Q', in file order
  std::vector<Subscription> subscriptions;            // in 'A' order
  std::vector<LoggedString> strings;
  std::vector<Dropout> dropouts;
  std::uint64_t sync_messages{0};
  std::map<char, std::uint64_t> unknown_messages;     // type -> count (skipped)
  std::vector<Truncation> truncations;
  std::uint64_t messages{0};                          // whole messages read
  std::uint64_t data_messages{0};

  /// The instance `multi_id` of topic `name`, or nullptr.
  const Subscription* find(std::string_view name, std::uint8_t multi_id = 0) const;
  /// Every instance of topic `name`, by multi_id.
  std::vector<const Subscription*> instances(std::string_view name) const;
  /// Data message `i` of `s`: its data (logged_size bytes).
  std::span<const std::uint8_t> data(const Subscription& s, std::size_t i) const;
  std::uint64_t total_dropout_ms() const;
};

/// Indexes the bytes of a ULog file; `file` names it in messages. Throws FormatError.
Log parse(std::string bytes, const std::string& file);
/// Reads and indexes a ULog file (io::read_input_file with kUlogLimits). Throws io::InputError.
Log read_file(const std::string& path);

}  // namespace quadnav::ulog
