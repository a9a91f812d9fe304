#pragma once
// A writer of ULog files after the public format specification (PX4 docs, "ULog File Format"),
// the counterpart of reader.hpp: the 16-byte header (magic, version 1, logging start), the flag
// bits message ('B', required first: no flags, no appended data), the definitions section (format
// definitions 'F', info 'I', parameters 'P'), then the data section (subscriptions 'A' with their
// multi-instance id, data 'D', logged strings 'L'). Little endian throughout, as specified.
//
// The whole file is built in memory (a run of quadnav is a few MB) and written at once through
// io::AtomicFile, so that no half-written log is ever seen under its name. Misuse by the caller
// (a definition after the data began, a name that is not a C identifier, a value count that is
// not the format's, a message larger than 65535 bytes) is a std::logic_error: the exporter checks
// the user's input before it gets here.

#include <cstdint>
#include <map>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "quadnav/ulog/reader.hpp"

namespace quadnav::ulog {

/// One field of a topic's format as written: `type name` or `type[array_length] name`.
struct FieldSpec {
  BaseType type{BaseType::kFloat};
  std::string name;
  std::uint32_t array_length{0};  // 0: a scalar
  std::uint32_t count() const { return array_length == 0 ? 1 : array_length; }
};

/// The number of values a data message of a format of `fields` takes (arrays flattened; the
/// timestamp not counted): Writer::data's `values`.
std::size_t field_values(const std::vector<FieldSpec>& fields);

class Writer {
 public:
  /// The header; `start_time_us` is the logging start (PX4: microseconds since boot).
  explicit Writer(std::uint64_t start_time_us);

  /// A topic's format ('F'). The first field is `uint64_t timestamp` (added here, as every PX4
  /// topic has it first); `fields` are the others. Definitions section only.
  void define(const std::string& topic, const std::vector<FieldSpec>& fields);
  /// Info messages ('I'): `char[len] key` with a text (not empty: char[0] is no array), `int32_t key`.
  void info(const std::string& key, std::string_view text);
  void info_int32(const std::string& key, std::int32_t value);
  /// Initial parameters ('P'): PX4's two parameter types.
  void parameter(const std::string& name, std::int32_t value);
  void parameter(const std::string& name, float value);

  /// Subscribes a defined topic as instance `multi_id` ('A'; starts the data section). Returns
  /// the msg_id its data messages carry.
  std::uint16_t subscribe(const std::string& topic, std::uint8_t multi_id = 0);
  /// One data message ('D'): the timestamp, then `values` in field order with arrays flattened,
  /// each converted to its field's type (float: rounded to nearest; integers and bool: must be
  /// integral and in range).
  void data(std::uint16_t msg_id, std::uint64_t timestamp_us, std::span<const double> values);
  /// A logged string ('L'): level '0' (emergency) ... '7' (debug), as PX4's.
  void log(char level, std::uint64_t time_us, std::string_view text);

  /// The number of values data() takes for `topic` (its fields after timestamp, arrays flattened).
  std::size_t value_count(const std::string& topic) const;
  const std::string& bytes() const { return bytes_; }
  /// Writes the file atomically (io::write_text_file: an io::AtomicFile).
  void write_file(const std::string& path) const;

 private:
  struct Topic {
    std::vector<FieldSpec> fields;  // without the timestamp
    std::size_t values{0};
    std::size_t size{0};  // data bytes after msg_id, with the timestamp
  };
  void message(char type, std::string_view payload);
  void definitions_only(const char* what) const;
  void four_bytes(char type, const char* what, const std::string& type_name, const std::string& name, std::uint32_t bits);

  std::string bytes_;
  std::map<std::string, Topic> topics_;
  std::vector<const Topic*> subscribed_;  // by msg_id
  bool data_started_{false};
};

}  // namespace quadnav::ulog
