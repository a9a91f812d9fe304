#pragma once
// Hand-built ULog logs shared by the import tests and the fuzzer's seed corpus
// (fuzz/corpus/fuzz_ulog/, checked against these bytes by UlogFuzzCorpus.*), and one written by
// the export (written_seed).

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include <unistd.h>

#include "quadnav/ulog/px4_export.hpp"
#include "ulog_bytes.hpp"

namespace quadnav::testing {

inline constexpr std::int32_t kNoRelative = std::numeric_limits<std::int32_t>::max();  // PX4's RELATIVE_TIMESTAMP_INVALID

inline std::string combined(std::uint64_t t, float gyro_x, std::int32_t acc_rel, float acc_z, std::int32_t mag_rel,
                            float mag_x) {
  using B = UlogBytes;
  return B::le(t) + B::le(gyro_x) + B::le(0.0f) + B::le(0.0f) + B::le(acc_rel) + B::le(0.0f) + B::le(0.0f) + B::le(acc_z) +
         B::le(mag_rel) + B::le(mag_x) + B::le(0.0f) + B::le(0.5f);
}
inline std::string distance(std::uint64_t t, float range, std::uint8_t orientation) {
  using B = UlogBytes;
  return B::le(t) + B::le(0.1f) + B::le(4.0f) + B::le(range) + B::le(std::uint8_t{0}) + B::le(orientation);
}
inline std::string attitude(std::uint64_t t, float w, float z) {
  return UlogBytes::le(t) + UlogBytes::le(w) + UlogBytes::le(0.0f) + UlogBytes::le(0.0f) + UlogBytes::le(z);
}
inline std::string position(std::uint64_t t, float x, bool xy_valid, bool v_valid) {
  using B = UlogBytes;
  return B::le(t) + B::le(x) + B::le(2.0f) + B::le(-1.0f) + B::le(0.1f) + B::le(0.2f) + B::le(0.3f) +
         std::string(1, xy_valid ? '\1' : '\0') + std::string(1, '\1') + std::string(1, v_valid ? '\1' : '\0') +
         std::string(1, '\1');
}

// A small PX4 log of every topic the import reads.
inline UlogBytes px4_like() {
  UlogBytes b;
  b.info("char[3] sys_name", "PX4");
  b.info("char[8] ver_hw", "TEST_BRD");
  b.info("char[7] ver_sw", "abc1234");
  b.format("sensor_combined:uint64_t timestamp;float[3] gyro_rad;int32_t accelerometer_timestamp_relative;"
           "float[3] accelerometer_m_s2;int32_t magnetometer_timestamp_relative;float[3] magnetometer_ga;");
  b.format("distance_sensor:uint64_t timestamp;float min_distance;float max_distance;float current_distance;uint8_t type;"
           "uint8_t orientation;uint8_t[2] _padding0;");
  b.format("vehicle_attitude:uint64_t timestamp;float[4] q;");
  b.format("vehicle_local_position:uint64_t timestamp;float x;float y;float z;float vx;float vy;float vz;bool xy_valid;"
           "bool z_valid;bool v_xy_valid;bool v_z_valid;");
  b.format("cpuload:uint64_t timestamp;float load;");
  b.add(0, 0, "sensor_combined");
  b.add(0, 1, "distance_sensor");  // forward-facing
  b.add(1, 2, "distance_sensor");  // downward
  b.add(0, 3, "vehicle_attitude");
  b.add(0, 4, "vehicle_local_position");
  b.add(0, 5, "cpuload");
  const float nan = std::numeric_limits<float>::quiet_NaN();
  b.data(0, combined(10000, 0.01f, 0, -9.8f, -500, 0.2f));     // mag at 9500
  b.data(0, combined(14000, 0.02f, 100, -9.7f, -4500, 0.2f));  // acc at 14100; the same mag reading again
  b.data(0, combined(18000, 0.03f, kNoRelative, -9.6f, -1000, 0.3f));  // acc time invalid; mag at 17000
  b.data(0, combined(17000, 0.04f, 0, -9.5f, 0, 0.4f));  // back in time for the gyro; acc at 17000; mag repeated
  b.data(0, combined(22000, nan, 0, -9.4f, 0, 0.5f));    // gyro NaN
  b.data(1, distance(12000, 1.0f, 0));   // forward: not Z1
  b.data(2, distance(12500, 1.5f, 25));  // Z1
  b.data(2, distance(16500, 9.0f, 25));  // beyond max_distance 4
  b.data(2, distance(20500, 2.0f, 25));
  b.data(3, attitude(11000, 1.0f, 0.0f));
  b.data(3, attitude(15000, 0.5f, 0.1f));  // not a unit quaternion
  b.data(3, attitude(19000, std::cos(0.25f), std::sin(0.25f)));  // yaw 0.5 rad
  b.data(4, position(12000, 1.0f, true, false));
  b.data(4, position(16000, 1.5f, false, true));
  b.data(5, UlogBytes::le(std::uint64_t{13000}) + UlogBytes::le(0.3f));
  b.dropout(20);
  return b;
}


// Every message type once or more: flag bits, nested formats with arrays, char[] and padding, info
// and multi-info (continued), parameters and default parameters, two instances of a topic, data,
// plain and tagged strings, sync, dropout, remove, and a message type the reader does not know.
inline UlogBytes every_message() {
  UlogBytes b;
  b.flag_bits(0x01, 0x00);
  b.info("char[3] sys_name", "PX4");
  b.info("uint32_t ver_sw_release", UlogBytes::le(std::uint32_t{0x010402ff}));
  b.multi_info(false, "char[4] perf", "ab");
  b.multi_info(true, "char[4] perf", "cd");
  b.parameter("int32_t SYS_AUTOSTART", UlogBytes::le(std::int32_t{4001}));
  b.parameter("float MC_ROLL_P", UlogBytes::le(6.5f));
  b.default_parameter(0x03, "float MC_ROLL_P", UlogBytes::le(6.0f));
  b.format("vec:float x;double y;int8_t z;");
  b.format("outer:uint64_t timestamp;vec[2] v;uint8_t[3] _padding0;char[4] name;int16_t k;bool on;uint8_t[5] _padding1;");
  b.add(0, 0, "outer");
  b.add(1, 1, "outer");
  std::string d = UlogBytes::le(std::uint64_t{5000}) + UlogBytes::le(1.25f) + UlogBytes::le(-2.5) + std::string(1, '\x07') +
                  UlogBytes::le(3.5f) + UlogBytes::le(4.0) + std::string(1, '\x08') + std::string(3, '\0') + std::string("ab\0\0", 4) +
                  UlogBytes::le(std::int16_t{-300}) + std::string(1, '\1');
  b.data(0, d);
  b.data(1, d);
  b.logging('6', 5100, "[logger] started");
  b.tagged('3', 7, 5200, "camera: no trigger");
  b.sync();
  b.dropout(40);
  b.parameter("float MC_ROLL_P", UlogBytes::le(7.5f));
  b.message('Z', "future");
  b.remove(1);
  b.data(0, d);
  return b;
}

// A log as a crash leaves it: the last data message cut, data appended at the file's length then.
inline std::string appended_after_cut() {
  UlogBytes b;
  b.flag_bits(0, 0x01);
  b.format("sample:uint64_t timestamp;float x;");
  b.add(0, 0, "sample");
  b.data(0, UlogBytes::le(std::uint64_t{2000}) + UlogBytes::le(1.0f));
  std::string bytes = b.str();
  UlogBytes cut;
  cut.data(0, UlogBytes::le(std::uint64_t{3000}) + UlogBytes::le(2.0f));
  bytes += cut.str().substr(16, 7);
  const std::uint64_t at = bytes.size();
  UlogBytes appended;
  appended.data(0, UlogBytes::le(std::uint64_t{4000}) + UlogBytes::le(3.0f));
  appended.logging('2', 4100, "hardfault");
  bytes += appended.str().substr(16);
  bytes.replace(16 + 3 + 16, 8, UlogBytes::le(at));  // appended_offsets[0]
  return bytes;
}

// Narrow timestamps (uint16_t us, uint8_t ms) over their wrap-arounds.
inline UlogBytes narrow_times() {
  UlogBytes b;
  b.format("n:uint16_t timestamp;float v;");
  b.format("m:uint8_t timestamp;");
  b.add(0, 0, "n");
  b.add(0, 1, "m");
  for (const int t : {65000, 65500, 100}) b.data(0, UlogBytes::le(static_cast<std::uint16_t>(t)) + UlogBytes::le(1.0f));
  for (const int t : {250, 5}) b.data(1, UlogBytes::le(static_cast<std::uint8_t>(t)));
  return b;
}

/// The seed corpus of fuzz_ulog: (file name, bytes).
// A small run (three IMU rows with magnetometer in uT, two IR rangers, three estimate rows) as
// ulog::export_px4 writes it: the topics and info of `quadnav export --ulog`, the same bytes
// every time (the file names do not enter the log).
inline std::string written_seed() {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("quadnav_written_seed_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  std::ofstream(dir / "sensors.csv") << "t_s,gyro_x_rad_s,gyro_y_rad_s,gyro_z_rad_s,acc_x_m_s2,acc_y_m_s2,acc_z_m_s2,"
                                        "mag_x_uT,mag_y_uT,mag_z_uT,ir_x1_m,ir_z1_m\n"
                                        "0,0.01,-0.02,0.03,0.1,0.2,-9.8,20,1,45,2.5,\n"
                                        "0.01,0.011,-0.021,0.031,0.11,0.21,-9.81,,,,,1.2\n"
                                        "0.02,0.012,-0.022,0.032,0.12,0.22,-9.82,21,2,44,2.4,1.1\n";
  std::ofstream(dir / "estimate.csv") << "t_s,x_m,y_m,z_m,phi_rad,theta_rad,psi_rad,sigma_x_m,position_valid\n"
                                         "0.005,1,2,-1,0.01,0.02,0.3,0.1,1\n"
                                         "0.015,1.1,2.1,-1.1,0.011,0.021,0.31,0.09,1\n"
                                         "0.025,1.2,2.2,-1.2,0.012,0.022,0.32,0.08,0\n";
  ulog::ExportSources src;
  src.sensors = (dir / "sensors.csv").string();
  src.estimate = (dir / "estimate.csv").string();
  src.software = "0.1.0";
  src.description = "written_seed";
  const std::string bytes = ulog::export_px4(src).bytes;
  fs::remove_all(dir);
  return bytes;
}

inline std::vector<std::pair<std::string, std::string>> fuzz_seeds() {
  const std::string px4 = px4_like().str();
  return {{"px4_like.ulg", px4},
          {"written_by_export.ulg", written_seed()},
          {"px4_like_cut.ulg", px4.substr(0, px4.size() - 5)},
          {"every_message.ulg", every_message().str()},
          {"appended_after_cut.ulg", appended_after_cut()},
          {"narrow_times.ulg", narrow_times().str()},
          {"header_only.ulg", UlogBytes(1, 0).str()}};
}

}  // namespace quadnav::testing
