#pragma once
// Samples of a flown scenario for analyses that need the true state and the true IMU inputs at
// chosen times (observability along the flight, 6-2-4; filter linearisation studies).

#include <vector>

#include <Eigen/Core>

#include "quadnav/estimation/nav_model.hpp"
#include "quadnav/records/reference.hpp"
#include "quadnav/sim/scenario.hpp"
#include "quadnav/vehicle/dynamics.hpp"

namespace quadnav::sim {

struct FlightPoint {
  double t_s{0.0};
  vehicle::VehicleState truth{};
  Eigen::Vector3d specific_force_body_m_s2{0, 0, 0};  // (5-4), noise-free
  Eigen::Vector3d gyro_bias_rad_s{0, 0, 0};           // the sensors' true biases then
  Eigen::Vector3d acc_bias_m_s2{0, 0, 0};
};

/// Flies the scenario and returns one point every period_s (from t = period_s on).
std::vector<FlightPoint> sample_flight(const Scenario& scenario, double period_s);

/// The navigation model's true state and IMU input at a point, where the full filter's
/// observability along a flight is evaluated (`quadnav observe`, the sweep, the Python module).
struct NavLinearisation {
  estimation::NavModel::StateVector x;
  estimation::NavModel::InputVector u;
};
NavLinearisation nav_linearisation(const FlightPoint& p);

/// The same along a logged trajectory (`quadnav observe --trajectory`): the state and IMU input of
/// every every_n-th row of a truth.csv (or a reference.csv with the same groups; every_n == 0:
/// about 10 Hz from the mean row spacing, set to the value used). The biases are zero where the
/// file has none; the specific force, which truth.csv does not hold, comes from central
/// differences of the earth-frame velocity (it does not enter F of the navigation model, only the
/// gyro input does, but the input is kept whole). Throws io::InputError for fewer than 3 rows or a
/// row without position, body velocity, Euler angles and body rates.
struct TimedLinearisation {
  double t_s{0.0};
  NavLinearisation l;
};
std::vector<TimedLinearisation> trajectory_points(const records::ReferenceLog& log, std::size_t& every_n,
                                                 double gravity_m_s2);

}  // namespace quadnav::sim
