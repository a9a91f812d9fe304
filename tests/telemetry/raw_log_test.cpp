// decode_file, raw.csv and the JSON error summary.

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "quadnav/io/text.hpp"
#include "quadnav/telemetry/address_map.hpp"
#include "quadnav/telemetry/raw_log.hpp"
#include "stream_helpers.hpp"

namespace quadnav::telemetry {
namespace {

namespace fs = std::filesystem;

fs::path temp_dir(const std::string& name) {
  const fs::path p = fs::path(::testing::TempDir()) / ("quadnav_telemetry_" + name);
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

using io::split;

TEST(TelemetryRawLog, DecodeFileEqualsDecodeBytes) {
  test::Stream s = test::make_stream(2000, 21);  // > one 64 KiB read chunk
  s.bytes[12345] ^= 0x80;
  s.bytes[70000] = 0xFF;
  const fs::path dir = temp_dir("decode_file");
  {
    std::ofstream f(dir / "raw.bin", std::ios::binary);
    f.write(reinterpret_cast<const char*>(s.bytes.data()), static_cast<std::streamsize>(s.bytes.size()));
  }
  const DecodedLog a = decode_file((dir / "raw.bin").string());
  const DecodedLog b = decode_bytes(s.bytes);
  EXPECT_EQ(a.records, b.records);
  EXPECT_EQ(a.stats.decoder, b.stats.decoder);
  EXPECT_EQ(a.stats.packs, b.stats.packs);
  EXPECT_EQ(a.stats.decoder.bytes, s.bytes.size());
  EXPECT_EQ(a.records.size(), 2000u);
}

TEST(TelemetryRawLog, MissingFileIsAFileErrorNamingThePath) {
  const std::string path = (temp_dir("missing") / "nope.bin").string();
  try {
    decode_file(path);
    FAIL() << "no exception";
  } catch (const FileError& e) {
    EXPECT_EQ(e.path(), path);
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos);
  }
  EXPECT_THROW(decode_file(temp_dir("a_directory").string()), FileError);
}

TEST(TelemetryRawLog, AStreamLongerThanTheLimitIsAFileError) {
  // /dev/zero never ends (and holds no frame): decode once read it until memory ran out.
  try {
    decode_file("/dev/zero", PackConfig{}, 1 << 20);
    FAIL() << "no exception";
  } catch (const FileError& e) {
    EXPECT_EQ(e.path(), "/dev/zero");
    EXPECT_NE(std::string(e.what()).find("more than 1 MiB, the limit for a raw byte stream"), std::string::npos) << e.what();
  }
}

TEST(TelemetryRawLog, EmptyFileGivesNoRecords) {
  const fs::path dir = temp_dir("empty");
  { std::ofstream f(dir / "raw.bin"); }
  const DecodedLog log = decode_file((dir / "raw.bin").string());
  EXPECT_TRUE(log.records.empty());
  EXPECT_EQ(log.stats.decoder.bytes, 0u);
  std::ostringstream csv;
  write_raw_csv(csv, log.records);
  EXPECT_EQ(csv.str(), "t_s,acc_x,acc_y,acc_z,mag_x,mag_y,mag_z,ir_x1,ir_x2,ir_y1,ir_y2,ir_z1,ir_z2,gyro_x,gyro_y,"
                       "gyro_z,battery,rc_throttle,rc_roll,rc_pitch,rc_yaw\n");
}

TEST(TelemetryRawLog, CsvHasOneRowPerRecordAndEmptyCellsWhereAbsent) {
  test::Stream s = test::make_stream(4, 22);
  s.packs[1][kMagX] = -12345;
  s.packs[1][kRcYaw] = 65535;
  ASSERT_EQ(encode_pack(s.packs[1].data(), s.bytes.data() + kPackBytes), EncodeStatus::kOk);
  s.bytes[2 * kPackBytes + kGyroY * kFrameBytes] = 0x00;  // pack 2 loses gyro_y
  const DecodedLog log = decode_bytes(s.bytes);
  std::ostringstream out;
  write_raw_csv(out, log.records);
  const std::vector<std::string> lines = split(out.str(), '\n');
  ASSERT_EQ(lines.size(), 6u);  // header, 4 rows, "" after the final newline
  EXPECT_EQ(lines.back(), "");
  const std::vector<std::string> header = split(lines[0], ',');
  EXPECT_EQ(header, raw_csv_columns());
  ASSERT_EQ(header.size(), 21u);
  EXPECT_EQ(header[0], "t_s");
  for (std::uint8_t a = 0; a < kAddressCount; ++a) EXPECT_EQ(header[1 + a], address_info(a).name);
  for (std::size_t k = 0; k < 4; ++k) {
    const std::vector<std::string> cells = split(lines[1 + k], ',');
    ASSERT_EQ(cells.size(), 21u);
    for (std::uint8_t a = 0; a < kAddressCount; ++a) {
      if (k == 2 && a == kGyroY) {
        EXPECT_EQ(cells[1 + a], "");
      } else {
        EXPECT_EQ(cells[1 + a], std::to_string(s.packs[k][a]));
      }
    }
  }
  EXPECT_EQ(split(lines[1], ',')[0], "0.000000");
  EXPECT_EQ(split(lines[2], ',')[0], "0.009920");
  EXPECT_EQ(split(lines[3], ',')[0], "0.019840");
  EXPECT_EQ(split(lines[2], ',')[1 + kMagX], "-12345");
  EXPECT_EQ(split(lines[2], ',')[1 + kRcYaw], "65535");
}

TEST(TelemetryRawLog, TimeColumnStaysExactOverALongLog) {
  PackAssembler timing;
  // One hour of packs: the printed t_s is round(k * 1e6 / 100.8065) microseconds.
  const std::uint64_t k = 362903;
  PackRecord r;
  r.pack_index = k;
  r.time_us = timing.pack_time_us(k);
  std::ostringstream out;
  write_raw_csv(out, {r});
  const std::string row = split(out.str(), '\n')[1];
  const double t = std::stod(split(row, ',')[0]);
  EXPECT_NEAR(t, static_cast<double>(k) / 100.8065, 0.5e-6);
  EXPECT_EQ(split(row, ',')[0], "3599.996032");
}

TEST(TelemetryRawLog, JsonSummaryCarriesEveryCounter) {
  test::Stream s = test::make_stream(10, 23);
  for (std::size_t i = 0; i < kPackBytes; ++i) s.bytes[4 * kPackBytes + i] = 0x11;  // pack 4 lost
  s.bytes[7 * kPackBytes + kIrZ1 * kFrameBytes] = 0x80 | (25 << 2);                 // unknown address
  s.bytes[8 * kPackBytes + kAccX * kFrameBytes + 1] = 0x40;                          // acc_x > 1023
  s.bytes.push_back(0x94);                                                           // truncated at end
  const DecodedLog log = decode_bytes(s.bytes);
  std::ostringstream out;
  write_error_summary_json(out, log.stats, PackConfig{});
  const std::string j = out.str();
  for (const char* needle :
       {"\"bytes\": 601", "\"frames_ok\": 178", "\"bytes_accounted\": true", "\"bad_header_bytes\": 60",
        "\"truncated_frames\": 1", "\"truncated_bytes\": 1", "\"unknown_address\": 1", "\"value_out_of_format\": 1",
        "\"downlink_rate_hz\": 100.8065", "\"use_byte_positions\": true", "\"records\": 9", "\"complete\": 7",
        "\"partial\": 2", "\"lost\": 1", "\"frames_accepted\": 178", "\"frames_out_of_place\": 0",
        "\"realignments\": 0", "\"first_t_s\": 0.000000", "\"last_t_s\": 0.089280", "\"ir_z1\": 1", "\"acc_x\": 1",
        "\"gyro_x\": 0"}) {
    EXPECT_NE(j.find(needle), std::string::npos) << needle << "\n" << j;
  }
  // Structure: balanced braces, one key per line, every address listed once.
  int depth = 0, min_depth = 0;
  for (const char c : j) {
    depth += c == '{' ? 1 : c == '}' ? -1 : 0;
    min_depth = std::min(min_depth, depth);
  }
  EXPECT_EQ(depth, 0);
  EXPECT_EQ(min_depth, 0);
  EXPECT_EQ(j.front(), '{');
  for (const AddressInfo& info : kAddressMap) {
    std::string key = "\"";  // built by appending: GCC 12 -O3 warns falsely (-Wrestrict) on "x" + string
    key += info.name;
    key += "\": ";
    EXPECT_EQ(j.find(key), j.rfind(key)) << info.name;
  }
  EXPECT_EQ(j.find(",\n}"), std::string::npos);  // no trailing commas
  EXPECT_EQ(j.find(",\n  }"), std::string::npos);
}

}  // namespace
}  // namespace quadnav::telemetry
