#pragma once
// Raw downlink logs (`raw.bin`, the bytes exactly as the downlink sent them) to pack records, and
// the two outputs of `quadnav decode`: raw.csv (counts, one column per address name) and an error
// summary in JSON.

#include <cstddef>
#include <cstdint>
#include <iosfwd>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "quadnav/telemetry/decoder.hpp"
#include "quadnav/telemetry/pack_assembler.hpp"

namespace quadnav::telemetry {

/// A log file that cannot be read or written; what() names the path. (User input: the command
/// line turns it into exit code 2.)
class FileError : public std::runtime_error {
 public:
  FileError(std::string path, const std::string& what);
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

struct DecodeStats {
  DecoderCounters decoder;
  PackCounters packs;
  std::uint64_t first_pack_index{0};
  std::uint64_t last_pack_index{0};  // both 0 when there are no records
};

struct DecodedLog {
  std::vector<PackRecord> records;
  DecodeStats stats;
};

/// Decoder + PackAssembler for a stream fed in chunks of any size.
class StreamDecoder {
 public:
  explicit StreamDecoder(PackConfig config = {});
  void push(std::span<const std::uint8_t> bytes, std::vector<PackRecord>& out);
  /// End of stream (a frame in progress counts as truncated, the open pack is emitted).
  void finish(std::vector<PackRecord>& out);
  DecodeStats stats() const;
  const PackConfig& config() const { return assembler_.config(); }

 private:
  Decoder decoder_;
  PackAssembler assembler_;
  bool have_record_{false};
  std::uint64_t first_pack_index_{0};
  std::uint64_t last_pack_index_{0};
  void note(const std::vector<PackRecord>& out, std::size_t from);
};

/// "none" or "crc7" (downlink_check_name) to the format; nullopt for any other name.
std::optional<DownlinkCheck> downlink_check_from_name(std::string_view name);

DecodedLog decode_bytes(std::span<const std::uint8_t> bytes, const PackConfig& config = {});
/// Reads and decodes a whole file, as it is read. Throws FileError if it cannot be read or holds
/// more than `max_bytes` (a device such as /dev/zero never ends).
DecodedLog decode_file(const std::string& path, const PackConfig& config = {},
                       std::uint64_t max_bytes = std::uint64_t{1} << 30);

/// raw.csv header: t_s, then the address names in address order.
std::vector<std::string> raw_csv_columns();
/// One row a record: t_s (from time_us, 6 decimals), then counts; an empty cell where absent.
void write_raw_csv(std::ostream& out, const std::vector<PackRecord>& records);
/// Error summary (hand-written JSON, keys in a fixed order; a checked stream adds downlink_check
/// and decoder_errors.check_failed).
void write_error_summary_json(std::ostream& out, const DecodeStats& stats, const PackConfig& config);
// Files: `quadnav decode` streams these into io::AtomicOstream (temporary name, renamed when
// complete, removed on SIGINT/SIGTERM with the other outputs).

}  // namespace quadnav::telemetry
