#pragma once
// The infrared range (6-34d..i, the exact ray of ir_range.hpp) on the error-state full filter
// (nav_mekf_model.hpp): the distance along the sensor's body axis from its App. C mounting point
// to the plane of the wall (or floor, ceiling) that ray meets first, at the position p + dp and
// the attitude R = Exp(dtheta) R_nominal:
//   o = p + dp + R r_s,  d = R e_s,  t = (c - o_k) / d_k (wall axis k, plane coordinate c).
// Differentiating o_k + t d_k = c: dt = -(do_k + t dd_k) / d_k, with do = d dp - [R r_s x] J_l e and
// dd = -[R e_s x] J_l e for a perturbation e of dtheta (so3.hpp), so
//   dt/ddp = -e_k^T / d_k,  dt/ddtheta = e_k^T [(R r_s + t R e_s) x] J_l(dtheta) / d_k.
// The wall is chosen at the nominal (dp = 0, dtheta = 0), as the Euler filter's model chooses it
// at its estimate; the thesis's small-angle form (6-34) is written in Euler angles and has no
// error-state counterpart. association() / with_association() give the unscented engine the data
// association of ir_range.hpp (ukf.hpp: a sample whose sigma points' rays meet different walls
// first is ambiguous).

#include <cmath>
#include <stdexcept>
#include <string>

#include <Eigen/Core>

#include "quadnav/estimation/measurements/ir_range.hpp"
#include "quadnav/estimation/so3.hpp"
#include "quadnav/math/room.hpp"
#include "quadnav/math/rotation.hpp"

namespace quadnav::estimation {

template <int N, int PositionIndex, int AttitudeIndex>
class ErrorStateIrRangeMeasurement {
 public:
  static constexpr int kDim = 1;
  using Vector = Eigen::Matrix<double, 1, 1>;
  using Jacobian = Eigen::Matrix<double, 1, N>;
  using State = Eigen::Matrix<double, N, 1>;
  /// Smallest |(R e_s)_k| accepted, as the Euler filter's model (~89.4 deg incidence).
  static constexpr double kMinDirectionComponent = IrRangeMeasurement<N, PositionIndex, AttitudeIndex>::kMinDirectionComponent;

  ErrorStateIrRangeMeasurement(const math::Room& room, math::IrSensor sensor, const Eigen::Vector3d& offset_body_m,
                               const Eigen::Vector3d& p_nominal, const Eigen::Matrix3d& R_nominal, double variance_m2,
                               int kind)
      : room_(room), offset_(offset_body_m), axis_(math::ir_axis_body(sensor)), p_nominal_(p_nominal),
        R_nominal_(R_nominal), variance_(variance_m2), kind_(kind),
        wall_(math::first_hit(room, math::ir_origin_ned(p_nominal, R_nominal, offset_body_m),
                              Eigen::Vector3d(R_nominal * axis_)).wall) {}

  /// The wall the ray meets first at the nominal (or the one with_association held it to).
  math::Wall assigned_wall() const { return wall_; }

  /// Data association for the sigma-point engine (ukf.hpp): the wall the ray meets first at the
  /// error x (p + dp, Exp(dtheta) R_nominal).
  int association(const State& x) const {
    const Eigen::Matrix3d R = rotation_from_vector<double>(x.template segment<3>(AttitudeIndex)) * R_nominal_;
    const Eigen::Vector3d p = p_nominal_ + x.template segment<3>(PositionIndex);
    return static_cast<int>(math::first_hit(room_, math::ir_origin_ned(p, R, offset_), Eigen::Vector3d(R * axis_)).wall);
  }
  /// This model held to one wall: evaluate() then gives the distance to that wall's plane at any x.
  ErrorStateIrRangeMeasurement with_association(int wall) const {
    ErrorStateIrRangeMeasurement held = *this;
    held.wall_ = math::wall_from_index(wall, "ErrorStateIrRangeMeasurement");
    return held;
  }

  bool evaluate(const State& x, Vector& h, Jacobian& H) const {
    const Eigen::Vector3d dtheta = x.template segment<3>(AttitudeIndex);
    const Eigen::Matrix3d R = rotation_from_vector<double>(dtheta) * R_nominal_;
    const Eigen::Vector3d arm = R * offset_;
    const Eigen::Vector3d dir = R * axis_;
    const Eigen::Vector3d p = p_nominal_ + x.template segment<3>(PositionIndex);
    const int k = math::wall_axis(wall_);
    const double dk = dir(k);
    const double t = math::ray_distance_to_wall(room_, wall_, math::ir_origin_ned(p, R, offset_), dir);
    if (!(std::abs(dk) >= kMinDirectionComponent) || !(t > 0.0) || !std::isfinite(t)) return false;
    h(0) = t;
    H.setZero();
    H(0, PositionIndex + k) = -1.0 / dk;
    H.template block<1, 3>(0, AttitudeIndex) =
        (math::skew(Eigen::Vector3d(arm + t * dir)) * left_jacobian<double>(dtheta)).row(k) / dk;
    return true;
  }
  /// h(x) on any scalar (the Jacobian suite differentiates it through math/room.hpp), on the wall
  /// of the nominal.
  template <typename T>
  Eigen::Matrix<T, 1, 1> predict(const Eigen::Matrix<T, N, 1>& x) const {
    const math::Mat3<T> R = rotation_from_vector<T>(x.template segment<3>(AttitudeIndex)) * R_nominal_.cast<T>();
    const math::Vec3<T> p = p_nominal_.cast<T>() + x.template segment<3>(PositionIndex);
    return Eigen::Matrix<T, 1, 1>(math::ray_distance_to_wall(room_, wall_, math::ir_origin_ned(p, R, offset_),
                                                             math::Vec3<T>(R * axis_.template cast<T>())));
  }
  Vector noise_variance() const { return Vector(variance_); }
  int kind() const { return kind_; }

 private:
  math::Room room_;
  Eigen::Vector3d offset_;
  Eigen::Vector3d axis_;
  Eigen::Vector3d p_nominal_;
  Eigen::Matrix3d R_nominal_;
  double variance_;
  int kind_;
  math::Wall wall_;
};

}  // namespace quadnav::estimation
