#pragma once
// The table 8-2 address map as data, for the decoder, the raw.csv writer and the calibration
// stage. Column names are the lower-case sensor name and axis as they appear in sensors.csv
// without the unit suffix (raw `gyro_x` in counts -> `gyro_x_rad_s` after calibration); see
// docs/telemetry.md.

#include <array>
#include <cstdint>
#include <optional>
#include <string_view>

#include "quadnav/telemetry/downlink_encoder.hpp"

namespace quadnav::telemetry {

struct AddressInfo {
  std::uint8_t address;
  std::string_view name;         // raw.csv column
  DataFormat format;             // table 8-2
  std::string_view unit;         // what one step of the value is
  std::string_view description;  // table 8-2 wording
};

inline constexpr std::array<AddressInfo, kAddressCount> kAddressMap{{
    {kAccX, "acc_x", DataFormat::kUnsigned10, "adc_count", "ADXL330 acceleration X-axis"},
    {kAccY, "acc_y", DataFormat::kUnsigned10, "adc_count", "ADXL330 acceleration Y-axis"},
    {kAccZ, "acc_z", DataFormat::kUnsigned10, "adc_count", "ADXL330 acceleration Z-axis"},
    {kMagX, "mag_x", DataFormat::kSigned16, "micromag_count", "MicroMag X-axis"},
    {kMagY, "mag_y", DataFormat::kSigned16, "micromag_count", "MicroMag Y-axis"},
    {kMagZ, "mag_z", DataFormat::kSigned16, "micromag_count", "MicroMag Z-axis"},
    {kIrX1, "ir_x1", DataFormat::kUnsigned10, "adc_count", "Infrared measurement X-axis 1"},
    {kIrX2, "ir_x2", DataFormat::kUnsigned10, "adc_count", "Infrared measurement X-axis 2"},
    {kIrY1, "ir_y1", DataFormat::kUnsigned10, "adc_count", "Infrared measurement Y-axis 1"},
    {kIrY2, "ir_y2", DataFormat::kUnsigned10, "adc_count", "Infrared measurement Y-axis 2"},
    {kIrZ1, "ir_z1", DataFormat::kUnsigned10, "adc_count", "Infrared measurement Z-axis 1"},
    {kIrZ2, "ir_z2", DataFormat::kUnsigned10, "adc_count", "Infrared measurement Z-axis 2"},
    {kGyroX, "gyro_x", DataFormat::kUnsigned10, "adc_count", "IDG300 gyroscope X-axis"},
    {kGyroY, "gyro_y", DataFormat::kUnsigned10, "adc_count", "IDG300 gyroscope Y-axis"},
    {kGyroZ, "gyro_z", DataFormat::kUnsigned10, "adc_count", "ADXRS300 gyroscope Z-axis"},
    {kBattery, "battery", DataFormat::kUnsigned10, "adc_count", "Battery level"},
    {kRcThrottle, "rc_throttle", DataFormat::kUnsigned16, "rc_tick", "Remote controller - Throttle"},
    {kRcRoll, "rc_roll", DataFormat::kUnsigned16, "rc_tick", "Remote controller - Roll"},
    {kRcPitch, "rc_pitch", DataFormat::kUnsigned16, "rc_tick", "Remote controller - Pitch"},
    {kRcYaw, "rc_yaw", DataFormat::kUnsigned16, "rc_tick", "Remote controller - Yaw"},
}};

namespace detail {
constexpr bool address_map_is_consistent() {
  for (std::uint8_t a = 0; a < kAddressCount; ++a) {
    if (kAddressMap[a].address != a) return false;
    if (kAddressMap[a].format != address_format(a)) return false;
    if (kAddressMap[a].name.empty()) return false;
    for (std::uint8_t b = 0; b < a; ++b) {
      if (kAddressMap[a].name == kAddressMap[b].name) return false;
    }
  }
  return true;
}
}  // namespace detail
static_assert(detail::address_map_is_consistent(),
              "kAddressMap must list addresses 0..19 in order, with unique names and the encoder's formats");

/// The entry of a known address (precondition: address < kAddressCount).
constexpr const AddressInfo& address_info(std::uint8_t address) { return kAddressMap[address]; }

/// The address whose column name is `name`, if any.
constexpr std::optional<std::uint8_t> address_from_name(std::string_view name) {
  for (const AddressInfo& info : kAddressMap) {
    if (info.name == name) return info.address;
  }
  return std::nullopt;
}

/// Short name of a format: "u10", "s16", "u16".
constexpr std::string_view format_name(DataFormat format) {
  switch (format) {
    case DataFormat::kUnsigned10: return "u10";
    case DataFormat::kSigned16: return "s16";
    case DataFormat::kUnsigned16: return "u16";
  }
  return "?";
}

}  // namespace quadnav::telemetry
