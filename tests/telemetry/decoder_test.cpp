// The decoder's state machine: every error kind, the byte accounting, finish(), determinism.

#include <array>
#include <cstdint>
#include <random>
#include <type_traits>
#include <vector>

#include <gtest/gtest.h>

#include "quadnav/telemetry/decoder.hpp"
#include "stream_helpers.hpp"

namespace quadnav::telemetry {
namespace {

static_assert(noexcept(std::declval<Decoder&>().push(std::uint8_t{0})), "push must not throw");
static_assert(noexcept(std::declval<Decoder&>().finish()), "finish must not throw");

DecodeResult push_all(Decoder& d, std::initializer_list<std::uint8_t> bytes) {
  DecodeResult r;
  for (const std::uint8_t b : bytes) r = d.push(b);
  return r;
}

void expect_accounted(const Decoder& d) {
  const DecoderCounters& c = d.counters();
  EXPECT_EQ(c.bytes, kFrameBytes * c.frames_complete() + c.truncated_bytes + c.bad_header_bytes + d.pending_bytes());
}

TEST(TelemetryDecoder, DataByteWhereAHeaderWasExpectedIsBadHeader) {
  Decoder d;
  for (std::uint8_t b = 0; b < 0x80; ++b) {
    const DecodeResult r = d.push(b);
    EXPECT_EQ(r.status, DecodeStatus::kBadHeader);
    EXPECT_EQ(r.offset, b);
  }
  EXPECT_EQ(d.counters().bad_header_bytes, 128u);
  EXPECT_EQ(d.counters().errors(), 128u);
  // And the next good frame still decodes.
  const DecodeResult r = push_all(d, {0x94, 0x24, 0x34});
  EXPECT_EQ(r.status, DecodeStatus::kFrameOk);
  EXPECT_EQ(r.address, 5);
  EXPECT_EQ(r.value, 0x1234);
  EXPECT_EQ(r.offset, 128u);
  expect_accounted(d);
}

TEST(TelemetryDecoder, HeaderBeforeTheFrameIsCompleteIsTruncated) {
  Decoder d;
  EXPECT_EQ(d.push(0x94).status, DecodeStatus::kIncomplete);
  DecodeResult r = d.push(0x88);  // a header after the header alone
  EXPECT_EQ(r.status, DecodeStatus::kTruncated);
  EXPECT_EQ(r.address, 5);
  EXPECT_EQ(r.offset, 0u);
  EXPECT_EQ(d.counters().truncated_bytes, 1u);
  EXPECT_EQ(d.push(0x01).status, DecodeStatus::kIncomplete);
  r = d.push(0x90);  // a header after header + one data byte
  EXPECT_EQ(r.status, DecodeStatus::kTruncated);
  EXPECT_EQ(r.address, 2);
  EXPECT_EQ(r.offset, 1u);
  EXPECT_EQ(d.counters().truncated_frames, 2u);
  EXPECT_EQ(d.counters().truncated_bytes, 3u);
  // The header that cut the frame short starts the next frame.
  r = push_all(d, {0x00, 0x05});
  EXPECT_EQ(r.status, DecodeStatus::kFrameOk);
  EXPECT_EQ(r.address, 4);
  EXPECT_EQ(r.value, 5);
  EXPECT_EQ(r.offset, 3u);
  EXPECT_EQ(d.counters().frames_ok, 1u);
  expect_accounted(d);
}

TEST(TelemetryDecoder, EndOfStreamInsideAFrameIsTruncated) {
  Decoder d;
  EXPECT_EQ(d.finish().status, DecodeStatus::kIncomplete);
  push_all(d, {0x94, 0x01});
  EXPECT_EQ(d.pending_bytes(), 2);
  expect_accounted(d);
  const DecodeResult r = d.finish();
  EXPECT_EQ(r.status, DecodeStatus::kTruncated);
  EXPECT_EQ(d.pending_bytes(), 0);
  EXPECT_EQ(d.counters().truncated_bytes, 2u);
  expect_accounted(d);
}

TEST(TelemetryDecoder, Addresses20To31AreUnknown) {
  Decoder d;
  for (std::uint8_t a = kAddressCount; a < kAddressSpace; ++a) {
    for (std::uint8_t dd = 0; dd < 4; ++dd) {
      const std::uint8_t header = static_cast<std::uint8_t>(0x80 | (a << 2) | dd);
      EXPECT_EQ(d.push(header).status, DecodeStatus::kIncomplete);
      EXPECT_EQ(d.push(0x12).status, DecodeStatus::kIncomplete);
      const DecodeResult r = d.push(0x34);
      EXPECT_EQ(r.status, DecodeStatus::kUnknownAddress);
      EXPECT_EQ(r.address, a);
      EXPECT_EQ(r.word, frame_word(header, 0x12, 0x34));
    }
  }
  EXPECT_EQ(d.counters().unknown_address, 12u * 4u);
  EXPECT_EQ(d.counters().frames_ok, 0u);
  expect_accounted(d);
}

// Every word above 1023 on every 10-bit address (13 * 64512 frames), and never on the others.
TEST(TelemetryDecoder, TenBitAddressCarryingMoreThan1023IsValueOutOfFormat) {
  Decoder d;
  std::uint64_t expected = 0;
  for (std::uint8_t a = 0; a < kAddressCount; ++a) {
    const bool ten_bit = address_format(a) == DataFormat::kUnsigned10;
    for (std::uint32_t w = 1024; w <= 0xFFFF; ++w) {
      const std::uint8_t h = static_cast<std::uint8_t>(0x80 | (a << 2) | (w >> 14));
      d.push(h);
      d.push(static_cast<std::uint8_t>((w >> 7) & 0x7F));
      const DecodeResult r = d.push(static_cast<std::uint8_t>(w & 0x7F));
      if (ten_bit) {
        ASSERT_EQ(r.status, DecodeStatus::kValueOutOfFormat) << int(a) << " " << w;
        ASSERT_EQ(r.word, w);
        ++expected;
      } else {
        ASSERT_EQ(r.status, DecodeStatus::kFrameOk);
        ASSERT_EQ(r.value, value_from_word(address_format(a), static_cast<std::uint16_t>(w)));
      }
    }
  }
  EXPECT_EQ(d.counters().value_out_of_format, expected);
  EXPECT_EQ(expected, 13u * 64512u);
  expect_accounted(d);
}

// Random bytes: the per-byte results tally exactly with the counters and every byte is accounted.
TEST(TelemetryDecoder, CountersAddUpOnRandomBytes) {
  std::mt19937_64 rng(81);
  std::uniform_int_distribution<int> byte(0, 255);
  Decoder d;
  std::array<std::uint64_t, 6> tally{};
  std::uint64_t truncated_bytes_seen = 0;
  for (int i = 0; i < 200000; ++i) {
    const std::uint8_t pending = d.pending_bytes();
    const DecodeResult r = d.push(static_cast<std::uint8_t>(byte(rng)));
    ++tally[static_cast<std::size_t>(r.status)];
    if (r.status == DecodeStatus::kTruncated) truncated_bytes_seen += pending;
    expect_accounted(d);
  }
  const DecoderCounters& c = d.counters();
  EXPECT_EQ(c.bytes, 200000u);
  EXPECT_EQ(tally[static_cast<std::size_t>(DecodeStatus::kFrameOk)], c.frames_ok);
  EXPECT_EQ(tally[static_cast<std::size_t>(DecodeStatus::kBadHeader)], c.bad_header_bytes);
  EXPECT_EQ(tally[static_cast<std::size_t>(DecodeStatus::kTruncated)], c.truncated_frames);
  EXPECT_EQ(tally[static_cast<std::size_t>(DecodeStatus::kUnknownAddress)], c.unknown_address);
  EXPECT_EQ(tally[static_cast<std::size_t>(DecodeStatus::kValueOutOfFormat)], c.value_out_of_format);
  EXPECT_EQ(truncated_bytes_seen, c.truncated_bytes);
  // Random bytes hit every kind.
  EXPECT_GT(c.frames_ok, 0u);
  EXPECT_GT(c.bad_header_bytes, 0u);
  EXPECT_GT(c.truncated_frames, 0u);
  EXPECT_GT(c.unknown_address, 0u);
  EXPECT_GT(c.value_out_of_format, 0u);
}

TEST(TelemetryDecoder, SameInputSameOutput) {
  test::Stream s = test::make_stream(50, 3);
  std::mt19937_64 rng(4);
  for (auto& b : s.bytes) {
    if (rng() % 50 == 0) b = static_cast<std::uint8_t>(rng());
  }
  Decoder d1, d2;
  const auto r1 = test::decode_all(s.bytes, &d1);
  const auto r2 = test::decode_all(s.bytes, &d2);
  ASSERT_EQ(r1.size(), r2.size());
  for (std::size_t i = 0; i < r1.size(); ++i) {
    EXPECT_EQ(r1[i].status, r2[i].status);
    EXPECT_EQ(r1[i].address, r2[i].address);
    EXPECT_EQ(r1[i].word, r2[i].word);
    EXPECT_EQ(r1[i].value, r2[i].value);
    EXPECT_EQ(r1[i].offset, r2[i].offset);
  }
  EXPECT_EQ(d1.counters(), d2.counters());
  // reset() forgets everything: a reset decoder repeats the run exactly.
  d1.reset();
  EXPECT_EQ(d1.counters(), DecoderCounters{});
  const auto r3 = test::decode_all(s.bytes, &d1);
  EXPECT_EQ(d1.counters(), d2.counters());
}

}  // namespace
}  // namespace quadnav::telemetry
