// The checked downlink (DownlinkCheck::kCrc7, docs/telemetry.md "The checked downlink"): the CRC
// against its catalogue check value and an independent polynomial division, its Hamming distance
// at the frame length, the frame layout, encoder -> decoder bit for bit, resynchronisation after
// every single-byte damage, and what random bytes give.

#include <array>
#include <cstdint>
#include <cstdio>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "quadnav/telemetry/raw_log.hpp"
#include "stream_helpers.hpp"

namespace quadnav::telemetry {
namespace {

constexpr DownlinkCheck kCrc7 = DownlinkCheck::kCrc7;
constexpr std::uint32_t kGenerator = 0xC5;  // x^7 + x^6 + x^2 + 1, with its x^7 term

// The reference, written from the definition and not from the encoder's shift register: the
// remainder of m(x) x^7 divided by g(x), for a message of n bits.
std::uint8_t remainder_of(std::uint64_t message, int n_bits) {
  std::uint64_t v = message << 7;
  for (int i = n_bits + 6; i >= 7; --i) {
    if (((v >> i) & 1U) != 0) v ^= static_cast<std::uint64_t>(kGenerator) << (i - 7);
  }
  return static_cast<std::uint8_t>(v);
}

std::uint8_t crc7_of_bytes(const std::string& s) {
  std::uint8_t crc = 0;
  for (const char c : s) crc = crc7_bits(crc, static_cast<std::uint8_t>(c), 8);
  return crc;
}

TEST(DownlinkCrc7, CheckValueOfTheCatalogueIs0x61) {
  // CRC-7/UMTS: width 7, poly 0x45, init 0, refin/refout false, xorout 0, check 0x61.
  EXPECT_EQ(crc7_of_bytes("123456789"), 0x61);
  // The same through the reference division (the nine bytes as one 72-bit message, in two halves).
  std::uint64_t hi = 0, lo = 0;
  const std::string msg = "123456789";
  for (int i = 0; i < 4; ++i) hi = (hi << 8) | static_cast<std::uint8_t>(msg[static_cast<std::size_t>(i)]);
  for (int i = 4; i < 9; ++i) lo = (lo << 8) | static_cast<std::uint8_t>(msg[static_cast<std::size_t>(i)]);
  // (hi x^40 + lo) x^7 = (hi x^7) x^40 + lo x^7 = (r x^33 + lo) x^7 (mod g), r = hi x^7 mod g.
  const std::uint64_t folded = (static_cast<std::uint64_t>(remainder_of(hi, 32)) << 33) ^ lo;
  EXPECT_EQ(remainder_of(folded, 40), 0x61);
  EXPECT_EQ(crc7_of_bytes(""), 0x00);
  EXPECT_NE(crc7_of_bytes("123456788"), 0x61);
}

TEST(DownlinkCrc7, SymbolStepIsTheBitwiseDefinitionForEveryRegisterAndSymbol) {
  for (unsigned crc = 0; crc < 128; ++crc) {
    for (unsigned sym = 0; sym < 128; ++sym) {
      ASSERT_EQ(crc7_symbol(static_cast<std::uint8_t>(crc), static_cast<std::uint8_t>(sym)),
                crc7_bits(static_cast<std::uint8_t>(crc), static_cast<std::uint8_t>(sym), 7))
          << crc << " " << sym;
    }
  }
}

TEST(DownlinkCrc7, FrameCheckIsThePolynomialRemainderForEveryPayload) {
  // All 2^21 payloads (address, dd and 14 data bits), against the division.
  for (std::uint32_t m = 0; m < (1U << 21); ++m) {
    const auto h = static_cast<std::uint8_t>(kHeaderFlag | (m >> 14));
    const auto d1 = static_cast<std::uint8_t>((m >> 7) & kDataMask);
    const auto d2 = static_cast<std::uint8_t>(m & kDataMask);
    ASSERT_EQ(frame_check(h, d1, d2), remainder_of(m, 21)) << m;
  }
}

// Syndromes of the 28 codeword bit positions (21 payload + 7 check): an error pattern is
// undetected iff its syndromes XOR to zero.
std::array<std::uint8_t, 28> syndromes() {
  std::array<std::uint8_t, 28> s{};
  for (int i = 0; i < 28; ++i) {
    s[static_cast<std::size_t>(i)] = i < 7 ? static_cast<std::uint8_t>(1U << i)
                                           : remainder_of(std::uint64_t{1} << (i - 7), 21);
  }
  return s;
}

TEST(DownlinkCrc7, HammingDistanceIsFourAtTheFrameLength) {
  // The reason for the polynomial (docs/telemetry.md): every error of 1, 2 or 3 bits anywhere in
  // the 28 bits of a frame's payload and check is detected, and some of 4 bits are not (the
  // Hamming bound allows no 7-bit check more at 21 bits). 329 undetected patterns of weight 4
  // out of C(28, 4) = 20475 (tools/crc_hamming.py lists every 7-bit polynomial).
  const auto s = syndromes();
  for (int i = 0; i < 28; ++i) {
    ASSERT_NE(s[static_cast<std::size_t>(i)], 0) << i;
    for (int j = i + 1; j < 28; ++j) {
      const auto sij = static_cast<std::uint8_t>(s[static_cast<std::size_t>(i)] ^ s[static_cast<std::size_t>(j)]);
      ASSERT_NE(sij, 0) << i << " " << j;
      for (int k = j + 1; k < 28; ++k) ASSERT_NE(sij ^ s[static_cast<std::size_t>(k)], 0) << i << " " << j << " " << k;
    }
  }
  int undetected4 = 0;
  for (int i = 0; i < 28; ++i)
    for (int j = i + 1; j < 28; ++j)
      for (int k = j + 1; k < 28; ++k)
        for (int l = k + 1; l < 28; ++l) {
          const auto x = s[static_cast<std::size_t>(i)] ^ s[static_cast<std::size_t>(j)] ^
                         s[static_cast<std::size_t>(k)] ^ s[static_cast<std::size_t>(l)];
          undetected4 += x == 0 ? 1 : 0;
        }
  EXPECT_EQ(undetected4, 329);
}

TEST(DownlinkCrc7, FrameLayoutIsTheThesisFrameAndItsCheck) {
  // The thesis examples of docs/telemetry.md with the check byte (values from the division).
  struct Example {
    std::uint8_t address;
    std::int32_t value;
    std::array<std::uint8_t, 4> bytes;
  };
  for (const Example& e : {Example{kMagZ, 0x1234, {0x94, 0x24, 0x34, 0x38}}, Example{kRcYaw, 65535, {0xCF, 0x7F, 0x7F, 0x51}},
                           Example{kMagX, -1, {0x8F, 0x7F, 0x7F, 0x5F}}, Example{kMagY, -32768, {0x92, 0x00, 0x00, 0x17}},
                           Example{kAccX, 1023, {0x80, 0x07, 0x7F, 0x21}}}) {
    std::array<std::uint8_t, 4> out{};
    ASSERT_EQ(encode_frame(e.address, e.value, kCrc7, out.data()), EncodeStatus::kOk);
    EXPECT_EQ(out, e.bytes) << int(e.address);
    std::array<std::uint8_t, 3> thesis{};
    ASSERT_EQ(encode_frame(e.address, e.value, thesis.data()), EncodeStatus::kOk);
    EXPECT_TRUE(std::equal(thesis.begin(), thesis.end(), out.begin()));  // the first three bytes are 8-1's
    EXPECT_EQ(out[3] & kHeaderFlag, 0);                                   // the check is a data byte
  }
  // Errors write nothing, as in the thesis format.
  std::array<std::uint8_t, 4> out{1, 2, 3, 4};
  EXPECT_EQ(encode_frame(20, 0, kCrc7, out.data()), EncodeStatus::kUnknownAddress);
  EXPECT_EQ(encode_frame(kAccX, 1024, kCrc7, out.data()), EncodeStatus::kValueOutOfFormat);
  EXPECT_EQ(out, (std::array<std::uint8_t, 4>{1, 2, 3, 4}));
  EXPECT_EQ(frame_bytes(kCrc7), 4);
  EXPECT_EQ(pack_bytes(kCrc7), 80);
  EXPECT_EQ(pack_bytes(DownlinkCheck::kNone), 60);
}

TEST(DownlinkCrc7, ThePackOfTheCheckedFormatIsTheThesisPackWithAByteAfterEachFrame) {
  std::mt19937_64 rng(14);
  for (int n = 0; n < 200; ++n) {
    const test::PackValues v = test::random_pack(rng);
    std::array<std::uint8_t, kPackBytes> thesis{};
    std::array<std::uint8_t, kMaxPackBytes> checked{};
    ASSERT_EQ(encode_pack(v.data(), thesis.data()), EncodeStatus::kOk);
    ASSERT_EQ(encode_pack(v.data(), kCrc7, checked.data()), EncodeStatus::kOk);
    for (std::size_t f = 0; f < kPackFrames; ++f) {
      for (std::size_t i = 0; i < 3; ++i) ASSERT_EQ(checked[4 * f + i], thesis[3 * f + i]);
      ASSERT_EQ(checked[4 * f + 3], frame_check(thesis[3 * f], thesis[3 * f + 1], thesis[3 * f + 2]));
    }
  }
  // A value out of format: nothing written, the address named.
  test::PackValues v{};
  v[kGyroZ] = 4096;
  std::array<std::uint8_t, kMaxPackBytes> out{};
  out.fill(0xEE);
  std::uint8_t bad = 0xFF;
  EXPECT_EQ(encode_pack(v.data(), kCrc7, out.data(), &bad), EncodeStatus::kValueOutOfFormat);
  EXPECT_EQ(bad, kGyroZ);
  for (const std::uint8_t b : out) EXPECT_EQ(b, 0xEE);
}

void expect_accounted(const Decoder& d) {
  const DecoderCounters& c = d.counters();
  EXPECT_EQ(c.bytes, 4 * c.frames_complete() + c.truncated_bytes + c.bad_header_bytes + d.pending_bytes());
}

TEST(DownlinkCrc7, EncoderToDecoderBitForBit) {
  const test::Stream s = test::make_stream(500, 7, kCrc7);
  ASSERT_EQ(s.bytes.size(), 500u * 80u);
  Decoder d(kCrc7);
  std::size_t next = 0;
  for (std::size_t i = 0; i < s.bytes.size(); ++i) {
    const DecodeResult r = d.push(s.bytes[i]);
    expect_accounted(d);
    if (i % 4 != 3) {
      ASSERT_EQ(r.status, DecodeStatus::kIncomplete) << i;
      continue;
    }
    ASSERT_EQ(r.status, DecodeStatus::kFrameOk) << i;
    const test::TruthFrame& f = s.frames[next++];
    EXPECT_EQ(r.offset, f.offset);
    EXPECT_EQ(r.address, f.address);
    EXPECT_EQ(r.value, f.value);
  }
  EXPECT_EQ(next, s.frames.size());
  EXPECT_EQ(d.finish().status, DecodeStatus::kIncomplete);
  EXPECT_EQ(d.counters().frames_ok, s.frames.size());
  EXPECT_EQ(d.counters().errors(), 0u);
  // Through the assembler: every pack complete, at its index, with its values.
  const DecodedLog log = decode_bytes(s.bytes, PackConfig{100.8065, true, kCrc7});
  ASSERT_EQ(log.records.size(), s.packs.size());
  for (std::size_t k = 0; k < s.packs.size(); ++k) {
    EXPECT_EQ(log.records[k].pack_index, k);
    EXPECT_TRUE(log.records[k].complete());
    EXPECT_EQ(log.records[k].values, s.packs[k]);
  }
  EXPECT_EQ(log.stats.packs.lost, 0u);
  EXPECT_EQ(log.stats.packs.frames_out_of_place, 0u);
  EXPECT_EQ(log.stats.packs.realignments, 0u);
}

TEST(DownlinkCrc7, EverySingleByteDamageCostsAtMostItsFrameAndIsNeverAcceptedAsAValue) {
  // Every byte of three packs replaced by each of the 255 other values: the frame holding it is
  // lost (check failed, bad header or truncated), never decoded with a wrong value, and every other
  // frame decodes. On the thesis format the same damage is accepted as a wrong value in 7-bit
  // positions (docs/telemetry.md, "Resynchronisation bound").
  const test::Stream s = test::make_stream(3, 21, kCrc7);
  std::size_t cases = 0;
  for (std::size_t pos = 0; pos < s.bytes.size(); ++pos) {
    for (int delta = 1; delta < 256; ++delta) {
      std::vector<std::uint8_t> bytes = s.bytes;
      bytes[pos] = static_cast<std::uint8_t>(bytes[pos] ^ delta);
      Decoder d(kCrc7);
      std::map<std::uint64_t, DecodeResult> ok;
      for (const DecodeResult& r : test::ok_frames(test::decode_all(bytes, &d))) ok[r.offset] = r;
      expect_accounted(d);
      const std::uint64_t hit_frame = pos / 4;
      for (const test::TruthFrame& f : s.frames) {
        const auto it = ok.find(f.offset);
        if (f.offset / 4 == hit_frame) {
          ASSERT_EQ(it, ok.end()) << "damaged frame accepted: byte " << pos << " ^ " << delta;
          continue;
        }
        ASSERT_NE(it, ok.end()) << "untouched frame lost: byte " << pos << " ^ " << delta << " frame " << f.offset;
        ASSERT_EQ(it->second.value, f.value);
      }
      // Nothing else: an impostor header can start no frame that passes (its check fails or it is cut short).
      ASSERT_EQ(ok.size(), s.frames.size() - 1) << pos << " ^ " << delta;
      ++cases;
    }
  }
  EXPECT_EQ(cases, 240u * 255u);
}

TEST(DownlinkCrc7, ResynchronisesAfterDroppedAndInsertedBytes) {
  // A byte dropped, or one inserted, at every position of pack 2: the frame it falls in is lost,
  // the assembler realigns on the shifted positions, and every later frame lands in its pack.
  // A dropped byte or an inserted header always cuts the frame short; an inserted data byte
  // shifts the frame's bits, which the check misses with probability 1/128 (then that one field
  // holds a wrong value: counted, and only ever that field).
  const test::Stream s = test::make_stream(6, 33, kCrc7);
  std::uint64_t collisions = 0;
  for (std::size_t pos = 0; pos < 80; ++pos) {
    const std::uint8_t hit_address = kDownlinkOrder[pos / 4];
    std::vector<std::uint8_t> dropped = s.bytes;
    dropped.erase(dropped.begin() + static_cast<std::ptrdiff_t>(160 + pos));
    std::vector<std::uint8_t> data = s.bytes, header = s.bytes;
    data.insert(data.begin() + static_cast<std::ptrdiff_t>(160 + pos), std::uint8_t{0x15});
    header.insert(header.begin() + static_cast<std::ptrdiff_t>(160 + pos), std::uint8_t{0xA9});
    for (const auto* bytes : {&dropped, &data, &header}) {
      const DecodedLog log = decode_bytes(*bytes, PackConfig{100.8065, true, kCrc7});
      ASSERT_EQ(log.records.size(), 6u) << pos;
      EXPECT_EQ(log.records.back().pack_index, 5u) << pos;
      std::uint64_t wrong = 0, present = 0;
      for (const PackRecord& r : log.records) {
        for (std::uint8_t addr = 0; addr < kAddressCount; ++addr) {
          if (!r.has(addr)) continue;
          ++present;
          if (r.values[addr] == s.packs[r.pack_index][addr]) continue;
          ++wrong;
          EXPECT_TRUE(bytes == &data && r.pack_index == 2 && addr == hit_address) << pos;
        }
      }
      collisions += wrong;
      EXPECT_GE(present, 6u * 20u - 1u) << pos;  // at most the frame the byte fell in
    }
  }
  EXPECT_LE(collisions, 3u);  // 60 shifted frames, 1/128 each: expected 0.5
}

TEST(DownlinkCrc7, RandomBytesGiveNearlyNoFrames) {
  // 1 MB of seeded random bytes: the thesis format finds ~29,600 "frames" in it, the checked one
  // ~1/128 of its candidates (docs/telemetry.md, "Measured: integrity"), and the assembler's
  // byte positions keep almost all of those out of the records.
  std::mt19937_64 rng(20080601);
  std::vector<std::uint8_t> noise(1 << 20);
  for (auto& b : noise) b = static_cast<std::uint8_t>(rng() >> 56);
  const DecodedLog thesis = decode_bytes(noise);
  const DecodedLog checked = decode_bytes(noise, PackConfig{100.8065, true, kCrc7});
  std::printf("[ figure ] 1 MiB of random bytes: thesis format %llu frames ok (%llu in records); crc7 %llu frames ok "
              "(%llu in records), %llu failed the check\n",
              static_cast<unsigned long long>(thesis.stats.decoder.frames_ok),
              static_cast<unsigned long long>(thesis.stats.packs.frames_accepted),
              static_cast<unsigned long long>(checked.stats.decoder.frames_ok),
              static_cast<unsigned long long>(checked.stats.packs.frames_accepted),
              static_cast<unsigned long long>(checked.stats.decoder.check_failed));
  EXPECT_GT(thesis.stats.decoder.frames_ok, 25000u);
  EXPECT_LT(checked.stats.decoder.frames_ok, 200u);  // expected about 90 (1/128 of the candidates that fit a format)
  EXPECT_LT(checked.stats.packs.frames_accepted, 20u);
  EXPECT_GT(checked.stats.decoder.check_failed, 20000u);
}

TEST(DownlinkCrc7, TheWrongFormatIsNoticed) {
  const test::Stream thesis = test::make_stream(50, 3);
  const test::Stream checked = test::make_stream(50, 3, kCrc7);
  // A thesis log read as checked: every frame is cut short by the next header, nothing decodes.
  const DecodedLog a = decode_bytes(thesis.bytes, PackConfig{100.8065, true, kCrc7});
  EXPECT_EQ(a.stats.decoder.frames_ok, 0u);
  EXPECT_TRUE(a.records.empty());
  // A checked log read as the thesis's: the values decode, every check byte is a bad-header byte
  // (what `quadnav decode` notes), and the positions are wrong for 60-byte packs.
  const DecodedLog b = decode_bytes(checked.bytes);
  EXPECT_EQ(b.stats.decoder.frames_ok, checked.frames.size());
  EXPECT_EQ(b.stats.decoder.bad_header_bytes, checked.frames.size());
}

TEST(DownlinkCrc7, ErrorSummaryNamesTheFormatAndCountsFailedChecks) {
  test::Stream s = test::make_stream(10, 5, kCrc7);
  s.bytes[3 * 80 + 7 * 4 + 2] ^= 0x01;  // pack 3, ir_x2: a data bit; the check catches it
  const PackConfig cfg{100.8065, true, kCrc7};
  const DecodedLog log = decode_bytes(s.bytes, cfg);
  EXPECT_EQ(log.stats.decoder.check_failed, 1u);
  EXPECT_FALSE(log.records[3].has(kIrX2));
  EXPECT_EQ(log.stats.packs.partial, 1u);
  std::ostringstream out;
  write_error_summary_json(out, log.stats, cfg);
  const std::string j = out.str();
  EXPECT_EQ(j.find("{\n  \"downlink_check\": \"crc7\",\n  \"bytes\": 800,"), 0u) << j;
  EXPECT_NE(j.find("\"check_failed\": 1\n"), std::string::npos) << j;
  EXPECT_NE(j.find("\"bytes_accounted\": true"), std::string::npos) << j;
  // The thesis format's summary has neither key.
  std::ostringstream none;
  write_error_summary_json(none, decode_bytes(test::make_stream(2, 5).bytes).stats, PackConfig{});
  EXPECT_EQ(none.str().find("check"), std::string::npos) << none.str();
  EXPECT_EQ(downlink_check_from_name("crc7"), kCrc7);
  EXPECT_EQ(downlink_check_from_name("none"), DownlinkCheck::kNone);
  EXPECT_FALSE(downlink_check_from_name("crc8").has_value());
}

}  // namespace
}  // namespace quadnav::telemetry
