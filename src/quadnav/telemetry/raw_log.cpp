#include "quadnav/telemetry/raw_log.hpp"

#include <array>
#include <cerrno>
#include <charconv>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <ostream>
#include <string_view>
#include <system_error>

#include "quadnav/telemetry/address_map.hpp"

namespace quadnav::telemetry {
namespace {

std::string describe_errno() { return errno != 0 ? std::strerror(errno) : "I/O error"; }

template <typename Int>
void append_int(std::string& s, Int v) {
  std::array<char, 24> buf{};
  const auto res = std::to_chars(buf.data(), buf.data() + buf.size(), v);
  s.append(buf.data(), res.ptr);
}

// Seconds with exactly six decimals from integer microseconds: exact, and the same text everywhere.
void append_time_s(std::string& s, std::int64_t time_us) {
  if (time_us < 0) {
    s += '-';
    time_us = -time_us;
  }
  append_int(s, time_us / 1000000);
  s += '.';
  std::array<char, 8> frac{};
  std::int64_t f = time_us % 1000000;
  for (int i = 5; i >= 0; --i) {
    frac[static_cast<std::size_t>(i)] = static_cast<char>('0' + f % 10);
    f /= 10;
  }
  s.append(frac.data(), 6);
}

void append_double(std::string& s, double v) {
  std::array<char, 32> buf{};
  const auto res = std::to_chars(buf.data(), buf.data() + buf.size(), v);
  s.append(buf.data(), res.ptr);
}

class JsonWriter {
 public:
  explicit JsonWriter(std::string& s) : s_(s) {}
  void open(std::string_view key) {
    item(key);
    s_ += "{";
    first_ = true;
    ++depth_;
  }
  void close() {
    --depth_;
    s_ += '\n';
    indent();
    s_ += '}';
    first_ = false;
  }
  void number(std::string_view key, std::uint64_t v) {
    item(key);
    append_int(s_, v);
  }
  void number(std::string_view key, double v) {
    item(key);
    append_double(s_, v);
  }
  void time(std::string_view key, std::int64_t time_us) {
    item(key);
    append_time_s(s_, time_us);
  }
  void boolean(std::string_view key, bool v) {
    item(key);
    s_ += v ? "true" : "false";
  }
  void text(std::string_view key, std::string_view v) {  // our own identifiers: no escaping needed
    item(key);
    s_ += '"';
    s_ += v;
    s_ += '"';
  }

 private:
  void indent() { s_.append(static_cast<std::size_t>(2 * depth_), ' '); }
  void item(std::string_view key) {
    if (depth_ == 0) return;  // the root object has no key
    s_ += first_ ? "\n" : ",\n";
    first_ = false;
    indent();
    // Keys are our own identifiers (address names and counter names): no escaping needed.
    s_ += '"';
    s_ += key;
    s_ += "\": ";
  }
  std::string& s_;
  int depth_{0};
  bool first_{true};
};

}  // namespace

FileError::FileError(std::string path, const std::string& what)
    : std::runtime_error(path + ": " + what), path_(std::move(path)) {}

StreamDecoder::StreamDecoder(PackConfig config) : decoder_(config.check), assembler_(config) {}

std::optional<DownlinkCheck> downlink_check_from_name(std::string_view name) {
  for (const DownlinkCheck c : {DownlinkCheck::kNone, DownlinkCheck::kCrc7}) {
    if (name == downlink_check_name(c)) return c;
  }
  return std::nullopt;
}

void StreamDecoder::note(const std::vector<PackRecord>& out, std::size_t from) {
  for (std::size_t i = from; i < out.size(); ++i) {
    if (!have_record_) {
      first_pack_index_ = out[i].pack_index;
      have_record_ = true;
    }
    last_pack_index_ = out[i].pack_index;
  }
}

void StreamDecoder::push(std::span<const std::uint8_t> bytes, std::vector<PackRecord>& out) {
  const std::size_t before = out.size();
  for (const std::uint8_t b : bytes) {
    const DecodeResult r = decoder_.push(b);
    if (r.ok()) assembler_.push(r, out);
  }
  note(out, before);
}

void StreamDecoder::finish(std::vector<PackRecord>& out) {
  const std::size_t before = out.size();
  (void)decoder_.finish();  // counted in the decoder's counters
  assembler_.finish(out);
  note(out, before);
}

DecodeStats StreamDecoder::stats() const {
  DecodeStats s;
  s.decoder = decoder_.counters();
  s.packs = assembler_.counters();
  s.first_pack_index = first_pack_index_;
  s.last_pack_index = last_pack_index_;
  return s;
}

DecodedLog decode_bytes(std::span<const std::uint8_t> bytes, const PackConfig& config) {
  StreamDecoder d(config);
  DecodedLog log;
  log.records.reserve(bytes.size() / kPackBytes + 2);
  d.push(bytes, log.records);
  d.finish(log.records);
  log.stats = d.stats();
  return log;
}

DecodedLog decode_file(const std::string& path, const PackConfig& config, std::uint64_t max_bytes) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw FileError(path, "cannot open the file: " + describe_errno());
  StreamDecoder d(config);
  DecodedLog log;
  std::vector<char> buf(1 << 16);
  std::uint64_t total = 0;
  while (in) {
    in.read(buf.data(), static_cast<std::streamsize>(buf.size()));
    const std::streamsize got = in.gcount();
    total += static_cast<std::uint64_t>(got);
    if (total > max_bytes) {
      const bool whole_mib = max_bytes % (1u << 20) == 0;
      throw FileError(path, "more than " + std::to_string(whole_mib ? max_bytes >> 20 : max_bytes) +
                                (whole_mib ? " MiB" : " bytes") + ", the limit for a raw byte stream");
    }
    if (got > 0) {
      const auto* bytes = reinterpret_cast<const std::uint8_t*>(buf.data());
      d.push(std::span<const std::uint8_t>(bytes, static_cast<std::size_t>(got)), log.records);
    }
  }
  if (in.bad()) throw FileError(path, "read failed: " + describe_errno());
  d.finish(log.records);
  log.stats = d.stats();
  return log;
}

std::vector<std::string> raw_csv_columns() {
  std::vector<std::string> c{"t_s"};
  for (const AddressInfo& info : kAddressMap) c.emplace_back(info.name);
  return c;
}

void write_raw_csv(std::ostream& out, const std::vector<PackRecord>& records) {
  std::string line;
  const std::vector<std::string> columns = raw_csv_columns();
  for (std::size_t i = 0; i < columns.size(); ++i) {
    if (i > 0) line += ',';
    line += columns[i];
  }
  line += '\n';
  out << line;
  for (const PackRecord& r : records) {
    line.clear();
    append_time_s(line, r.time_us);
    for (std::uint8_t a = 0; a < kAddressCount; ++a) {
      line += ',';
      if (r.has(a)) append_int(line, r.values[a]);
    }
    line += '\n';
    out << line;
  }
}

void write_error_summary_json(std::ostream& out, const DecodeStats& stats, const PackConfig& config) {
  const DecoderCounters& d = stats.decoder;
  const PackCounters& p = stats.packs;
  std::string s;
  JsonWriter j(s);
  j.open("");
  // The keys of the checked format are added only for it: a thesis log's summary is unchanged.
  const bool checked = config.check != DownlinkCheck::kNone;
  if (checked) j.text("downlink_check", downlink_check_name(config.check));
  j.number("bytes", d.bytes);
  j.number("frames_ok", d.frames_ok);
  // Every byte is in exactly one of: a complete frame, a truncated frame, a discarded byte.
  j.boolean("bytes_accounted",
            d.bytes == frame_bytes(config.check) * d.frames_complete() + d.truncated_bytes + d.bad_header_bytes);
  j.open("decoder_errors");
  j.number("bad_header_bytes", d.bad_header_bytes);
  j.number("truncated_frames", d.truncated_frames);
  j.number("truncated_bytes", d.truncated_bytes);
  j.number("unknown_address", d.unknown_address);
  j.number("value_out_of_format", d.value_out_of_format);
  if (checked) j.number("check_failed", d.check_failed);  // frames the CRC-7 rejected
  j.close();
  j.open("packs");
  j.number("downlink_rate_hz", config.downlink_rate_hz);
  j.boolean("use_byte_positions", config.use_byte_positions);
  j.number("records", p.records);
  j.number("complete", p.complete);
  j.number("partial", p.partial);
  j.number("lost", p.lost);
  j.number("frames_accepted", p.frames_accepted);
  j.number("frames_out_of_place", p.frames_out_of_place);
  j.number("realignments", p.realignments);
  const PackAssembler timing(config);
  j.time("first_t_s", p.records > 0 ? timing.pack_time_us(stats.first_pack_index) : 0);
  j.time("last_t_s", p.records > 0 ? timing.pack_time_us(stats.last_pack_index) : 0);
  j.close();
  j.open("missing_per_address");
  for (const AddressInfo& info : kAddressMap) j.number(info.name, p.missing[info.address]);
  j.close();
  j.close();
  s += '\n';
  out << s;
}

}  // namespace quadnav::telemetry
