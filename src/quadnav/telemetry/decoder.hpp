#pragma once
// Byte-at-a-time decoder of the downlink frame `1aaaaadd 0ddddddd 0ddddddd` (8-1). A small state
// machine (waiting for a header / have the header / have the header and one data byte) that returns
// one result per byte, like MAVLink's parser: it never allocates, never throws, and resynchronises
// on the next header byte, because only a header has its MSB set. A single corrupted byte costs at
// most the frame it belongs to (3 bytes); see docs/telemetry.md for the cases.
//
// With DownlinkCheck::kCrc7 a frame has a fourth byte, its CRC-7 (downlink_encoder.hpp); a frame
// whose check does not match is rejected whole (kCheckFailed) before its address or value is
// looked at, like MAVLINK_FRAMING_BAD_CRC. The sync and the resynchronisation are the same.

#include <cstdint>

#include "quadnav/telemetry/downlink_encoder.hpp"

namespace quadnav::telemetry {

enum class DecodeStatus : std::uint8_t {
  kIncomplete,        // byte taken, frame not complete yet
  kFrameOk,           // a valid frame: address, word, value
  kBadHeader,         // a data byte where a header was expected; the byte is discarded
  kTruncated,         // the frame at `offset` was cut short (a header arrived, or the stream ended)
  kUnknownAddress,    // a complete frame with address 20..31; discarded
  kValueOutOfFormat,  // a complete frame whose data are outside its address's format; discarded
  kCheckFailed,       // kCrc7 only: a complete frame whose check byte does not match; discarded
};

struct DecodeResult {
  DecodeStatus status{DecodeStatus::kIncomplete};
  std::uint8_t address{0};  // kFrameOk, kUnknownAddress, kValueOutOfFormat, kTruncated (kCheckFailed: as received)
  std::uint16_t word{0};    // the 16 data bits as sent (complete frames)
  std::int32_t value{0};    // kFrameOk: the value in the address's format (s16 sign-extended)
  std::uint64_t offset{0};  // stream offset of the frame's header (kBadHeader: of the byte itself)

  constexpr bool ok() const { return status == DecodeStatus::kFrameOk; }
};

/// Every byte the decoder has seen is accounted for exactly once (F = frame_bytes(check): 3, or 4
/// with the check):
///   bytes == F * frames_complete() + truncated_bytes + bad_header_bytes + Decoder::pending_bytes().
struct DecoderCounters {
  std::uint64_t bytes{0};
  std::uint64_t frames_ok{0};
  std::uint64_t bad_header_bytes{0};     // kBadHeader results (one per discarded byte)
  std::uint64_t truncated_frames{0};     // kTruncated results
  std::uint64_t truncated_bytes{0};      // bytes of the truncated frames (1 or 2 each)
  std::uint64_t unknown_address{0};      // kUnknownAddress results
  std::uint64_t value_out_of_format{0};  // kValueOutOfFormat results
  std::uint64_t check_failed{0};         // kCheckFailed results (always 0 without a check)

  constexpr std::uint64_t frames_complete() const {
    return frames_ok + unknown_address + value_out_of_format + check_failed;
  }
  /// Number of error results (each kind counts its results).
  constexpr std::uint64_t errors() const {
    return bad_header_bytes + truncated_frames + unknown_address + value_out_of_format + check_failed;
  }
  friend constexpr bool operator==(const DecoderCounters&, const DecoderCounters&) = default;
};

class Decoder {
 public:
  explicit Decoder(DownlinkCheck check = DownlinkCheck::kNone) noexcept
      : check_(check), frame_bytes_(telemetry::frame_bytes(check)) {}

  /// Takes the next byte of the stream and says what it completed.
  DecodeResult push(std::uint8_t byte) noexcept;
  /// End of stream: a frame still in progress is reported (and counted) as kTruncated;
  /// otherwise returns kIncomplete. The decoder is then ready for a new stream position.
  DecodeResult finish() noexcept;
  /// Forgets the frame in progress and all counters (the format stays).
  void reset() noexcept { *this = Decoder{check_}; }

  const DecoderCounters& counters() const noexcept { return counters_; }
  /// Bytes of the frame in progress (0 .. frame_bytes() - 1).
  std::uint8_t pending_bytes() const noexcept { return pending_; }
  DownlinkCheck check() const noexcept { return check_; }
  std::uint8_t frame_bytes() const noexcept { return frame_bytes_; }

 private:
  DecodeResult truncate() noexcept;
  DecodeResult complete(std::uint8_t last) noexcept;

  DownlinkCheck check_;
  std::uint8_t frame_bytes_;  // 3, or 4 with the check
  DecoderCounters counters_{};
  std::uint64_t header_offset_{0};
  std::uint8_t header_{0};
  std::uint8_t data_high_{0};
  std::uint8_t data_low_{0};  // kCrc7: the second data byte, until the check byte arrives
  std::uint8_t pending_{0};
};

}  // namespace quadnav::telemetry
