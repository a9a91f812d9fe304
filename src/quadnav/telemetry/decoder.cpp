#include "quadnav/telemetry/decoder.hpp"

namespace quadnav::telemetry {
namespace {

// Out of line, so that the thesis format's path through push() stays small enough to be inlined
// (with the CRC inlined the thesis decoder ran 12 % slower).
[[gnu::noinline]] bool check_fails(std::uint8_t header, std::uint8_t data_high, std::uint8_t data_low,
                                   std::uint8_t check) noexcept {
  return check != frame_check(header, data_high, data_low);
}

}  // namespace

DecodeResult Decoder::truncate() noexcept {
  DecodeResult r;
  r.status = DecodeStatus::kTruncated;
  r.address = header_address(header_);
  r.offset = header_offset_;
  ++counters_.truncated_frames;
  counters_.truncated_bytes += pending_;
  pending_ = 0;
  return r;
}

DecodeResult Decoder::push(std::uint8_t byte) noexcept {
  const std::uint64_t offset = counters_.bytes++;
  if (is_header_byte(byte)) {
    // A header always starts a frame: this is what bounds the loss after a corruption.
    DecodeResult r;
    if (pending_ != 0) r = truncate();
    header_ = byte;
    header_offset_ = offset;
    pending_ = 1;
    return r;
  }
  DecodeResult r;
  switch (pending_) {
    case 0:
      r.status = DecodeStatus::kBadHeader;
      r.offset = offset;
      ++counters_.bad_header_bytes;
      return r;
    case 1:
      data_high_ = byte;
      pending_ = 2;
      return r;
    case 2:
      if (check_ == DownlinkCheck::kNone) break;
      data_low_ = byte;  // the check byte is still to come
      pending_ = 3;
      return r;
    default:
      break;
  }
  return complete(byte);
}

DecodeResult Decoder::complete(std::uint8_t last) noexcept {
  pending_ = 0;
  DecodeResult r;
  const std::uint8_t data_low = check_ == DownlinkCheck::kCrc7 ? data_low_ : last;
  r.address = header_address(header_);
  r.word = frame_word(header_, data_high_, data_low);
  r.offset = header_offset_;
  if (check_ == DownlinkCheck::kCrc7 && check_fails(header_, data_high_, data_low, last)) {
    // Nothing of a frame that fails its check is trusted, its address included.
    r.status = DecodeStatus::kCheckFailed;
    ++counters_.check_failed;
    return r;
  }
  if (!is_known_address(r.address)) {
    r.status = DecodeStatus::kUnknownAddress;
    ++counters_.unknown_address;
    return r;
  }
  const DataFormat format = address_format(r.address);
  if (!word_in_format(format, r.word)) {
    r.status = DecodeStatus::kValueOutOfFormat;
    ++counters_.value_out_of_format;
    return r;
  }
  r.status = DecodeStatus::kFrameOk;
  r.value = value_from_word(format, r.word);
  ++counters_.frames_ok;
  return r;
}

DecodeResult Decoder::finish() noexcept {
  if (pending_ != 0) return truncate();
  return DecodeResult{};
}

}  // namespace quadnav::telemetry
