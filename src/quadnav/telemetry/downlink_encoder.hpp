#pragma once
// The downlink frame of thesis 8-1: `1aaaaadd 0ddddddd 0ddddddd`. A header byte (MSB set) carries
// the 5-bit address and data bits 15..14; two data bytes (MSB clear) carry bits 13..7 and 6..0.
// Addresses and data formats: table 8-2. One pack is addresses 0..19 in ascending order, sent in
// pairs after every downlink reset (100.8065 Hz); nothing else is sent, so a clean stream is
// 60 bytes a pack, back to back.
//
// Freestanding C++14: only <stdint.h>; no std::, no exceptions, no heap, no floating point, so that
// avr-g++ builds this header into the onboard/ firmware unchanged. The host decoder includes it as
// well, so both ends share one definition of the layout. `int` may be 16 bits wide here (AVR):
// every shift is done on an explicitly sized type.

#include <stdint.h>

namespace quadnav {
namespace telemetry {

constexpr uint8_t kAddressCount = 20;                       // table 8-2: addresses 0..19
constexpr uint8_t kAddressSpace = 32;                       // 5 address bits
constexpr uint8_t kFrameBytes = 3;                          // 1aaaaadd 0ddddddd 0ddddddd
constexpr uint8_t kPackFrames = kAddressCount;              // every address once a pack
constexpr uint8_t kPackBytes = kPackFrames * kFrameBytes;   // 60
constexpr uint8_t kHeaderFlag = 0x80;                       // MSB set only on a header byte
constexpr uint8_t kDataMask = 0x7F;

/// The data formats of table 8-2.
enum class DataFormat : uint8_t {
  kUnsigned10,  // 0..1023: ADC counts (accelerometers, IR, gyroscopes, battery)
  kSigned16,    // -32768..32767, 16-bit two's complement (MicroMag3 magnetometer)
  kUnsigned16,  // 0..65535 (radio-controller channels)
};

/// Table 8-2, in address order.
enum Address : uint8_t {
  kAccX = 0,  // ADXL330 acceleration X-axis
  kAccY = 1,
  kAccZ = 2,
  kMagX = 3,  // MicroMag X-axis
  kMagY = 4,
  kMagZ = 5,
  kIrX1 = 6,  // infrared X-axis 1
  kIrX2 = 7,
  kIrY1 = 8,
  kIrY2 = 9,
  kIrZ1 = 10,
  kIrZ2 = 11,
  kGyroX = 12,  // IDG300 gyroscope X-axis
  kGyroY = 13,  // IDG300 gyroscope Y-axis
  kGyroZ = 14,  // ADXRS300 gyroscope Z-axis
  kBattery = 15,
  kRcThrottle = 16,  // remote controller
  kRcRoll = 17,
  kRcPitch = 18,
  kRcYaw = 19,
};

/// The order of one pack on the wire (8-1: "sent in pairs of two addresses, shown in table 8-2"):
/// ascending address, pairs (0,1), (2,3), ... (18,19).
constexpr uint8_t kDownlinkOrder[kPackFrames] = {0,  1,  2,  3,  4,  5,  6,  7,  8,  9,
                                                 10, 11, 12, 13, 14, 15, 16, 17, 18, 19};

constexpr bool is_known_address(uint8_t address) { return address < kAddressCount; }

/// Table 8-2 format of a known address (callers check is_known_address first).
constexpr DataFormat address_format(uint8_t address) {
  return (address >= kMagX && address <= kMagZ) ? DataFormat::kSigned16
         : (address >= kRcThrottle)             ? DataFormat::kUnsigned16
                                                : DataFormat::kUnsigned10;
}

constexpr int32_t format_min(DataFormat format) {
  return format == DataFormat::kSigned16 ? static_cast<int32_t>(-32768L) : static_cast<int32_t>(0);
}

constexpr int32_t format_max(DataFormat format) {
  return format == DataFormat::kUnsigned10  ? static_cast<int32_t>(1023L)
         : format == DataFormat::kSigned16 ? static_cast<int32_t>(32767L)
                                           : static_cast<int32_t>(65535L);
}

constexpr bool value_in_format(DataFormat format, int32_t value) {
  return value >= format_min(format) && value <= format_max(format);
}

/// Whether the 16 data bits as sent are a legal value of `format` (only a 10-bit format can fail).
constexpr bool word_in_format(DataFormat format, uint16_t word) {
  return format != DataFormat::kUnsigned10 || word <= static_cast<uint16_t>(1023U);
}

/// The value a 16-bit data word stands for (sign-extended for the two's-complement format).
constexpr int32_t value_from_word(DataFormat format, uint16_t word) {
  return (format == DataFormat::kSigned16 && word >= static_cast<uint16_t>(0x8000U))
             ? static_cast<int32_t>(word) - static_cast<int32_t>(65536L)
             : static_cast<int32_t>(word);
}

constexpr bool is_header_byte(uint8_t byte) { return (byte & kHeaderFlag) != 0; }
constexpr uint8_t header_address(uint8_t header) { return static_cast<uint8_t>((header >> 2) & 0x1F); }

/// The 16 data bits of a frame.
constexpr uint16_t frame_word(uint8_t header, uint8_t data_high, uint8_t data_low) {
  return static_cast<uint16_t>((static_cast<uint16_t>(header & 0x03U) << 14) |
                               (static_cast<uint16_t>(data_high & kDataMask) << 7) |
                               static_cast<uint16_t>(data_low & kDataMask));
}

enum class EncodeStatus : uint8_t {
  kOk,
  kUnknownAddress,    // address >= kAddressCount
  kValueOutOfFormat,  // value outside the address's table 8-2 format
};

/// Encodes one frame into out[0..2]. On any error nothing is written.
inline EncodeStatus encode_frame(uint8_t address, int32_t value, uint8_t out[kFrameBytes]) {
  if (!is_known_address(address)) return EncodeStatus::kUnknownAddress;
  if (!value_in_format(address_format(address), value)) return EncodeStatus::kValueOutOfFormat;
  // Modular conversion: a negative kSigned16 value becomes its two's-complement bit pattern.
  const uint16_t word = static_cast<uint16_t>(static_cast<uint32_t>(value) & 0xFFFFU);
  out[0] = static_cast<uint8_t>(kHeaderFlag | static_cast<uint8_t>(address << 2) |
                                static_cast<uint8_t>(word >> 14));
  out[1] = static_cast<uint8_t>((word >> 7) & kDataMask);
  out[2] = static_cast<uint8_t>(word & kDataMask);
  return EncodeStatus::kOk;
}

/// Encodes one whole pack, values[a] for address a, in kDownlinkOrder into out[0..59]. Every value
/// is checked first: on an error nothing is written and *bad_address (if given) names the address.
inline EncodeStatus encode_pack(const int32_t values[kAddressCount], uint8_t out[kPackBytes],
                                uint8_t* bad_address = nullptr) {
  for (uint8_t a = 0; a < kAddressCount; ++a) {
    if (!value_in_format(address_format(a), values[a])) {
      if (bad_address != nullptr) *bad_address = a;
      return EncodeStatus::kValueOutOfFormat;
    }
  }
  for (uint8_t slot = 0; slot < kPackFrames; ++slot) {
    const uint8_t a = kDownlinkOrder[slot];
    // Cannot fail: every value was checked above.
    (void)encode_frame(a, values[a], out + slot * kFrameBytes);
  }
  return EncodeStatus::kOk;
}

}  // namespace telemetry
}  // namespace quadnav
