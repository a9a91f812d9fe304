// Pack assembly: timestamps, complete/partial/lost packs, out-of-place frames, realignment.

#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>

#include "quadnav/telemetry/pack_assembler.hpp"
#include "quadnav/telemetry/raw_log.hpp"
#include "stream_helpers.hpp"

namespace quadnav::telemetry {
namespace {

void erase(std::vector<std::uint8_t>& v, std::size_t from, std::size_t n) {
  v.erase(v.begin() + static_cast<std::ptrdiff_t>(from), v.begin() + static_cast<std::ptrdiff_t>(from + n));
}

void expect_identities(const DecodedLog& log) {
  const PackCounters& p = log.stats.packs;
  std::uint64_t present = 0;
  for (const PackRecord& r : log.records) present += static_cast<std::uint64_t>(r.present_count());
  EXPECT_EQ(p.frames_in, log.stats.decoder.frames_ok);
  EXPECT_EQ(p.frames_in, p.frames_accepted + p.frames_out_of_place);
  EXPECT_EQ(p.frames_accepted, present);
  EXPECT_EQ(p.records, log.records.size());
  EXPECT_EQ(p.records, p.complete + p.partial);
  if (!log.records.empty()) {
    EXPECT_EQ(p.records + p.lost, log.records.back().pack_index + 1);
  }
}

void expect_pack_equals(const PackRecord& r, const test::PackValues& truth) {
  for (std::uint8_t a = 0; a < kAddressCount; ++a) {
    if (r.has(a)) {
      EXPECT_EQ(r.values[a], truth[a]) << "pack " << r.pack_index << " address " << int(a);
    }
  }
}

TEST(TelemetryPacks, CleanStreamGivesOneCompleteRecordPerPackAt100_8065Hz) {
  const test::Stream s = test::make_stream(500, 1);
  const DecodedLog log = decode_bytes(s.bytes);
  ASSERT_EQ(log.records.size(), 500u);
  for (std::size_t k = 0; k < 500; ++k) {
    const PackRecord& r = log.records[k];
    EXPECT_EQ(r.pack_index, k);
    EXPECT_TRUE(r.complete());
    EXPECT_EQ(r.values, s.packs[k]);
    EXPECT_DOUBLE_EQ(r.t_s, static_cast<double>(k) / 100.8065);  // 8-1: one pack per downlink reset
    EXPECT_EQ(r.time_us, std::llround(static_cast<double>(k) * 1e6 / 100.8065));
  }
  EXPECT_EQ(log.records[1].time_us, 9920);  // 1 / 100.8065 Hz = 9.92 ms
  EXPECT_EQ(log.stats.packs.complete, 500u);
  EXPECT_EQ(log.stats.packs.partial + log.stats.packs.lost + log.stats.packs.frames_out_of_place, 0u);
  expect_identities(log);
}

TEST(TelemetryPacks, ACompletePackLeavesAsSoonAsItsLastFrameArrives) {
  const test::Stream s = test::make_stream(2, 2);
  Decoder d;
  PackAssembler p;
  std::vector<PackRecord> out;
  for (std::size_t i = 0; i < kPackBytes; ++i) {
    p.push(d.push(s.bytes[i]), out);
    EXPECT_EQ(out.size(), i + 1 == kPackBytes ? 1u : 0u) << i;
  }
}

TEST(TelemetryPacks, PackCutShortIsEmittedPartialWithTheMissingFieldsAbsent) {
  // The first address of pack 4 arrives before pack 3 was complete: addresses 10..19 of pack 3 lost.
  test::Stream s = test::make_stream(8, 3);
  erase(s.bytes, 3 * kPackBytes + 10 * kFrameBytes, 10 * kFrameBytes);
  for (const bool positions : {true, false}) {
    const DecodedLog log = decode_bytes(s.bytes, PackConfig{100.8065, positions});
    ASSERT_EQ(log.records.size(), 8u);
    for (std::size_t k = 0; k < 8; ++k) {
      EXPECT_EQ(log.records[k].pack_index, k);
      expect_pack_equals(log.records[k], s.packs[k]);
      EXPECT_EQ(log.records[k].complete(), k != 3);
    }
    const PackRecord& r3 = log.records[3];
    for (std::uint8_t a = 0; a < kAddressCount; ++a) {
      EXPECT_EQ(r3.has(a), a < 10);
      EXPECT_EQ(r3.value(a).has_value(), a < 10);
      EXPECT_EQ(log.stats.packs.missing[a], a < 10 ? 0u : 1u);
    }
    EXPECT_EQ(log.stats.packs.partial, 1u);
    EXPECT_EQ(log.stats.packs.lost, 0u);
    EXPECT_EQ(log.stats.packs.realignments, positions ? 1u : 0u);  // the stream is 30 bytes short
    expect_identities(log);
  }
}

TEST(TelemetryPacks, DroppedPackIsCountedAndLaterPacksKeepTheirTime) {
  // Pack 5 wiped out by line noise (60 data bytes): nothing of it arrives.
  test::Stream s = test::make_stream(10, 4);
  for (std::size_t i = 0; i < kPackBytes; ++i) s.bytes[5 * kPackBytes + i] = 0x00;
  const DecodedLog log = decode_bytes(s.bytes);
  ASSERT_EQ(log.records.size(), 9u);
  EXPECT_EQ(log.stats.packs.lost, 1u);
  EXPECT_EQ(log.stats.packs.complete, 9u);
  for (const PackRecord& r : log.records) {
    EXPECT_NE(r.pack_index, 5u);
    EXPECT_EQ(r.values, s.packs[r.pack_index]);
    EXPECT_DOUBLE_EQ(r.t_s, static_cast<double>(r.pack_index) / 100.8065);
  }
  EXPECT_EQ(log.records[5].pack_index, 6u);
  EXPECT_EQ(log.stats.decoder.bad_header_bytes, kPackBytes);
  expect_identities(log);

  // Three packs in a row, plus the tail of the one before and the head of the one after.
  test::Stream t = test::make_stream(12, 5);
  for (std::size_t i = 3 * kPackBytes + 45; i < 7 * kPackBytes + 9; ++i) t.bytes[i] = 0x2A;
  const DecodedLog log2 = decode_bytes(t.bytes);
  EXPECT_EQ(log2.stats.packs.lost, 3u);
  EXPECT_EQ(log2.stats.packs.partial, 2u);  // packs 3 and 7
  for (const PackRecord& r : log2.records) expect_pack_equals(r, t.packs[r.pack_index]);
  EXPECT_EQ(log2.records.back().pack_index, 11u);
  expect_identities(log2);
}

TEST(TelemetryPacks, NoiseBurstThatAlsoSwallowedAByteStillCountsTheLostPack) {
  // Pack 5 replaced by 59 noise bytes: the stream is one byte short and the lost pack must still be
  // counted from the length of the gap (nearest whole number of packs), keeping pack 6 at k = 6.
  test::Stream s = test::make_stream(10, 10);
  for (std::size_t i = 0; i < kPackBytes; ++i) s.bytes[5 * kPackBytes + i] = 0x15;
  erase(s.bytes, 5 * kPackBytes, 1);
  const DecodedLog log = decode_bytes(s.bytes);
  ASSERT_EQ(log.records.size(), 9u);
  EXPECT_EQ(log.stats.packs.lost, 1u);
  EXPECT_EQ(log.stats.packs.realignments, 1u);
  for (const PackRecord& r : log.records) EXPECT_EQ(r.values, s.packs[r.pack_index]);
  EXPECT_EQ(log.records[5].pack_index, 6u);
  expect_identities(log);
}

TEST(TelemetryPacks, WithoutBytePositionsAWipedPackIsInvisible) {
  // The documented limit of the address-sequence rule: with no counter on the wire, a pack of which
  // nothing arrives leaves no trace in the addresses.
  test::Stream s = test::make_stream(10, 4);
  for (std::size_t i = 0; i < kPackBytes; ++i) s.bytes[5 * kPackBytes + i] = 0x00;
  const DecodedLog log = decode_bytes(s.bytes, PackConfig{100.8065, false});
  ASSERT_EQ(log.records.size(), 9u);
  EXPECT_EQ(log.stats.packs.lost, 0u);
  EXPECT_EQ(log.records[5].pack_index, 5u);
  EXPECT_EQ(log.records[5].values, s.packs[6]);  // later packs are one pack early
}

TEST(TelemetryPacks, StreamStartingMidPackGivesAPartialFirstRecord) {
  test::Stream s = test::make_stream(4, 6);
  erase(s.bytes, 0, 7 * kFrameBytes + 1);  // the log starts inside frame 7
  const DecodedLog log = decode_bytes(s.bytes);
  ASSERT_EQ(log.records.size(), 4u);
  for (std::uint8_t a = 0; a < kAddressCount; ++a) EXPECT_EQ(log.records[0].has(a), a >= 8);
  expect_pack_equals(log.records[0], s.packs[0]);
  for (std::size_t k = 1; k < 4; ++k) {
    EXPECT_EQ(log.records[k].pack_index, k);
    EXPECT_EQ(log.records[k].values, s.packs[k]);
  }
  EXPECT_EQ(log.stats.decoder.bad_header_bytes, 2u);
  expect_identities(log);
}

TEST(TelemetryPacks, HeaderCorruptedIntoAnotherValidAddressIsDroppedAsOutOfPlace) {
  // Address 5 (mag_z) of pack 2 rewritten as address 7 (ir_x2): the frame is well formed, so only
  // its position in the stream betrays it.
  test::Stream s = test::make_stream(5, 7);
  const std::size_t at = 2 * kPackBytes + 5 * kFrameBytes;
  s.bytes[at] = static_cast<std::uint8_t>(0x80 | (7 << 2));  // and data 0x0123: a legal 10-bit value
  s.bytes[at + 1] = 0x02;
  s.bytes[at + 2] = 0x23;
  const DecodedLog log = decode_bytes(s.bytes);
  ASSERT_EQ(log.records.size(), 5u);
  EXPECT_FALSE(log.records[2].has(5));
  EXPECT_EQ(log.records[2].values[7], s.packs[2][7]);  // the real address 7, not the impostor
  EXPECT_EQ(log.stats.packs.frames_out_of_place, 1u);
  EXPECT_EQ(log.stats.packs.partial, 1u);
  expect_identities(log);

  // The sequence rule alone is fooled: the impostor takes address 7 and the real 7 opens a new pack.
  const DecodedLog seq = decode_bytes(s.bytes, PackConfig{100.8065, false});
  EXPECT_EQ(seq.records.size(), 6u);
}

TEST(TelemetryPacks, InsertedOrDroppedBytesRealignWithoutLosingFrames) {
  test::Stream s = test::make_stream(6, 8);
  // A stray header byte between two frames (e.g. a glitch on the line): the decoder reports it as a
  // truncated frame; the frames after it sit one byte later.
  s.bytes.insert(s.bytes.begin() + static_cast<std::ptrdiff_t>(2 * kPackBytes + 4 * kFrameBytes), 0xC4);
  const DecodedLog log = decode_bytes(s.bytes);
  ASSERT_EQ(log.records.size(), 6u);
  for (std::size_t k = 0; k < 6; ++k) {
    EXPECT_EQ(log.records[k].pack_index, k);
    EXPECT_EQ(log.records[k].values, s.packs[k]);
  }
  EXPECT_EQ(log.stats.packs.realignments, 1u);
  EXPECT_EQ(log.stats.packs.frames_out_of_place, 0u);
  EXPECT_EQ(log.stats.decoder.truncated_frames, 1u);
  expect_identities(log);
}

TEST(TelemetryPacks, FirmwareThatSendsOnly19AddressesStillDecodes) {
  // 8-1 speaks of "all 19 measurements"; if a firmware sent 0..18 only, every pack is 57 bytes and
  // each pack start is a realignment, but no value is lost or misfiled.
  std::vector<std::uint8_t> bytes;
  const test::Stream s = test::make_stream(20, 9);
  for (std::size_t k = 0; k < 20; ++k) {
    bytes.insert(bytes.end(), s.bytes.begin() + static_cast<std::ptrdiff_t>(k * kPackBytes),
                 s.bytes.begin() + static_cast<std::ptrdiff_t>(k * kPackBytes + 19 * kFrameBytes));
  }
  const DecodedLog log = decode_bytes(bytes);
  ASSERT_EQ(log.records.size(), 20u);
  for (std::size_t k = 0; k < 20; ++k) {
    EXPECT_EQ(log.records[k].pack_index, k);
    EXPECT_EQ(log.records[k].present_mask, PackRecord::kFullMask & ~(1U << kRcYaw));
    expect_pack_equals(log.records[k], s.packs[k]);
  }
  EXPECT_EQ(log.stats.packs.lost, 0u);
  EXPECT_EQ(log.stats.packs.missing[kRcYaw], 20u);
  expect_identities(log);
}

TEST(TelemetryPacks, RandomBytesKeepTheCountsConsistent) {
  // Fuzz: pure noise, and a clean stream with 10 % of its bytes dropped, inserted or replaced.
  std::mt19937_64 rng(99);
  std::vector<std::uint8_t> noise(300000);
  for (auto& b : noise) b = static_cast<std::uint8_t>(rng());
  for (const bool positions : {true, false}) {
    const DecodedLog log = decode_bytes(noise, PackConfig{100.8065, positions});
    EXPECT_GT(log.stats.packs.frames_in, 0u);
    expect_identities(log);
  }
  const test::Stream s = test::make_stream(2000, 100);
  std::vector<std::uint8_t> mangled;
  for (const std::uint8_t b : s.bytes) {
    const std::uint64_t r = rng() % 30;
    if (r == 0) continue;                                               // drop
    if (r == 1) mangled.push_back(static_cast<std::uint8_t>(rng()));    // insert
    mangled.push_back(r == 2 ? static_cast<std::uint8_t>(rng()) : b);  // replace or keep
  }
  const DecodedLog log = decode_bytes(mangled);
  expect_identities(log);
  EXPECT_GT(log.stats.packs.realignments, 0u);
  // Slips of a byte or two are absorbed: the pack index stays near the truth over the whole log.
  EXPECT_NEAR(static_cast<double>(log.records.back().pack_index), 1999.0, 20.0);
}

TEST(TelemetryPacks, InvalidRateIsRejected) {
  EXPECT_THROW(PackAssembler(PackConfig{0.0, true}), std::invalid_argument);
  EXPECT_THROW(PackAssembler(PackConfig{-1.0, true}), std::invalid_argument);
  EXPECT_THROW(PackAssembler(PackConfig{std::nan(""), true}), std::invalid_argument);
  // Finite but absurd: at 1e-300 Hz pack 1 was at 1e306 us, llround gave -2^63 ("-&.775808").
  EXPECT_THROW(PackAssembler(PackConfig{1e-300, true}), std::invalid_argument);
  EXPECT_THROW(PackAssembler(PackConfig{0.999, true}), std::invalid_argument);
  EXPECT_THROW(PackAssembler(PackConfig{1.0001e4, true}), std::invalid_argument);
  EXPECT_THROW(PackAssembler(PackConfig{std::numeric_limits<double>::infinity(), true}), std::invalid_argument);
  EXPECT_NO_THROW(PackAssembler(PackConfig{kMinDownlinkRate_hz, true}));
  EXPECT_NO_THROW(PackAssembler(PackConfig{kMaxDownlinkRate_hz, true}));
}

TEST(TelemetryPacks, PackTimesAtTheLowestRateStayInRange) {
  // 2^40 bytes are at most 2^40 / 3 frames, so fewer packs than that: their times fit easily.
  const PackAssembler slow(PackConfig{kMinDownlinkRate_hz, true});
  const std::uint64_t k = (std::uint64_t{1} << 40) / 3;
  EXPECT_EQ(slow.pack_time_us(k), static_cast<std::int64_t>(k) * 1000000);
  EXPECT_GT(slow.pack_time_us(k), 0);
}

TEST(TelemetryPacks, NonFrameResultsAreIgnored) {
  PackAssembler p;
  std::vector<PackRecord> out;
  DecodeResult r;
  r.status = DecodeStatus::kUnknownAddress;
  r.address = 25;
  p.push(r, out);
  p.finish(out);
  EXPECT_TRUE(out.empty());
  EXPECT_EQ(p.counters().frames_in, 0u);
}

}  // namespace
}  // namespace quadnav::telemetry
