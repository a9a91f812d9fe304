// Resynchronisation: one corrupted, dropped or inserted byte at every position of a frame, for every
// address in the middle of a stream, costs at most that frame (3 bytes) and the next frame decodes.

#include <cstdint>
#include <map>
#include <vector>

#include <gtest/gtest.h>

#include "quadnav/telemetry/decoder.hpp"
#include "quadnav/telemetry/pack_assembler.hpp"
#include "stream_helpers.hpp"

namespace quadnav::telemetry {
namespace {

constexpr std::size_t kPacks = 3;
constexpr std::size_t kMiddlePack = 1;

// Decoded frames keyed by the offset of their header in the stream.
std::map<std::uint64_t, DecodeResult> decoded_by_offset(const std::vector<std::uint8_t>& bytes, Decoder* d) {
  std::map<std::uint64_t, DecodeResult> m;
  for (const DecodeResult& r : test::ok_frames(test::decode_all(bytes, d))) m[r.offset] = r;
  return m;
}

// Checks that every frame except `victim` decoded at its (possibly shifted) offset, that nothing
// else decoded except possibly one frame standing in for the victim, and returns the frames lost.
int check_only_victim_lost(const test::Stream& s, const std::map<std::uint64_t, DecodeResult>& got,
                           std::size_t victim, std::int64_t shift_after, std::uint64_t shift_from) {
  int lost = 0;
  std::size_t matched = 0;
  for (std::size_t i = 0; i < s.frames.size(); ++i) {
    const test::TruthFrame& f = s.frames[i];
    const std::uint64_t at = f.offset >= shift_from ? f.offset + static_cast<std::uint64_t>(shift_after) : f.offset;
    const auto it = got.find(at);
    const bool ok = it != got.end() && it->second.address == f.address && it->second.value == f.value;
    if (i == victim) {
      if (!ok) ++lost;
      continue;
    }
    EXPECT_TRUE(ok) << "frame " << i << " (address " << int(f.address) << ") lost, victim " << victim;
    if (ok) ++matched;
  }
  // At most one decoded frame is not one of the originals (a corrupted victim read as another value).
  EXPECT_LE(got.size(), matched + 1);
  return lost;
}

TEST(TelemetryResync, EveryReplacementOfEveryByteOfAFrameCostsAtMostThatFrame) {
  const test::Stream clean = test::make_stream(kPacks, 11);
  int replacements = 0, frames_lost = 0;
  for (std::uint8_t a = 0; a < kAddressCount; ++a) {
    const std::size_t victim = kMiddlePack * kPackFrames + a;
    for (std::size_t pos = 0; pos < kFrameBytes; ++pos) {
      for (int v = 0; v < 256; ++v) {
        test::Stream s = clean;
        std::uint8_t& byte = s.bytes[clean.frames[victim].offset + pos];
        if (byte == v) continue;
        byte = static_cast<std::uint8_t>(v);
        Decoder d;
        const auto got = decoded_by_offset(s.bytes, &d);
        frames_lost += check_only_victim_lost(clean, got, victim, 0, 0);
        // The next frame decodes (also covered above; stated on its own as the issue asks).
        ASSERT_TRUE(got.count(clean.frames[victim + 1].offset)) << "pos " << pos << " v " << v;
        // At most 3 bytes outside decoded frames, every one of them counted.
        const DecoderCounters& c = d.counters();
        EXPECT_LE(c.bad_header_bytes + c.truncated_bytes + kFrameBytes * (c.unknown_address + c.value_out_of_format),
                  3u);
        EXPECT_EQ(c.bytes, kFrameBytes * c.frames_complete() + c.truncated_bytes + c.bad_header_bytes);
        ++replacements;
        if (::testing::Test::HasFailure()) return;
      }
    }
  }
  EXPECT_EQ(replacements, 20 * 3 * 255);
  EXPECT_GT(frames_lost, 0);  // the corruptions were real
}

TEST(TelemetryResync, EveryBitFlipIsDetectedOrConfinedToItsFrame) {
  const test::Stream clean = test::make_stream(kPacks, 12);
  for (std::uint8_t a = 0; a < kAddressCount; ++a) {
    const std::size_t victim = kMiddlePack * kPackFrames + a;
    for (std::size_t pos = 0; pos < kFrameBytes; ++pos) {
      for (int bit = 0; bit < 8; ++bit) {
        test::Stream s = clean;
        s.bytes[clean.frames[victim].offset + pos] ^= static_cast<std::uint8_t>(1u << bit);
        Decoder d;
        const auto got = decoded_by_offset(s.bytes, &d);
        check_only_victim_lost(clean, got, victim, 0, 0);
        // A flipped MSB always changes the byte's role: the decoder must report an error.
        if (bit == 7) {
          EXPECT_GT(d.counters().errors(), 0u) << "pos " << pos;
        }
      }
    }
  }
}

TEST(TelemetryResync, EveryDroppedByteCostsAtMostThatFrame) {
  const test::Stream clean = test::make_stream(kPacks, 13);
  for (std::uint8_t a = 0; a < kAddressCount; ++a) {
    const std::size_t victim = kMiddlePack * kPackFrames + a;
    for (std::size_t pos = 0; pos < kFrameBytes; ++pos) {
      test::Stream s = clean;
      const std::uint64_t at = clean.frames[victim].offset + pos;
      s.bytes.erase(s.bytes.begin() + static_cast<std::ptrdiff_t>(at));
      Decoder d;
      const auto got = decoded_by_offset(s.bytes, &d);
      // Frames after the victim moved one byte earlier.
      EXPECT_EQ(check_only_victim_lost(clean, got, victim, -1, clean.frames[victim + 1].offset), 1);
      // The two bytes left of the frame are counted: as stray data bytes (header dropped) or as
      // a frame truncated by the next header (a data byte dropped).
      const DecoderCounters& c = d.counters();
      EXPECT_EQ(c.bad_header_bytes + c.truncated_bytes, 2u);
      EXPECT_EQ(c.truncated_frames, pos == 0 ? 0u : 1u);
    }
  }
}

TEST(TelemetryResync, EveryInsertedByteCostsAtMostTheFrameItLandsIn) {
  const test::Stream clean = test::make_stream(kPacks, 14);
  for (std::uint8_t a = 0; a < kAddressCount; ++a) {
    const std::size_t victim = kMiddlePack * kPackFrames + a;
    for (std::size_t pos = 0; pos <= kFrameBytes; ++pos) {  // pos 0: before the header; 3: after the frame
      for (int v = 0; v < 256; ++v) {
        test::Stream s = clean;
        const std::uint64_t at = clean.frames[victim].offset + pos;
        s.bytes.insert(s.bytes.begin() + static_cast<std::ptrdiff_t>(at), static_cast<std::uint8_t>(v));
        Decoder d;
        const auto got = decoded_by_offset(s.bytes, &d);
        if (pos == 0 || pos == kFrameBytes) {
          // Between frames the stray byte is discarded alone; no frame is lost.
          const std::size_t first_moved = pos == 0 ? victim : victim + 1;
          EXPECT_EQ(check_only_victim_lost(clean, got, first_moved, 1, clean.frames[first_moved].offset), 0);
        } else {
          check_only_victim_lost(clean, got, victim, 1, clean.frames[victim + 1].offset);
        }
        if (::testing::Test::HasFailure()) return;
      }
    }
  }
}

// The same single corruptions through the pack assembler: packs keep their index, only the
// victim's field may be absent or wrong, and a header corrupted into another valid address is
// dropped as out of place instead of being filed under the wrong address.
TEST(TelemetryResync, PacksSurviveEveryReplacementOfAnyByteOfAFrame) {
  const test::Stream clean = test::make_stream(kPacks, 15);
  int out_of_place = 0;
  for (std::uint8_t a = 0; a < kAddressCount; ++a) {
    const std::size_t victim = kMiddlePack * kPackFrames + a;
    for (int v = 0; v < 256; ++v) {
      for (std::size_t pos = 0; pos < kFrameBytes; ++pos) {
        test::Stream s = clean;
        std::uint8_t& byte = s.bytes[clean.frames[victim].offset + pos];
        if (byte == v) continue;
        byte = static_cast<std::uint8_t>(v);
        Decoder d;
        PackAssembler p;
        std::vector<PackRecord> records;
        for (const std::uint8_t b : s.bytes) p.push(d.push(b), records);
        p.finish(records);
        ASSERT_EQ(records.size(), kPacks);
        for (std::size_t k = 0; k < kPacks; ++k) {
          EXPECT_EQ(records[k].pack_index, k);
          for (std::uint8_t b = 0; b < kAddressCount; ++b) {
            if (k == kMiddlePack && b == a) continue;  // the victim: absent, or wrong if undetectable
            ASSERT_TRUE(records[k].has(b)) << "pack " << k << " address " << int(b) << " victim " << int(a)
                                           << " pos " << pos << " v " << v;
            EXPECT_EQ(records[k].values[b], clean.packs[k][b]);
          }
        }
        if (pos == 0 && records[kMiddlePack].has(a)) {
          // A header still naming `a`: only its dd bits can be wrong.
          EXPECT_EQ(header_address(static_cast<std::uint8_t>(v)), a);
        }
        out_of_place += static_cast<int>(p.counters().frames_out_of_place);
        EXPECT_EQ(p.counters().lost, 0u);
      }
    }
  }
  EXPECT_GT(out_of_place, 0);  // some headers were corrupted into other valid addresses
}

}  // namespace
}  // namespace quadnav::telemetry
