// CalibrationConfig: the App. C defaults, the template configs/calibration.yaml, and bad YAML
// -> io::InputError naming the file, the key and the line.

#include <gtest/gtest.h>

#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "quadnav/calibration/calibration_config.hpp"
#include "quadnav/io/error.hpp"

namespace quadnav::calibration {
namespace {

const std::string kTemplate = std::string(QUADNAV_SOURCE_DIR) + "/configs/calibration.yaml";

std::string read_template() {
  std::ifstream f(kTemplate);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

struct Failure {
  std::string file;
  std::size_t line{0};
  std::string key;
  std::string what;
};

Failure load_error(const std::string& text, bool strict = false) {
  try {
    (void)load_calibration_config_string(text, "calib.yaml", strict);
  } catch (const io::InputError& e) {
    return {e.file(), e.line(), e.key(), e.what()};
  }
  ADD_FAILURE() << "no InputError for:\n" << text;
  return {};
}

TEST(CalibrationConfig, DefaultsAreTheAppendixCValues) {
  const CalibrationConfig c;
  EXPECT_DOUBLE_EQ(c.gyro.scale_rad_s_per_count[0], 720.0 * std::numbers::pi / (457.0 * 180.0));
  EXPECT_DOUBLE_EQ(c.gyro.scale_rad_s_per_count[1], 720.0 * std::numbers::pi / (437.0 * 180.0));
  EXPECT_DOUBLE_EQ(c.gyro.scale_rad_s_per_count[2], 720.0 * std::numbers::pi / (696.0 * 180.0));
  for (double s : c.accelerometer.scale_m_s2_per_count) EXPECT_DOUBLE_EQ(s, 9.8065 / 100.0);
  EXPECT_EQ(c.magnetometer.throttle_poly_counts[0], (std::array<double, 3>{-62.58, -3.63, -2.90}));
  EXPECT_EQ(c.magnetometer.throttle_poly_counts[1], (std::array<double, 3>{12.09, 21.90, 1.52}));
  EXPECT_EQ(c.magnetometer.throttle_poly_counts[2], (std::array<double, 3>{-125.71, -3.07, -3.30}));
  EXPECT_EQ(c.ir.types[0].curve, (IrCurve{207.62, -0.0382}));
  EXPECT_EQ(c.ir.types[1].curve, (IrCurve{905.65, -0.015}));
  EXPECT_EQ(c.ir.offset_x_m, 0.04);
  EXPECT_EQ(c.ir.offset_y_m, 0.04);
  EXPECT_EQ(c.ir.offset_z_m, 0.01);
  EXPECT_EQ(c.room.x_room_m, 4.05);
  EXPECT_EQ(c.room.y_room_m, 3.82);
  EXPECT_EQ(c.room.z_room_m, 2.56);
  EXPECT_DOUBLE_EQ(math::rad_to_deg(c.room.psi_room_rad), 87.0);
  // 7-3-6: five GP2Y0A700K0F and one GP2Y0A02YK.
  int near = 0;
  for (IrType t : c.ir.channel_type) near += t == IrType::kGp2y0a02yk ? 1 : 0;
  EXPECT_EQ(near, 1);
  EXPECT_NO_THROW(validate(c));
}

TEST(CalibrationConfig, TemplateHoldsEveryKeyWithTheDefaults) {
  const CalibrationConfig c = load_calibration_config_file(kTemplate, /*require_every_key=*/true);
  EXPECT_TRUE(c == CalibrationConfig{});
}

TEST(CalibrationConfig, EveryTemplateKeyIsReadAndRequiredInStrictMode) {
  // Delete each leaf line of the template in turn: the strict loader must name that key.
  const std::string text = read_template();
  std::vector<std::string> lines;
  {
    std::istringstream in(text);
    for (std::string l; std::getline(in, l);) lines.push_back(l);
  }
  const std::regex leaf(R"(^(\s*)([a-z0-9_]+):\s*[^\s#].*$)");
  const std::regex section(R"(^(\s*)([a-z0-9_]+):\s*(#.*)?$)");
  std::vector<std::pair<std::size_t, std::string>> parents;  // (indent, name) of open sections
  int checked = 0;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    std::smatch m;
    if (std::regex_match(lines[i], m, section)) {
      const std::size_t indent = m[1].length();
      while (!parents.empty() && parents.back().first >= indent) parents.pop_back();
      parents.emplace_back(indent, m[2]);
      continue;
    }
    if (!std::regex_match(lines[i], m, leaf)) continue;
    const std::size_t indent = m[1].length();
    while (!parents.empty() && parents.back().first >= indent) parents.pop_back();
    std::string parent;
    for (const auto& p : parents) parent += (parent.empty() ? "" : ".") + p.second;
    std::string without;
    for (std::size_t j = 0; j < lines.size(); ++j) {
      if (j != i) without += lines[j] + "\n";
    }
    const Failure f = load_error(without, true);
    const std::string key = parent + "." + std::string(m[2]);
    // The key itself, or its section when that was its only key (the section is then empty).
    EXPECT_TRUE(f.key == key || f.key == parent)
        << "deleting line " << i + 1 << " ('" << lines[i] << "') gave key '" << f.key << "': " << f.what;
    EXPECT_NE(f.what.find("missing"), std::string::npos) << f.what;
    ++checked;
  }
  EXPECT_GE(checked, 50);
}

TEST(CalibrationConfig, PartialFileKeepsTheOtherDefaults) {
  const CalibrationConfig c =
      load_calibration_config_string("room:\n  psi_room_deg: 90\nstatic_segment:\n  roll_deg: 10\n", "p.yaml");
  EXPECT_DOUBLE_EQ(c.room.psi_room_rad, std::numbers::pi / 2.0);
  EXPECT_DOUBLE_EQ(c.static_segment.roll_rad, math::deg_to_rad(10.0));
  CalibrationConfig want;
  want.room.psi_room_rad = c.room.psi_room_rad;
  want.static_segment.roll_rad = c.static_segment.roll_rad;
  EXPECT_TRUE(c == want);
  EXPECT_TRUE(load_calibration_config_string("", "empty.yaml") == CalibrationConfig{});
}

TEST(CalibrationConfig, UnknownKeyNamesFileKeyAndLine) {
  const Failure f = load_error("gyro:\n  zero_counts: [512, 512, 512]\n  zero_count: [1, 2, 3]\n");
  EXPECT_EQ(f.file, "calib.yaml");
  EXPECT_EQ(f.key, "gyro.zero_count");
  EXPECT_EQ(f.line, 3U);
  const Failure top = load_error("\n\nmagnetometr:\n  throttle_correction: true\n");
  EXPECT_EQ(top.key, "magnetometr");
  EXPECT_EQ(top.line, 3U);
}

TEST(CalibrationConfig, WrongTypeNamesFileKeyAndLine) {
  Failure f = load_error("accelerometer:\n  gravity_m_s2: fast\n");
  EXPECT_EQ(f.key, "accelerometer.gravity_m_s2");
  EXPECT_EQ(f.line, 2U);
  f = load_error("gyro:\n  zero_counts: 512\n");
  EXPECT_EQ(f.key, "gyro.zero_counts");
  EXPECT_EQ(f.line, 2U);
  f = load_error("ir:\n  downward_pair: maybe\n");
  EXPECT_EQ(f.key, "ir.downward_pair");
  f = load_error("ir:\n  gp2y0a700k0f:\n    max_window: 2.5\n");
  EXPECT_EQ(f.key, "ir.gp2y0a700k0f.max_window");
  f = load_error("ir:\n  gp2y0a700k0f:\n    median_window: 0\n");
  EXPECT_EQ(f.key, "ir.gp2y0a700k0f.median_window");
  f = load_error("ir:\n  types:\n    z1: sharp\n");
  EXPECT_EQ(f.key, "ir.types.z1");
  EXPECT_EQ(f.line, 3U);
  f = load_error("ir: 5\n");
  EXPECT_EQ(f.key, "ir");
  f = load_error("static_segment:\n  mode: sometimes\n");
  EXPECT_EQ(f.key, "static_segment.mode");
}

TEST(CalibrationConfig, NonFiniteAndOutOfRangeValuesAreErrors) {
  Failure f = load_error("room:\n  x_room_m: .nan\n");
  EXPECT_EQ(f.key, "room.x_room_m");
  EXPECT_EQ(f.line, 2U);
  f = load_error("room:\n  y_room_m: .inf\n");
  EXPECT_EQ(f.key, "room.y_room_m");
  f = load_error("gyro:\n  zero_counts: [512, 2000, 512]\n");
  EXPECT_EQ(f.key, "gyro.zero_counts[1]");
  f = load_error("gyro:\n  scale_rad_s_per_count: [0.0275, 0.0, 0.018]\n");
  EXPECT_EQ(f.key, "gyro.scale_rad_s_per_count");
  f = load_error("room:\n  z_room_m: -2.56\n");
  EXPECT_EQ(f.key, "room.z_room_m");
  f = load_error("ir:\n  gp2y0a02yk:\n    a_count_m: 0\n");
  EXPECT_EQ(f.key, "ir.gp2y0a02yk.a_count_m");
  EXPECT_EQ(f.line, 3U);
  f = load_error("ir:\n  gp2y0a02yk:\n    min_range_m: 2.0\n");  // above its max_range_m
  EXPECT_EQ(f.key, "ir.gp2y0a02yk");
  // .inf is allowed where it means "no limit".
  EXPECT_NO_THROW((void)load_calibration_config_string("static_segment:\n  max_duration_s: .inf\n", "ok.yaml"));
}

TEST(CalibrationConfig, MissingRequiredAndCrossKeyErrors) {
  Failure f = load_error("static_segment:\n  mode: range\n  t_start_s: 3.0\n");
  EXPECT_EQ(f.key, "static_segment.t_end_s");
  EXPECT_EQ(f.line, 2U);  // the line of the static_segment map
  f = load_error("static_segment:\n  mode: range\n  t_start_s: 3.0\n  t_end_s: 2.0\n");
  EXPECT_EQ(f.key, "static_segment.t_end_s");
  EXPECT_EQ(f.line, 4U);
  f = load_error("ir:\n  downward_pair: true\n  types:\n    z2: gp2y0a700k0f\n");
  EXPECT_EQ(f.key, "ir.downward_pair");
  EXPECT_EQ(f.line, 2U);
  f = load_error("gyro: [1, 2\n");
  EXPECT_EQ(f.file, "calib.yaml");
  EXPECT_GE(f.line, 1U);
  EXPECT_THROW((void)load_calibration_config_file("/nonexistent/calib.yaml"), io::InputError);
}

}  // namespace
}  // namespace quadnav::calibration
