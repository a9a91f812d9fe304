// The initial position from the ranges (initialisation.hpp, position_from_ranges): each range
// measures the wall its ray meets, whatever the heading.

#include "quadnav/estimation/initialisation.hpp"

#include <array>
#include <cmath>
#include <numbers>
#include <optional>

#include <gtest/gtest.h>

#include "quadnav/math/room.hpp"
#include "quadnav/math/rotation.hpp"

namespace quadnav::estimation {
namespace {

using Ranges = std::array<std::optional<double>, math::kIrSensorCount>;

// The exact ranges of the six sensors at a pose: the distance to the first wall along each ray.
Ranges exact_ranges(const math::Room& room, const Eigen::Vector3d& p, const Eigen::Vector3d& euler,
                    const std::array<Eigen::Vector3d, math::kIrSensorCount>& offsets) {
  const Eigen::Matrix3d R = math::dcm_from_euler(euler(0), euler(1), euler(2));
  Ranges r;
  for (int s = 0; s < math::kIrSensorCount; ++s) {
    const auto sensor = static_cast<math::IrSensor>(s);
    const Eigen::Vector3d origin = math::ir_origin_ned(p, R, offsets[static_cast<std::size_t>(s)]);
    r[static_cast<std::size_t>(s)] = math::first_hit(room, origin, Eigen::Vector3d(R * math::ir_axis_body<double>(sensor))).distance_m;
  }
  return r;
}

std::array<Eigen::Vector3d, math::kIrSensorCount> default_offsets() {
  std::array<Eigen::Vector3d, math::kIrSensorCount> o;
  for (int s = 0; s < math::kIrSensorCount; ++s) o[static_cast<std::size_t>(s)] = math::ir_default_offset_body_m(static_cast<math::IrSensor>(s));
  return o;
}

TEST(PositionFromRanges, RecoversThePositionAtAnyHeadingNearTheAxes) {
  // A semi-real BROAD log starts at a heading of 90 deg: X1 then looks at the far y wall. With
  // each sensor assumed on its own wall (the thesis's level, aligned start) x came out at the wall.
  const math::Room room{5.0, 5.0, 3.0};
  const auto offsets = default_offsets();
  const Eigen::Vector3d p(2.2, 2.9, -1.1);
  for (const double psi_deg : {0.0, 20.0, 90.0, -90.0, 180.0, 160.0, -105.0}) {
    const Eigen::Vector3d euler(0.05, -0.08, psi_deg * std::numbers::pi / 180.0);
    std::array<int, 3> counts{};
    const Eigen::Vector3d got = position_from_ranges(room, euler, exact_ranges(room, p, euler, offsets), offsets, counts);
    EXPECT_NEAR((got - p).norm(), 0.0, 1e-9) << "psi " << psi_deg << " deg: " << got.transpose();
    EXPECT_EQ(counts, (std::array<int, 3>{2, 2, 2})) << "psi " << psi_deg << " deg";
  }
}

TEST(PositionFromRanges, ARayFarOffEveryAxisIsNotUsed) {
  // At a heading of 45 deg the four horizontal rays run between two walls: which one they meet
  // depends on the position, so they give no coordinate (the room's centre), the vertical ones do.
  const math::Room room{5.0, 5.0, 3.0};
  const auto offsets = default_offsets();
  const Eigen::Vector3d p(2.2, 2.9, -1.1);
  const Eigen::Vector3d euler(0.0, 0.0, std::numbers::pi / 4.0);
  std::array<int, 3> counts{};
  const Eigen::Vector3d got = position_from_ranges(room, euler, exact_ranges(room, p, euler, offsets), offsets, counts);
  EXPECT_EQ(counts, (std::array<int, 3>{0, 0, 2}));
  EXPECT_DOUBLE_EQ(got(0), 2.5);
  EXPECT_DOUBLE_EQ(got(1), 2.5);
  EXPECT_NEAR(got(2), p(2), 1e-9);
}

}  // namespace
}  // namespace quadnav::estimation
