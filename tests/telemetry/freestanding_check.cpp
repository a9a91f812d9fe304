// Compiled by the TelemetryFreestanding.* ctest cases (not part of telemetry_test): the encoder
// header on its own, as the onboard/ firmware would use it, under C++14 with no C++ library.

#include "quadnav/telemetry/downlink_encoder.hpp"

namespace {
using quadnav::telemetry::DataFormat;
using quadnav::telemetry::EncodeStatus;

static_assert(quadnav::telemetry::kPackBytes == 60, "20 frames of 3 bytes");
static_assert(quadnav::telemetry::address_format(3) == DataFormat::kSigned16, "MicroMag is s16");
static_assert(quadnav::telemetry::value_from_word(DataFormat::kSigned16, 0xFFFFu) == -1, "sign extension");
static_assert(quadnav::telemetry::frame_word(0xCF, 0x7F, 0x7F) == 0xFFFFu, "16 data bits");

// The CRC of the checked format, evaluated by the target compiler: the CRC-7/UMTS check value,
// and the table-free symbol step equal to the bitwise definition.
constexpr uint8_t crc7_of(const char* s, uint8_t crc) {
  return *s == 0 ? crc : crc7_of(s + 1, quadnav::telemetry::crc7_bits(crc, static_cast<uint8_t>(*s), 8));
}
static_assert(crc7_of("123456789", 0) == 0x61, "CRC-7/UMTS check value");
static_assert(quadnav::telemetry::crc7_symbol(0x5A, 0x33) == quadnav::telemetry::crc7_bits(0x5A, 0x33, 7), "symbol step");
static_assert(quadnav::telemetry::frame_check(0x94, 0x24, 0x34) == 0x38, "mag_z 0x1234");
static_assert(quadnav::telemetry::kMaxPackBytes == 80, "20 frames of 4 bytes");
}  // namespace

// What a firmware downlink step does: one pair of frames into a UART buffer.
extern "C" uint8_t quadnav_downlink_pair(const int32_t* values, uint8_t first_slot, uint8_t* out) {
  const uint8_t a = quadnav::telemetry::kDownlinkOrder[first_slot];
  const uint8_t b = quadnav::telemetry::kDownlinkOrder[first_slot + 1];
  if (quadnav::telemetry::encode_frame(a, values[a], out) != EncodeStatus::kOk) return 0;
  if (quadnav::telemetry::encode_frame(b, values[b], out + 3) != EncodeStatus::kOk) return 0;
  return 6;
}

// The same step with the check byte a frame.
extern "C" uint8_t quadnav_downlink_pair_crc7(const int32_t* values, uint8_t first_slot, uint8_t* out) {
  return quadnav::telemetry::encode_pair(values, first_slot, quadnav::telemetry::DownlinkCheck::kCrc7, out);
}

extern "C" uint8_t quadnav_downlink_pack(const int32_t* values, uint8_t* out) {
  uint8_t bad = 0xFF;
  return quadnav::telemetry::encode_pack(values, out, &bad) == EncodeStatus::kOk ? 0xFF : bad;
}
