#pragma once
// Infrared range measurement (6-34d..i), one sensor per instance, in two forms:
//  - kExact: the distance along the sensor's body axis d = R e_s from its mounting point
//    p + R r_s to the plane of the wall assigned to it, the wall that ray meets first at the
//    current estimate (math::first_hit): t = (c - (p + R r_s)_k) / (R e_s)_k for the wall's axis
//    k and coordinate c. H: dt/dp_k = -1 / d_k, dt/deta_i = -((dR_i r_s)_k + t (dR_i e_s)_k) / d_k.
//  - kSmallAngle: the thesis's (6-34) = (5-10), e.g. X1 = (x_room - x) / (cos(theta) cos(psi)),
//    no mounting offset, each sensor on its own wall; dh/d(angle) = h tan(angle).

#include <array>
#include <cmath>
#include <optional>
#include <stdexcept>
#include <string>

#include <Eigen/Core>

#include "quadnav/estimation/attitude_jacobians.hpp"
#include "quadnav/math/room.hpp"
#include "quadnav/math/rotation.hpp"

namespace quadnav::estimation {

enum class IrModelForm { kExact, kSmallAngle };

/// The wall a sensor looks at when level and aligned with the room (5-9).
constexpr math::Wall ir_own_wall(math::IrSensor s) {
  constexpr math::Wall kWalls[6] = {math::Wall::kXFar,  math::Wall::kXNear, math::Wall::kYFar,
                                    math::Wall::kYNear, math::Wall::kFloor, math::Wall::kCeiling};
  return kWalls[static_cast<int>(s)];
}

template <int N, int PositionIndex, int AttitudeIndex>
class IrRangeMeasurement {
 public:
  static constexpr int kDim = 1;
  using Vector = Eigen::Matrix<double, 1, 1>;
  using Jacobian = Eigen::Matrix<double, 1, N>;
  using State = Eigen::Matrix<double, N, 1>;

  /// Smallest |(R e_s)_k| accepted: beyond ~89.4 deg incidence the range is meaningless.
  static constexpr double kMinDirectionComponent = 1e-2;

  IrRangeMeasurement(const math::Room& room, math::IrSensor sensor,
                     const Eigen::Vector3d& offset_body_m, IrModelForm form, double variance_m2,
                     int kind)
      : room_(room), sensor_(sensor), offset_(offset_body_m), axis_(math::ir_axis_body(sensor)),
        form_(form), variance_(variance_m2), kind_(kind) {}

  /// The wall the sensor's ray meets first at state x (kExact), or its own wall (kSmallAngle).
  math::Wall assigned_wall(const State& x) const {
    if (form_ == IrModelForm::kSmallAngle) return ir_own_wall(sensor_);
    const Ray<double> r = ray(Eigen::Vector3d(x.template segment<3>(PositionIndex)),
                              math::dcm_from_euler(x(AttitudeIndex), x(AttitudeIndex + 1), x(AttitudeIndex + 2)));
    return math::first_hit(room_, r.origin, r.dir).wall;
  }

  /// Data association for the sigma-point engine (ukf.hpp): the wall the ray meets first at x.
  int association(const State& x) const { return static_cast<int>(assigned_wall(x)); }
  /// This model held to one wall: evaluate() then gives the distance to that wall's plane at any
  /// state, the first hit or not (kSmallAngle always uses the sensor's own wall and ignores it).
  IrRangeMeasurement with_association(int wall) const {
    IrRangeMeasurement held = *this;
    held.held_wall_ = math::wall_from_index(wall, "IrRangeMeasurement");
    return held;
  }

  bool evaluate(const State& x, Vector& h, Jacobian& H) const {
    return form_ == IrModelForm::kExact ? evaluate_exact(x, h, H) : evaluate_small_angle(x, h, H);
  }
  /// h(x) on any scalar (the Jacobian suite differentiates it through math/room.hpp), on the
  /// wall evaluate() would use; meaningful where evaluate() returns true.
  template <typename T>
  Eigen::Matrix<T, 1, 1> predict(const Eigen::Matrix<T, N, 1>& x) const {
    const math::Vec3<T> p = x.template segment<3>(PositionIndex);
    if (form_ == IrModelForm::kSmallAngle) {
      return Eigen::Matrix<T, 1, 1>(math::ir_range_small_angle(room_, sensor_, p, x(AttitudeIndex),
                                                               x(AttitudeIndex + 1), x(AttitudeIndex + 2)));  // (6-34)
    }
    const math::Mat3<T> R =
        math::dcm_from_euler(math::EulerTrig<T>(x(AttitudeIndex), x(AttitudeIndex + 1), x(AttitudeIndex + 2)));
    return Eigen::Matrix<T, 1, 1>(hit(ray(p, R)).distance_m);
  }
  Vector noise_variance() const { return Vector(variance_); }
  int kind() const { return kind_; }
  math::IrSensor sensor() const { return sensor_; }
  IrModelForm form() const { return form_; }

 private:
  /// The sensor's ray o = p + R r_s, d = R e_s.
  template <typename T>
  struct Ray {
    math::Vec3<T> origin;
    math::Vec3<T> dir;
  };
  template <typename T>
  Ray<T> ray(const math::Vec3<T>& p, const math::Mat3<T>& R) const {
    return {math::ir_origin_ned(p, R, offset_), math::Vec3<T>(R * axis_.template cast<T>())};
  }
  /// The assigned wall and the distance to it: the held wall (with_association), else the wall
  /// the ray meets first.
  template <typename T>
  math::RayHit<T> hit(const Ray<T>& r) const {
    if (held_wall_) return {*held_wall_, math::ray_distance_to_wall(room_, *held_wall_, r.origin, r.dir)};
    return math::first_hit(room_, r.origin, r.dir);
  }

  bool evaluate_exact(const State& x, Vector& h, Jacobian& H) const {
    const EulerTrig trig(x(AttitudeIndex), x(AttitudeIndex + 1), x(AttitudeIndex + 2));
    const Ray<double> r = ray(Eigen::Vector3d(x.template segment<3>(PositionIndex)), math::dcm_from_euler(trig));
    const math::RayHit<double> assigned = hit(r);
    const int k = math::wall_axis(assigned.wall);
    const double dk = r.dir(k);
    const double t = assigned.distance_m;
    if (!(std::abs(dk) >= kMinDirectionComponent) || !(t > 0.0) || !std::isfinite(t)) return false;
    h(0) = t;
    const std::array<Eigen::Matrix3d, 3> dR = dcm_partials(trig);
    H.setZero();
    H(0, PositionIndex + k) = -1.0 / dk;
    for (int i = 0; i < 3; ++i) {
      const Eigen::Matrix3d& dRi = dR[static_cast<std::size_t>(i)];
      const double d_origin = dRi.row(k).dot(offset_);
      const double d_dir = dRi.row(k).dot(axis_);
      H(0, AttitudeIndex + i) = -(d_origin + t * d_dir) / dk;
    }
    return true;
  }

  bool evaluate_small_angle(const State& x, Vector& h, Jacobian& H) const {
    const double phi = x(AttitudeIndex), theta = x(AttitudeIndex + 1), psi = x(AttitudeIndex + 2);
    const Eigen::Vector3d p = x.template segment<3>(PositionIndex);
    const double range = math::ir_range_small_angle(room_, sensor_, p, phi, theta, psi);  // (6-34)
    const int s = static_cast<int>(sensor_);
    const int k = s / 2;                         // x, y or z
    const double sign = (s % 2 == 0) ? -1.0 : 1.0;  // X1, Y1, Z1 decrease with the coordinate
    // The two angles in the denominator: X: theta, psi; Y: phi, psi; Z: phi, theta.
    constexpr int kAngleA[3] = {1, 0, 0};
    constexpr int kAngleB[3] = {2, 2, 1};
    const double angles[3] = {phi, theta, psi};
    const double den = std::cos(angles[kAngleA[k]]) * std::cos(angles[kAngleB[k]]);
    if (!(std::abs(den) >= kMinDirectionComponent) || !(range > 0.0) || !std::isfinite(range)) {
      return false;
    }
    h(0) = range;
    H.setZero();
    H(0, PositionIndex + k) = sign / den;
    H(0, AttitudeIndex + kAngleA[k]) = range * std::tan(angles[kAngleA[k]]);
    H(0, AttitudeIndex + kAngleB[k]) = range * std::tan(angles[kAngleB[k]]);
    return true;
  }

  math::Room room_;
  math::IrSensor sensor_;
  Eigen::Vector3d offset_;
  Eigen::Vector3d axis_;
  IrModelForm form_;
  double variance_;
  int kind_;
  std::optional<math::Wall> held_wall_{};  // with_association(); none: the first hit at x
};

}  // namespace quadnav::estimation
