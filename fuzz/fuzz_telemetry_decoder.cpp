// libFuzzer target: arbitrary bytes -> the downlink decoder (one byte at a time) and the pack
// assembler, in both frame formats (the thesis's and the CRC-7 checked one) and both pack modes. A
// finding is a crash, a sanitizer report, or a broken invariant (QUADNAV_FUZZ_CHECK aborts, so
// libFuzzer saves the input):
//  - every byte is accounted for exactly once (DecoderCounters identity), per-byte results tally
//    with the counters, at most F - 1 bytes pending (F = 3, or 4 with the check);
//  - a kFrameOk frame is exactly its F bytes of the input, re-encoded bit for bit by encode_frame
//    (so that no bad frame passes as good: on the thesis format this is all there is, with the
//    check it includes the check byte), with an address 0..19 and a value in its table 8-2
//    format; error results point at bytes that really are what the status says (kCheckFailed: the
//    last byte is not the CRC-7 of the other three);
//  - the PackAssembler identities (pack_assembler.hpp), rising pack indices and times;
//  - chunking does not matter: StreamDecoder fed in input-dependent chunks equals decode_bytes.

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "fuzz_check.hpp"
#include "quadnav/telemetry/decoder.hpp"
#include "quadnav/telemetry/downlink_encoder.hpp"
#include "quadnav/telemetry/pack_assembler.hpp"
#include "quadnav/telemetry/raw_log.hpp"

namespace {

using namespace quadnav::telemetry;


struct Tally {
  std::uint64_t ok{0}, bad_header{0}, truncated{0}, truncated_bytes{0}, unknown{0}, out_of_format{0}, check_failed{0};
};

void check_result(const DecodeResult& r, std::span<const std::uint8_t> in, std::uint64_t consumed,
                  std::uint8_t pending_before, DownlinkCheck check, Tally& t) {
  const std::uint8_t frame = frame_bytes(check);
  switch (r.status) {
    case DecodeStatus::kIncomplete:
      return;
    case DecodeStatus::kBadHeader:
      ++t.bad_header;
      QUADNAV_FUZZ_CHECK(r.offset < consumed && !is_header_byte(in[r.offset]));
      return;
    case DecodeStatus::kTruncated:
      ++t.truncated;
      t.truncated_bytes += pending_before;
      QUADNAV_FUZZ_CHECK(pending_before >= 1 && pending_before < frame);
      QUADNAV_FUZZ_CHECK(r.offset + pending_before <= consumed);
      QUADNAV_FUZZ_CHECK(is_header_byte(in[r.offset]));
      QUADNAV_FUZZ_CHECK(r.address == header_address(in[r.offset]));
      return;
    case DecodeStatus::kFrameOk:
    case DecodeStatus::kUnknownAddress:
    case DecodeStatus::kValueOutOfFormat:
    case DecodeStatus::kCheckFailed:
      break;
  }
  // A complete frame: its F bytes are the last F consumed.
  QUADNAV_FUZZ_CHECK(pending_before == frame - 1);
  QUADNAV_FUZZ_CHECK(r.offset + frame == consumed);
  const std::uint8_t* f = in.data() + r.offset;
  QUADNAV_FUZZ_CHECK(is_header_byte(f[0]));
  for (std::uint8_t i = 1; i < frame; ++i) QUADNAV_FUZZ_CHECK(!is_header_byte(f[i]));
  QUADNAV_FUZZ_CHECK(r.address == header_address(f[0]));
  QUADNAV_FUZZ_CHECK(r.word == frame_word(f[0], f[1], f[2]));
  const bool check_matches = check == DownlinkCheck::kNone || f[3] == frame_check(f[0], f[1], f[2]);
  if (r.status == DecodeStatus::kCheckFailed) {
    ++t.check_failed;
    QUADNAV_FUZZ_CHECK(!check_matches);
    return;
  }
  QUADNAV_FUZZ_CHECK(check_matches);
  if (r.status == DecodeStatus::kUnknownAddress) {
    ++t.unknown;
    QUADNAV_FUZZ_CHECK(!is_known_address(r.address));
    return;
  }
  QUADNAV_FUZZ_CHECK(is_known_address(r.address));
  const DataFormat format = address_format(r.address);
  if (r.status == DecodeStatus::kValueOutOfFormat) {
    ++t.out_of_format;
    QUADNAV_FUZZ_CHECK(!word_in_format(format, r.word));
    return;
  }
  ++t.ok;
  QUADNAV_FUZZ_CHECK(value_in_format(format, r.value));
  std::uint8_t again[kMaxFrameBytes]{};
  QUADNAV_FUZZ_CHECK(encode_frame(r.address, r.value, check, again) == EncodeStatus::kOk);
  QUADNAV_FUZZ_CHECK(std::equal(again, again + frame, f));
}

// The byte-at-a-time decoder on its own; returns the number of kFrameOk results.
std::uint64_t check_decoder(std::span<const std::uint8_t> in, DownlinkCheck check) {
  Decoder d(check);
  const std::uint64_t frame = frame_bytes(check);
  Tally t;
  for (std::size_t i = 0; i < in.size(); ++i) {
    const std::uint8_t pending = d.pending_bytes();
    const DecodeResult r = d.push(in[i]);
    check_result(r, in, i + 1, pending, check, t);
    QUADNAV_FUZZ_CHECK(d.pending_bytes() < frame);
    const DecoderCounters& c = d.counters();
    QUADNAV_FUZZ_CHECK(c.bytes == i + 1);
    QUADNAV_FUZZ_CHECK(c.bytes == frame * c.frames_complete() + c.truncated_bytes + c.bad_header_bytes + d.pending_bytes());
  }
  const std::uint8_t pending = d.pending_bytes();
  const DecodeResult end = d.finish();
  check_result(end, in, in.size(), pending, check, t);
  QUADNAV_FUZZ_CHECK(d.pending_bytes() == 0);
  QUADNAV_FUZZ_CHECK(d.finish().status == DecodeStatus::kIncomplete);
  const DecoderCounters& c = d.counters();
  QUADNAV_FUZZ_CHECK(c.bytes == in.size());
  QUADNAV_FUZZ_CHECK(c.frames_ok == t.ok && c.bad_header_bytes == t.bad_header && c.truncated_frames == t.truncated &&
             c.truncated_bytes == t.truncated_bytes && c.unknown_address == t.unknown &&
             c.value_out_of_format == t.out_of_format && c.check_failed == t.check_failed);
  QUADNAV_FUZZ_CHECK(c.bytes == frame * c.frames_complete() + c.truncated_bytes + c.bad_header_bytes);
  QUADNAV_FUZZ_CHECK(c.errors() == t.bad_header + t.truncated + t.unknown + t.out_of_format + t.check_failed);
  if (check == DownlinkCheck::kNone) QUADNAV_FUZZ_CHECK(c.check_failed == 0);
  return c.frames_ok;
}

void check_log(const DecodedLog& log, std::uint64_t frames_ok, const PackAssembler& timing) {
  const PackCounters& p = log.stats.packs;
  QUADNAV_FUZZ_CHECK(log.stats.decoder.frames_ok == frames_ok);
  QUADNAV_FUZZ_CHECK(p.frames_in == frames_ok);
  QUADNAV_FUZZ_CHECK(p.frames_in == p.frames_accepted + p.frames_out_of_place);
  QUADNAV_FUZZ_CHECK(p.records == log.records.size());
  QUADNAV_FUZZ_CHECK(p.records == p.complete + p.partial);
  std::uint64_t present = 0;
  std::array<std::uint64_t, kAddressCount> missing{};
  std::uint64_t complete = 0;
  for (std::size_t i = 0; i < log.records.size(); ++i) {
    const PackRecord& r = log.records[i];
    QUADNAV_FUZZ_CHECK(r.present_mask != 0 && (r.present_mask & ~PackRecord::kFullMask) == 0);
    if (i > 0) QUADNAV_FUZZ_CHECK(r.pack_index > log.records[i - 1].pack_index);
    QUADNAV_FUZZ_CHECK(r.time_us == timing.pack_time_us(r.pack_index));
    QUADNAV_FUZZ_CHECK(r.t_s == timing.pack_time_s(r.pack_index));
    present += static_cast<std::uint64_t>(r.present_count());
    if (r.complete()) ++complete;
    for (std::uint8_t a = 0; a < kAddressCount; ++a) {
      if (r.has(a)) {
        QUADNAV_FUZZ_CHECK(value_in_format(address_format(a), r.values[a]));
      } else {
        QUADNAV_FUZZ_CHECK(r.values[a] == 0);
        if (!r.complete()) ++missing[a];
      }
    }
  }
  QUADNAV_FUZZ_CHECK(present == p.frames_accepted);
  QUADNAV_FUZZ_CHECK(complete == p.complete);
  QUADNAV_FUZZ_CHECK(missing == p.missing);
  if (log.records.empty()) {
    QUADNAV_FUZZ_CHECK(p.frames_accepted == 0 && p.lost == 0);
    QUADNAV_FUZZ_CHECK(log.stats.first_pack_index == 0 && log.stats.last_pack_index == 0);
  } else {
    QUADNAV_FUZZ_CHECK(log.records.front().pack_index == 0);
    QUADNAV_FUZZ_CHECK(log.stats.first_pack_index == 0);
    QUADNAV_FUZZ_CHECK(log.stats.last_pack_index == log.records.back().pack_index);
    QUADNAV_FUZZ_CHECK(p.records + p.lost == log.records.back().pack_index + 1);
  }
}

// One frame format: the decoder alone, then with the assembler in both pack modes, whole and in chunks.
void check_format(std::span<const std::uint8_t> in, DownlinkCheck check) {
  const std::uint64_t frames_ok = check_decoder(in, check);
  for (const bool positions : {true, false}) {
    const PackConfig config{100.8065, positions, check};
    const PackAssembler timing(config);
    const DecodedLog log = decode_bytes(in, config);
    check_log(log, frames_ok, timing);
    // Chunk sizes taken from the data itself (1..64 bytes), so the fuzzer explores them too.
    StreamDecoder s(config);
    std::vector<PackRecord> records;
    std::size_t pos = 0;
    while (pos < in.size()) {
      const std::size_t n = std::min<std::size_t>(in.size() - pos, 1U + (in[pos] & 0x3FU));
      s.push(in.subspan(pos, n), records);
      pos += n;
    }
    s.finish(records);
    QUADNAV_FUZZ_CHECK(records == log.records);
    const DecodeStats st = s.stats();
    QUADNAV_FUZZ_CHECK(st.decoder == log.stats.decoder && st.packs == log.stats.packs &&
               st.first_pack_index == log.stats.first_pack_index && st.last_pack_index == log.stats.last_pack_index);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::span<const std::uint8_t> in(data, size);
  check_format(in, DownlinkCheck::kNone);
  check_format(in, DownlinkCheck::kCrc7);
  return 0;
}
