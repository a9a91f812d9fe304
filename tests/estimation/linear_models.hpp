#pragma once
// Linear-Gaussian models shared by the engine tests (ekf_engine_test, ukf_engine_test): two
// constant-velocity axes and three linear measurements.

#include <Eigen/Core>

#include "numerics.hpp"
#include "quadnav/estimation/ekf.hpp"

namespace quadnav::estimation::test {

// Two independent constant-velocity axes: x = [px vx py vy], noise = acceleration white noise.
class ConstantVelocityModel : public ModelTraits<4, 1, 2> {
 public:
  ConstantVelocityModel() = default;
  explicit ConstantVelocityModel(double accel_psd) : psd_(accel_psd) {}
  StateVector derivative(const StateVector& x, const InputVector&, const NoiseVector& w) const {
    return StateVector(x(1), w(0), x(3), w(1));
  }
  void jacobians(const StateVector&, const InputVector&, StateMatrix& F, NoiseMatrix& G) const {
    F.setZero();
    F(0, 1) = 1.0;
    F(2, 3) = 1.0;
    G.setZero();
    G(1, 0) = 1.0;
    G(3, 1) = 1.0;
  }
  NoiseVector noise_psd() const { return NoiseVector::Constant(psd_); }
  void normalise(StateVector&) const {}

 private:
  double psd_{0.5};
};

// Position of both axes (a 2-vector, diagonal R) and one velocity component (a scalar).
struct PositionMeasurement {
  static constexpr int kDim = 2;
  double variance{0.04};
  bool evaluate(const Eigen::Vector4d& x, Eigen::Vector2d& h, Eigen::Matrix<double, 2, 4>& H) const {
    H.setZero();
    H(0, 0) = 1.0;
    H(1, 2) = 1.0;
    h = H * x;
    return true;
  }
  Eigen::Vector2d noise_variance() const { return Eigen::Vector2d::Constant(variance); }
  int kind() const { return 0; }
};

struct SpeedMeasurement {
  static constexpr int kDim = 1;
  double variance{0.01};
  bool evaluate(const Eigen::Vector4d& x, Eigen::Matrix<double, 1, 1>& h,
                Eigen::Matrix<double, 1, 4>& H) const {
    H << 0.0, 1.0, 0.0, 0.5;
    h = H * x;
    return true;
  }
  Eigen::Matrix<double, 1, 1> noise_variance() const {
    return Eigen::Matrix<double, 1, 1>(variance);
  }
  int kind() const { return 1; }
};

// A generic dense measurement of dimension 3 for the Joseph/sequential tests.
struct DenseMeasurement {
  static constexpr int kDim = 3;
  Eigen::Matrix<double, 3, 4> H;
  Eigen::Vector3d r;
  bool evaluate(const Eigen::Vector4d& x, Eigen::Vector3d& h, Eigen::Matrix<double, 3, 4>& HH) const {
    HH = H;
    h = H * x;
    return true;
  }
  Eigen::Vector3d noise_variance() const { return r; }
  int kind() const { return 0; }
};

}  // namespace quadnav::estimation::test

namespace quadnav::estimation {

// Both engine tests run the EKF on the constant-velocity model: it is instantiated once, in
// ekf_engine_test.cpp (its heavy members are defined after the class body in ekf.hpp, so the
// extern declaration keeps ukf_engine_test.cpp from instantiating it again; CI time, issue 13 item 8).
extern template class Ekf<test::ConstantVelocityModel, 2>;
extern template UpdateResult Ekf<test::ConstantVelocityModel, 2>::update(const test::PositionMeasurement&,
                                                                          const Eigen::Vector2d&);
extern template UpdateResult Ekf<test::ConstantVelocityModel, 2>::update(const test::SpeedMeasurement&,
                                                                          const Eigen::Matrix<double, 1, 1>&);

}  // namespace quadnav::estimation
