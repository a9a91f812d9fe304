#pragma once
// The downlink frame of thesis 8-1: `1aaaaadd 0ddddddd 0ddddddd`. A header byte (MSB set) carries
// the 5-bit address and data bits 15..14; two data bytes (MSB clear) carry bits 13..7 and 6..0.
// Addresses and data formats: table 8-2. One pack is addresses 0..19 in ascending order, sent in
// pairs after every downlink reset (100.8065 Hz); nothing else is sent, so a clean stream is
// 60 bytes a pack, back to back.
//
// The checked variant (DownlinkCheck::kCrc7, not in the thesis) appends a fourth byte to every
// frame, `0ccccccc`: the CRC-7/UMTS of the frame's 21 payload bits. It keeps the 7-bit data bytes
// and the header's MSB as the only sync, so the decoder resynchronises exactly as on the thesis
// format; docs/telemetry.md, "The checked downlink", says why this CRC and why per frame.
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

/// The frame format on the wire. kNone is the thesis's (8-1) and the default; kCrc7 adds a check
/// byte to every frame (1aaaaadd 0ddddddd 0ddddddd 0ccccccc).
enum class DownlinkCheck : uint8_t {
  kNone,  // 1aaaaadd 0ddddddd 0ddddddd (8-1): no integrity check
  kCrc7,  // + 0ccccccc, c = CRC-7/UMTS of the 21 payload bits
};

constexpr uint8_t kCheckedFrameBytes = 4;
constexpr uint8_t kMaxFrameBytes = kCheckedFrameBytes;
constexpr uint8_t kMaxPackBytes = kPackFrames * kMaxFrameBytes;  // 80

constexpr uint8_t frame_bytes(DownlinkCheck check) {
  return check == DownlinkCheck::kCrc7 ? kCheckedFrameBytes : kFrameBytes;
}
constexpr uint8_t pack_bytes(DownlinkCheck check) {
  return static_cast<uint8_t>(kPackFrames * frame_bytes(check));  // 60 or 80
}
/// The name of the scenario key telemetry.downlink_check and of `quadnav decode --check`.
constexpr const char* downlink_check_name(DownlinkCheck check) {
  return check == DownlinkCheck::kCrc7 ? "crc7" : "none";
}

// CRC-7/UMTS (width 7, poly 0x45 = x^7 + x^6 + x^2 + 1, init 0, not reflected, xorout 0; the
// check value of the nine bytes "123456789" is 0x61). Chosen for its Hamming distance: 4 at the
// frame's 21 payload bits (the most any 7-bit check reaches there), kept up to 56 bits.
constexpr uint8_t kCrc7Poly = 0x45;

/// The definition: shifts the `count` low bits of `bits` (most significant first) into the 7-bit
/// register `crc`. Bit at a time; the reference for crc7_symbol and for the check value.
constexpr uint8_t crc7_bits(uint8_t crc, uint8_t bits, uint8_t count) {
  for (uint8_t i = count; i > 0; --i) {
    const uint8_t in = static_cast<uint8_t>((bits >> (i - 1U)) & 1U);
    const uint8_t feedback = static_cast<uint8_t>(in ^ ((crc >> 6) & 1U));
    crc = static_cast<uint8_t>((crc << 1) & kDataMask);
    if (feedback != 0) crc = static_cast<uint8_t>(crc ^ kCrc7Poly);
  }
  return crc;
}

/// crc7_bits(crc, symbol, 7) for one 7-bit symbol, table-free. The register is as wide as the
/// symbol, so the symbol is added first and the seven shifts are a fixed linear map M of
/// v = crc ^ symbol: M v is the XOR of M's columns M e_i over the bits i set in v. Seven
/// conditional XORs of constants: about 3 times faster than bit at a time on the ATmega2560 and
/// needs no table in flash (measured in docs/telemetry.md).
constexpr uint8_t crc7_symbol(uint8_t crc, uint8_t symbol) {
  // The columns, constants at compile time (a loop over crc7_bits would run on the target).
  constexpr uint8_t m0 = crc7_bits(0x01, 0, 7), m1 = crc7_bits(0x02, 0, 7), m2 = crc7_bits(0x04, 0, 7),
                    m3 = crc7_bits(0x08, 0, 7), m4 = crc7_bits(0x10, 0, 7), m5 = crc7_bits(0x20, 0, 7),
                    m6 = crc7_bits(0x40, 0, 7);
  const uint8_t v = static_cast<uint8_t>(crc ^ symbol);
  uint8_t r = 0;
  if ((v & 0x01U) != 0) r = static_cast<uint8_t>(r ^ m0);
  if ((v & 0x02U) != 0) r = static_cast<uint8_t>(r ^ m1);
  if ((v & 0x04U) != 0) r = static_cast<uint8_t>(r ^ m2);
  if ((v & 0x08U) != 0) r = static_cast<uint8_t>(r ^ m3);
  if ((v & 0x10U) != 0) r = static_cast<uint8_t>(r ^ m4);
  if ((v & 0x20U) != 0) r = static_cast<uint8_t>(r ^ m5);
  if ((v & 0x40U) != 0) r = static_cast<uint8_t>(r ^ m6);
  return r;  // bit 7 of v (not a payload bit) is ignored
}

/// The check byte of a frame: CRC-7/UMTS over its 21 payload bits, the low 7 bits of the header
/// (aaaaadd) and of the two data bytes, in the order sent. MSB clear, like any data byte.
constexpr uint8_t frame_check(uint8_t header, uint8_t data_high, uint8_t data_low) {
  return crc7_symbol(crc7_symbol(crc7_symbol(0, static_cast<uint8_t>(header & kDataMask)),
                                 static_cast<uint8_t>(data_high & kDataMask)),
                     static_cast<uint8_t>(data_low & kDataMask));
}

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

namespace detail {
/// The frame of a value already known to be in its address's format. The 16-bit word is split
/// into its two bytes first, so that every shift is of a byte by 1..7 bits: avr-gcc at -Os makes
/// a loop of any other 16-bit shift (docs/onboard.md), e.g. 14 turns for word >> 14.
inline void write_frame(uint8_t address, int32_t value, DownlinkCheck check, uint8_t* out) {
  // Modular conversion: a negative kSigned16 value becomes its two's-complement bit pattern.
  const uint16_t word = static_cast<uint16_t>(static_cast<uint32_t>(value) & 0xFFFFU);
  const uint8_t high = static_cast<uint8_t>(word >> 8);
  const uint8_t low = static_cast<uint8_t>(word & 0xFFU);
  out[0] = static_cast<uint8_t>(kHeaderFlag | static_cast<uint8_t>(address << 2) | static_cast<uint8_t>(high >> 6));  // dd = d15 d14
  out[1] = static_cast<uint8_t>((static_cast<uint8_t>(high << 1) | static_cast<uint8_t>(low >> 7)) & kDataMask);  // d13..d7
  out[2] = static_cast<uint8_t>(low & kDataMask);                                                                  // d6..d0
  if (check == DownlinkCheck::kCrc7) out[3] = frame_check(out[0], out[1], out[2]);
}
}  // namespace detail

/// Encodes one frame of format `check` into out[0 .. frame_bytes(check) - 1]: the thesis frame,
/// then for kCrc7 its check byte. On any error nothing is written.
inline EncodeStatus encode_frame(uint8_t address, int32_t value, DownlinkCheck check, uint8_t* out) {
  if (!is_known_address(address)) return EncodeStatus::kUnknownAddress;
  if (!value_in_format(address_format(address), value)) return EncodeStatus::kValueOutOfFormat;
  detail::write_frame(address, value, check, out);
  return EncodeStatus::kOk;
}

/// Encodes one frame of the thesis format into out[0..2]. On any error nothing is written.
inline EncodeStatus encode_frame(uint8_t address, int32_t value, uint8_t out[kFrameBytes]) {
  return encode_frame(address, value, DownlinkCheck::kNone, out);
}

/// Encodes one whole pack of format `check`, values[a] for address a, in kDownlinkOrder into
/// out[0 .. pack_bytes(check) - 1]. Every value is checked first: on an error nothing is written
/// and *bad_address (if given) names the address.
inline EncodeStatus encode_pack(const int32_t values[kAddressCount], DownlinkCheck check, uint8_t* out,
                                uint8_t* bad_address = nullptr) {
  for (uint8_t a = 0; a < kAddressCount; ++a) {
    if (!value_in_format(address_format(a), values[a])) {
      if (bad_address != nullptr) *bad_address = a;
      return EncodeStatus::kValueOutOfFormat;
    }
  }
  const uint8_t step = frame_bytes(check);
  for (uint8_t slot = 0; slot < kPackFrames; ++slot) {
    const uint8_t a = kDownlinkOrder[slot];
    detail::write_frame(a, values[a], check, out + slot * step);
  }
  return EncodeStatus::kOk;
}

/// One downlink step of the firmware (8-1: "sent to the PC in pairs of two addresses", one pair
/// in each main-loop iteration that does not run the 381-Hz slot): the frames of pack slots
/// first_slot and first_slot + 1 (first_slot even, < kPackFrames) into out. Returns the bytes
/// written, 2 frame_bytes(check), or 0 when either value is outside its format (nothing written).
inline uint8_t encode_pair(const int32_t values[kAddressCount], uint8_t first_slot, DownlinkCheck check, uint8_t* out) {
  const uint8_t a = kDownlinkOrder[first_slot];
  const uint8_t b = kDownlinkOrder[first_slot + 1];
  if (!value_in_format(address_format(a), values[a]) || !value_in_format(address_format(b), values[b])) return 0;
  const uint8_t step = frame_bytes(check);
  detail::write_frame(a, values[a], check, out);
  detail::write_frame(b, values[b], check, out + step);
  return static_cast<uint8_t>(2U * step);
}

/// The thesis format (8-1): out[0..59].
inline EncodeStatus encode_pack(const int32_t values[kAddressCount], uint8_t out[kPackBytes],
                                uint8_t* bad_address = nullptr) {
  return encode_pack(values, DownlinkCheck::kNone, out, bad_address);
}

}  // namespace telemetry
}  // namespace quadnav
