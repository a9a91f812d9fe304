// Frame layout and the table 8-2 address map; encode -> decode over every value of every address.

#include <algorithm>
#include <array>
#include <cctype>
#include <cstdint>
#include <set>
#include <string>

#include <gtest/gtest.h>

#include "quadnav/telemetry/address_map.hpp"
#include "quadnav/telemetry/decoder.hpp"
#include "quadnav/telemetry/downlink_encoder.hpp"

namespace quadnav::telemetry {
namespace {

using Bytes = std::array<std::uint8_t, kFrameBytes>;

Bytes encode(std::uint8_t address, std::int32_t value) {
  Bytes b{};
  EXPECT_EQ(encode_frame(address, value, b.data()), EncodeStatus::kOk) << int(address) << " " << value;
  return b;
}

TEST(TelemetryEncoder, FrameLayoutIs1aaaaadd0ddddddd0ddddddd) {
  // Worked by hand from the 8-1 layout: header = 1, 5 address bits, data bits 15..14.
  EXPECT_EQ(encode(5, 0x1234), (Bytes{0x94, 0x24, 0x34}));    // 1 00101 00, 0100100, 0110100
  EXPECT_EQ(encode(19, 0xFFFF), (Bytes{0xCF, 0x7F, 0x7F}));   // 1 10011 11
  EXPECT_EQ(encode(3, -1), (Bytes{0x8F, 0x7F, 0x7F}));        // two's complement 0xFFFF
  EXPECT_EQ(encode(4, -32768), (Bytes{0x92, 0x00, 0x00}));    // 0x8000: 1 00100 10
  EXPECT_EQ(encode(0, 1023), (Bytes{0x80, 0x07, 0x7F}));      // 10 bits: dd = 00
  EXPECT_EQ(encode(16, 0x4000), (Bytes{0xC1, 0x00, 0x00}));   // bit 14 lands in the header
  EXPECT_EQ(encode(12, 0x80), (Bytes{0xB0, 0x01, 0x00}));     // bit 7 is the first high data bit
}

TEST(TelemetryEncoder, OnlyTheHeaderHasItsMsbSet) {
  for (std::uint8_t a = 0; a < kAddressCount; ++a) {
    const DataFormat f = address_format(a);
    for (std::int32_t v : {format_min(f), format_max(f), (format_min(f) + format_max(f)) / 2}) {
      const Bytes b = encode(a, v);
      EXPECT_TRUE(is_header_byte(b[0]));
      EXPECT_FALSE(is_header_byte(b[1]));
      EXPECT_FALSE(is_header_byte(b[2]));
      EXPECT_EQ(header_address(b[0]), a);
    }
  }
}

// Every address and EVERY value of its format: 13 * 2^10 + 7 * 2^16 frames.
TEST(TelemetryEncoder, RoundTripEveryValueOfEveryAddress) {
  Decoder d;
  std::uint64_t frames = 0;
  for (std::uint8_t a = 0; a < kAddressCount; ++a) {
    const DataFormat f = address_format(a);
    for (std::int32_t v = format_min(f); v <= format_max(f); ++v) {
      Bytes b{};
      ASSERT_EQ(encode_frame(a, v, b.data()), EncodeStatus::kOk);
      ASSERT_EQ(d.push(b[0]).status, DecodeStatus::kIncomplete);
      ASSERT_EQ(d.push(b[1]).status, DecodeStatus::kIncomplete);
      const DecodeResult r = d.push(b[2]);
      ASSERT_EQ(r.status, DecodeStatus::kFrameOk) << int(a) << " " << v;
      ASSERT_EQ(r.address, a);
      ASSERT_EQ(r.value, v) << int(a);
      ASSERT_EQ(r.offset, frames * kFrameBytes);
      ASSERT_EQ(value_from_word(f, r.word), v);
      ++frames;
    }
  }
  EXPECT_EQ(frames, 13u * 1024u + 7u * 65536u);
  EXPECT_EQ(d.counters().frames_ok, frames);
  EXPECT_EQ(d.counters().errors(), 0u);
}

TEST(TelemetryEncoder, ValueOutsideFormatIsAnErrorAndWritesNothing) {
  for (std::uint8_t a = 0; a < kAddressCount; ++a) {
    const DataFormat f = address_format(a);
    for (std::int32_t v : {format_min(f) - 1, format_max(f) + 1, format_min(f) - 100000, format_max(f) + 100000,
                           INT32_MIN, INT32_MAX}) {
      Bytes b{0xAA, 0xBB, 0xCC};
      EXPECT_EQ(encode_frame(a, v, b.data()), EncodeStatus::kValueOutOfFormat) << int(a) << " " << v;
      EXPECT_EQ(b, (Bytes{0xAA, 0xBB, 0xCC}));
    }
  }
  // The table 8-2 ranges themselves.
  EXPECT_EQ(format_max(DataFormat::kUnsigned10), 1023);
  EXPECT_EQ(format_min(DataFormat::kSigned16), -32768);
  EXPECT_EQ(format_max(DataFormat::kSigned16), 32767);
  EXPECT_EQ(format_max(DataFormat::kUnsigned16), 65535);
}

TEST(TelemetryEncoder, UnknownAddressIsAnErrorAndWritesNothing) {
  for (int a = kAddressCount; a <= 255; ++a) {
    Bytes b{0xAA, 0xBB, 0xCC};
    EXPECT_EQ(encode_frame(static_cast<std::uint8_t>(a), 0, b.data()), EncodeStatus::kUnknownAddress);
    EXPECT_EQ(b, (Bytes{0xAA, 0xBB, 0xCC}));
  }
}

TEST(TelemetryEncoder, PackIsEveryAddressOnceInAscendingOrder) {
  // 8-1: addresses sent in pairs in table 8-2 order after each downlink reset.
  for (std::uint8_t slot = 0; slot < kPackFrames; ++slot) EXPECT_EQ(kDownlinkOrder[slot], slot);
  std::array<std::int32_t, kAddressCount> values{};
  for (std::uint8_t a = 0; a < kAddressCount; ++a) values[a] = address_format(a) == DataFormat::kSigned16 ? -a : a;
  std::array<std::uint8_t, kPackBytes> out{};
  ASSERT_EQ(encode_pack(values.data(), out.data()), EncodeStatus::kOk);
  for (std::uint8_t slot = 0; slot < kPackFrames; ++slot) {
    const std::uint8_t a = kDownlinkOrder[slot];
    const Bytes expected = encode(a, values[a]);
    for (std::size_t i = 0; i < kFrameBytes; ++i) EXPECT_EQ(out[slot * kFrameBytes + i], expected[i]);
  }
}

TEST(TelemetryEncoder, PackWithABadValueWritesNothingAndNamesTheAddress) {
  std::array<std::int32_t, kAddressCount> values{};
  values[kIrY2] = 1024;  // 10-bit address
  std::array<std::uint8_t, kPackBytes> out{};
  out.fill(0x55);
  std::uint8_t bad = 0xFF;
  EXPECT_EQ(encode_pack(values.data(), out.data(), &bad), EncodeStatus::kValueOutOfFormat);
  EXPECT_EQ(bad, kIrY2);
  EXPECT_TRUE(std::all_of(out.begin(), out.end(), [](std::uint8_t b) { return b == 0x55; }));
}

TEST(TelemetryAddressMap, MatchesTable8_2) {
  // Transcribed from table 8-2: address -> format.
  const std::array<DataFormat, kAddressCount> expected{
      DataFormat::kUnsigned10, DataFormat::kUnsigned10, DataFormat::kUnsigned10,  // ADXL330 x y z
      DataFormat::kSigned16,   DataFormat::kSigned16,   DataFormat::kSigned16,    // MicroMag x y z
      DataFormat::kUnsigned10, DataFormat::kUnsigned10, DataFormat::kUnsigned10,  // IR x1 x2 y1
      DataFormat::kUnsigned10, DataFormat::kUnsigned10, DataFormat::kUnsigned10,  // IR y2 z1 z2
      DataFormat::kUnsigned10, DataFormat::kUnsigned10, DataFormat::kUnsigned10,  // gyros x y z
      DataFormat::kUnsigned10,                                                    // battery
      DataFormat::kUnsigned16, DataFormat::kUnsigned16, DataFormat::kUnsigned16,  // RC thr roll pitch
      DataFormat::kUnsigned16};                                                   // RC yaw
  const std::array<const char*, kAddressCount> names{
      "acc_x", "acc_y", "acc_z", "mag_x",  "mag_y",  "mag_z",  "ir_x1",   "ir_x2",       "ir_y1",   "ir_y2",
      "ir_z1", "ir_z2", "gyro_x", "gyro_y", "gyro_z", "battery", "rc_throttle", "rc_roll", "rc_pitch", "rc_yaw"};
  std::set<std::string> seen;
  for (std::uint8_t a = 0; a < kAddressCount; ++a) {
    const AddressInfo& info = address_info(a);
    EXPECT_EQ(info.address, a);
    EXPECT_EQ(info.format, expected[a]) << info.name;
    EXPECT_EQ(address_format(a), expected[a]);
    EXPECT_EQ(info.name, names[a]);
    EXPECT_TRUE(seen.insert(std::string(info.name)).second);
    for (const char c : info.name) EXPECT_TRUE(std::islower(static_cast<unsigned char>(c)) || std::isdigit(static_cast<unsigned char>(c)) || c == '_');
    EXPECT_EQ(address_from_name(info.name), a);
    EXPECT_FALSE(info.unit.empty());
    EXPECT_FALSE(info.description.empty());
  }
  EXPECT_FALSE(address_from_name("gyro_p").has_value());
  EXPECT_EQ(format_name(DataFormat::kSigned16), "s16");
}

}  // namespace
}  // namespace quadnav::telemetry
