#pragma once
// Hand-built ULog bytes for the tests (after the format specification, PX4 docs "ULog File
// Format"): each call appends one message, so a test writes the log it needs message by message
// and knows every byte offset (offset() before a call is that message's offset).

#include <bit>
#include <cstdint>
#include <initializer_list>
#include <string>
#include <string_view>
#include <type_traits>

namespace quadnav::testing {

class UlogBytes {
 public:
  /// The 16-byte header: magic, version, logging start [us].
  explicit UlogBytes(std::uint8_t version = 1, std::uint64_t start_us = 1000) {
    bytes_.append("\x55\x4c\x6f\x67\x01\x12\x35", 7);
    bytes_ += static_cast<char>(version);
    bytes_ += le(start_us);
  }

  /// Little-endian bytes of an integer or floating-point value.
  template <class T>
  static std::string le(T v) {
    std::string s;
    if constexpr (sizeof(T) == 4 && std::is_floating_point_v<T>) {
      return le(std::bit_cast<std::uint32_t>(v));
    } else if constexpr (sizeof(T) == 8 && std::is_floating_point_v<T>) {
      return le(std::bit_cast<std::uint64_t>(v));
    } else {
      using U = std::make_unsigned_t<T>;
      auto u = static_cast<U>(v);
      for (std::size_t i = 0; i < sizeof(T); ++i) {
        s += static_cast<char>(u & 0xFF);
        u = static_cast<U>(u >> 8);
      }
      return s;
    }
  }

  /// A message of `type` with `payload` (the 3-byte header computed).
  UlogBytes& message(char type, std::string_view payload) {
    bytes_ += le(static_cast<std::uint16_t>(payload.size()));
    bytes_ += type;
    bytes_.append(payload);
    return *this;
  }

  UlogBytes& flag_bits(std::uint8_t compat0, std::uint8_t incompat0, std::initializer_list<std::uint64_t> appended = {},
                       std::uint8_t incompat_byte = 0, std::uint8_t incompat_value = 0) {
    std::string p(16, '\0');
    p[0] = static_cast<char>(compat0);
    p[8] = static_cast<char>(incompat0);
    if (incompat_byte > 0) p[8 + incompat_byte] = static_cast<char>(incompat_value);
    std::size_t k = 0;
    for (const std::uint64_t a : appended) {
      p += le(a);
      ++k;
    }
    for (; k < 3; ++k) p += le(std::uint64_t{0});
    return message('B', p);
  }
  UlogBytes& format(std::string_view text) { return message('F', text); }
  UlogBytes& info(std::string_view key, std::string_view value) { return message('I', kv(key, value)); }
  UlogBytes& multi_info(bool continued, std::string_view key, std::string_view value) {
    return message('M', std::string(1, static_cast<char>(continued ? 1 : 0)) + kv(key, value));
  }
  UlogBytes& parameter(std::string_view key, std::string_view value) { return message('P', kv(key, value)); }
  UlogBytes& default_parameter(std::uint8_t types, std::string_view key, std::string_view value) {
    return message('Q', std::string(1, static_cast<char>(types)) + kv(key, value));
  }
  UlogBytes& add(std::uint8_t multi_id, std::uint16_t msg_id, std::string_view topic) {
    return message('A', std::string(1, static_cast<char>(multi_id)) + le(msg_id) + std::string(topic));
  }
  UlogBytes& remove(std::uint16_t msg_id) { return message('R', le(msg_id)); }
  UlogBytes& data(std::uint16_t msg_id, std::string_view fields) { return message('D', le(msg_id) + std::string(fields)); }
  UlogBytes& logging(std::uint8_t level, std::uint64_t time_us, std::string_view text) {
    return message('L', std::string(1, static_cast<char>(level)) + le(time_us) + std::string(text));
  }
  UlogBytes& tagged(std::uint8_t level, std::uint16_t tag, std::uint64_t time_us, std::string_view text) {
    return message('C', std::string(1, static_cast<char>(level)) + le(tag) + le(time_us) + std::string(text));
  }
  UlogBytes& sync() { return message('S', std::string("\x2F\x73\x13\x20\x25\x0C\xBB\x12", 8)); }
  UlogBytes& dropout(std::uint16_t ms) { return message('O', le(ms)); }

  std::size_t offset() const { return bytes_.size(); }
  const std::string& str() const { return bytes_; }

 private:
  static std::string kv(std::string_view key, std::string_view value) {
    return std::string(1, static_cast<char>(key.size())) + std::string(key) + std::string(value);
  }
  std::string bytes_;
};

}  // namespace quadnav::testing
