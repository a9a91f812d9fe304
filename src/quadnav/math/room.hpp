#pragma once
// The room of the thesis (5-4-3, figure 5-6) and the geometry of the sensors that look at it.
// The earth frame IS the room frame, NED-like: x along the room's x wall, z down. The box (5-9):
// x in [0, x_room], y in [0, y_room], z in [-z_room, 0]; the floor is the plane z = 0 and the
// ceiling z = -z_room. Everything is templated on the scalar so that the estimation models can
// differentiate through it (docs/sensors.md).

#include <cassert>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <string_view>

#include "quadnav/math/rotation.hpp"

namespace quadnav::math {

struct Room {
  double x_room_m{4.0};      // App. A-2 (test room of App. C: 4.05)
  double y_room_m{4.0};      // App. A-2 (App. C: 3.82)
  double z_room_m{4.0};      // App. A-2 (App. C: 2.56)
  double psi_room_rad{0.0};  // App. A-2 (App. C: 87 deg); heading of the room's x axis from true north
};

/// The six planes of the box. Far/near: x = x_room / x = 0, y = y_room / y = 0; floor z = 0,
/// ceiling z = -z_room.
enum class Wall : int { kXFar = 0, kXNear, kYFar, kYNear, kFloor, kCeiling };
inline constexpr int kWallCount = 6;

/// The wall of an index 0 ... kWallCount - 1 (a sigma-point engine's data association, ukf.hpp);
/// std::out_of_range naming `who` otherwise.
inline Wall wall_from_index(int index, const char* who) {
  if (index < 0 || index >= kWallCount) {
    throw std::out_of_range(std::string(who) + ": wall index " + std::to_string(index) + " out of range");
  }
  return static_cast<Wall>(index);
}

constexpr std::string_view wall_name(Wall wall) {
  switch (wall) {
    case Wall::kXFar: return "x_far";
    case Wall::kXNear: return "x_near";
    case Wall::kYFar: return "y_far";
    case Wall::kYNear: return "y_near";
    case Wall::kFloor: return "floor";
    case Wall::kCeiling: return "ceiling";
  }
  return "?";
}

/// Index (0 = x, 1 = y, 2 = z) of the earth axis normal to the wall.
constexpr int wall_axis(Wall wall) { return static_cast<int>(wall) / 2; }

/// The wall across `axis` that a ray along +axis (positive) or -axis meets: x/y far or near, the
/// floor (z = 0, +z down) or the ceiling.
constexpr Wall wall_across(int axis, bool positive) { return static_cast<Wall>(2 * axis + (positive ? 0 : 1)); }

/// The coordinate of the wall's plane along its axis.
constexpr double wall_coordinate(const Room& room, Wall wall) {
  switch (wall) {
    case Wall::kXFar: return room.x_room_m;
    case Wall::kXNear: return 0.0;
    case Wall::kYFar: return room.y_room_m;
    case Wall::kYNear: return 0.0;
    case Wall::kFloor: return 0.0;
    case Wall::kCeiling: return -room.z_room_m;
  }
  return 0.0;
}

/// True if p lies in the closed box.
template <typename T>
bool contains(const Room& room, const Vec3<T>& p_ned) {
  return p_ned(0) >= T(0) && p_ned(0) <= T(room.x_room_m) && p_ned(1) >= T(0) &&
         p_ned(1) <= T(room.y_room_m) && p_ned(2) >= T(-room.z_room_m) && p_ned(2) <= T(0);
}

/// Ray parameter t at which origin + t dir meets the plane of `wall` (the distance when dir is a
/// unit vector). Negative when the ray points away from the plane, +inf when it is parallel.
/// This is the exact form of (5-10) for an assigned wall.
template <typename T>
T ray_distance_to_wall(const Room& room, Wall wall, const Vec3<T>& origin_ned,
                       const Vec3<T>& dir_ned) {
  const int axis = wall_axis(wall);
  if (dir_ned(axis) == T(0)) return T(std::numeric_limits<double>::infinity());
  return (T(wall_coordinate(room, wall)) - origin_ned(axis)) / dir_ned(axis);
}

template <typename T>
struct RayHit {
  Wall wall;
  T distance_m;
};

/// The wall, floor or ceiling a ray from inside the box meets first, and the distance to it
/// (dir must be a unit vector; it must not be zero). Computed as the slab exit: per axis, the plane
/// the ray heads towards; the nearest of those three is the first hit. For an origin outside the
/// box the result is still continuous (possibly a negative distance); test `contains` first when
/// the physical answer matters. Ties (a ray into an edge or corner) go to x, then y, then z.
template <typename T>
RayHit<T> first_hit(const Room& room, const Vec3<T>& origin_ned, const Vec3<T>& dir_ned) {
  bool found = false;
  RayHit<T> best{Wall::kXFar, T(std::numeric_limits<double>::infinity())};
  for (int axis = 0; axis < 3; ++axis) {
    const bool positive = dir_ned(axis) > T(0);
    if (!positive && !(dir_ned(axis) < T(0))) continue;  // parallel to the axis's walls (or NaN)
    const Wall wall = wall_across(axis, positive);
    const T t = ray_distance_to_wall(room, wall, origin_ned, dir_ned);
    if (!found || t < best.distance_m) best = RayHit<T>{wall, t};
    found = true;
  }
  assert(found && "first_hit: zero direction");
  return best;
}

// ---------------------------------------------------------------------------------------------
// Infrared range sensors along the body axes (5-4-3): X1 +x_body, X2 -x_body, Y1 +y_body,
// Y2 -y_body, Z1 +z_body (down, to the floor), Z2 -z_body (up, to the ceiling).

enum class IrSensor : int { kX1 = 0, kX2, kY1, kY2, kZ1, kZ2 };
inline constexpr int kIrSensorCount = 6;

constexpr std::string_view ir_sensor_name(IrSensor sensor) {
  switch (sensor) {
    case IrSensor::kX1: return "X1";
    case IrSensor::kX2: return "X2";
    case IrSensor::kY1: return "Y1";
    case IrSensor::kY2: return "Y2";
    case IrSensor::kZ1: return "Z1";
    case IrSensor::kZ2: return "Z2";
  }
  return "?";
}

/// Unit vector of the sensor's line of sight in body axes.
template <typename T = double>
Vec3<T> ir_axis_body(IrSensor sensor) {
  const int i = static_cast<int>(sensor);
  Vec3<T> e = Vec3<T>::Zero();
  e(i / 2) = (i % 2 == 0) ? T(1) : T(-1);
  return e;
}

/// Mounting point of the sensor relative to the CoG, body axes (App. C: the horizontal sensors
/// 0.04 m out along their axis, the vertical ones 0.01 m).
inline Vec3<double> ir_default_offset_body_m(IrSensor sensor) {
  constexpr double kHorizontalOffsetM = 0.04;  // App. C
  constexpr double kVerticalOffsetM = 0.01;    // App. C
  const bool vertical = sensor == IrSensor::kZ1 || sensor == IrSensor::kZ2;
  return (vertical ? kVerticalOffsetM : kHorizontalOffsetM) * ir_axis_body<double>(sensor);
}

/// Origin of the sensor's ray in the room: p + R r_s.
template <typename T>
Vec3<T> ir_origin_ned(const Vec3<T>& position_ned_m, const Mat3<T>& R_ned_body,
                      const Vec3<double>& offset_body_m) {
  return position_ned_m + R_ned_body * offset_body_m.template cast<T>();
}

/// Exact range of a sensor to a given (assigned) wall: the distance along R e_axis from the
/// sensor's mounting point to the wall's plane.
template <typename T>
T ir_range_to_wall(const Room& room, Wall wall, IrSensor sensor, const Vec3<T>& position_ned_m,
                   const Mat3<T>& R_ned_body, const Vec3<double>& offset_body_m) {
  return ray_distance_to_wall(room, wall, ir_origin_ned(position_ned_m, R_ned_body, offset_body_m),
                              Vec3<T>(R_ned_body * ir_axis_body<T>(sensor)));
}

/// The thesis's small-angle form (5-10) = (6-34d..i): no mounting offset, each sensor assumed to
/// see its own wall. Exact for X and Z (their rays' x resp. z components are cos(theta)cos(psi)
/// resp. cos(phi)cos(theta)); for Y the exact denominator is cos(phi)cos(psi) + sin(phi)sin(theta)sin(psi).
template <typename T>
T ir_range_small_angle(const Room& room, IrSensor sensor, const Vec3<T>& position_ned_m,
                       const T& phi, const T& theta, const T& psi) {
  using std::cos;
  const T& x = position_ned_m(0);
  const T& y = position_ned_m(1);
  const T& z = position_ned_m(2);
  switch (sensor) {
    case IrSensor::kX1: return (T(room.x_room_m) - x) / (cos(theta) * cos(psi));  // (5-10) row 1
    case IrSensor::kX2: return x / (cos(theta) * cos(psi));                       // (5-10) row 2
    case IrSensor::kY1: return (T(room.y_room_m) - y) / (cos(phi) * cos(psi));    // (5-10) row 3
    case IrSensor::kY2: return y / (cos(phi) * cos(psi));                         // (5-10) row 4
    case IrSensor::kZ1: return -z / (cos(phi) * cos(theta));                      // (5-10) row 5
    case IrSensor::kZ2: return (T(room.z_room_m) + z) / (cos(phi) * cos(theta));  // (5-10) row 6
  }
  return T(0);
}

// ---------------------------------------------------------------------------------------------
// Magnetic reference field (5-6, 5-7), written as the PHYSICAL unit vector in the room frame:
// m_ned = [cos i cos(d - psi_room), cos i sin(d - psi_room), sin i], inclination i positive down,
// declination d positive east of true north. The body measurement is R_ned_body^T m_ned (5-6).
// The thesis's (5-7) M0 = [-cos i cos d, -cos i sin d, sin i] used with psi + psi_room in (5-6)
// equals diag(-1, -1, 1) times this vector (see docs/sensors.md).
template <typename T>
Vec3<T> magnetic_reference_ned(const Room& room, const T& inclination_rad,
                               const T& declination_rad) {
  using std::cos;
  using std::sin;
  const T heading = declination_rad - T(room.psi_room_rad);
  return Vec3<T>(cos(inclination_rad) * cos(heading), cos(inclination_rad) * sin(heading),
                 sin(inclination_rad));
}

}  // namespace quadnav::math
