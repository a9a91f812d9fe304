#include "quadnav/sim/estimator_source.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "quadnav/estimation/log_setup.hpp"
#include "quadnav/math/room.hpp"
#include "quadnav/math/rotation.hpp"
#include "quadnav/math/time.hpp"

namespace quadnav::sim {
namespace {

std::string at_time(std::uint64_t time_us) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "t = %.3f s", math::to_seconds(time_us));
  return buf;
}

}  // namespace

EstimatorDiverged::EstimatorDiverged(std::uint64_t time_us, const std::string& what)
    : std::runtime_error("in-loop estimator failed at " + at_time(time_us) + ": " + what +
                         "; the flight was stopped (fly_on: estimate)"),
      time_us_(time_us) {}

EstimatorSourceConfig estimator_source_config(const Scenario& scenario) {
  EstimatorSourceConfig c;
  // What the flight software knows of its world is what the flight's log will carry (meta.yaml).
  const records::LogMetadata meta = log_metadata(scenario);
  estimation::apply_metadata(meta, c.setup);
  c.tuning.mag_gate.enabled = scenario.estimator.gate;
  for (auto& g : c.tuning.ir_gates) g.enabled = scenario.estimator.gate;
  c.ir = scenario.estimator.ir_mask;
  c.faults = scenario.estimator.faults;
  c.tuning.imu_guard = scenario.estimator.imu_guard;
  c.tuning.engine = scenario.estimator.engine;
  c.tuning.ukf = scenario.estimator.ukf;
  if (c.tuning.imu_guard.nominal_period_s <= 0.0) estimation::apply_metadata(meta, c.tuning.imu_guard, false);
  c.init_window_us = math::duration_us(scenario.estimator.init_window_s);
  return c;
}

EstimatorSource::EstimatorSource(const EstimatorSourceConfig& config)
    : config_(config), filter_(config.setup, config.tuning), runner_(filter_, config.faults, config.ir) {
  if ((config_.ir & estimation::kAllIr) == 0) throw std::invalid_argument("EstimatorSource: empty IR set");
  if (config_.init_window_us == 0) throw std::invalid_argument("EstimatorSource: init_window_us must be > 0");
  if (!(config_.room_margin_m >= 0.0)) throw std::invalid_argument("EstimatorSource: room_margin_m must be >= 0");
}

void EstimatorSource::initialise() {
  if (still_.acc_samples() == 0 || still_.mag_samples() == 0) {
    throw EstimatorDiverged(last_sample_us_, "no accelerometer or magnetometer sample in the initialisation window");
  }
  filter_.initialise_from_samples(last_sample_us_, still_.mean_acc(), still_.mean_mag(), still_.mean_ranges(config_.ir),
                                  still_.acc_samples());
}

void EstimatorSource::check(std::uint64_t time_us) const {
  const auto& x = filter_.state();
  if (!x.allFinite() || !filter_.covariance().allFinite()) throw EstimatorDiverged(time_us, "non-finite state or covariance");
  // With the supervisor on (the robust profile) an estimate outside the room is flagged invalid
  // (validity.hpp) and not flown on; it is reset from the ranges when there are some. Without it
  // (the thesis profile) nothing would bring it back: the flight stops.
  if (config_.faults.supervisor.enabled) return;
  const Eigen::Vector3d p = x.segment<3>(estimation::kNavX);
  const math::Room& room = config_.setup.room;
  const double m = config_.faults.supervisor.enabled ? config_.faults.supervisor.room_margin_m + config_.room_margin_m
                                                     : config_.room_margin_m;
  if (p(0) < -m || p(0) > room.x_room_m + m || p(1) < -m || p(1) > room.y_room_m + m || p(2) > m ||
      p(2) < -room.z_room_m - m) {
    char buf[256];
    std::snprintf(buf, sizeof buf,
                  "the estimated position (%.3f, %.3f, %.3f) m left the room [0, %g] x [0, %g] x [-%g, 0] m (margin %g m)",
                  p(0), p(1), p(2), room.x_room_m, room.y_room_m, room.z_room_m, m);
    throw EstimatorDiverged(time_us, buf);
  }
}

void EstimatorSource::observe(std::uint64_t time_us, const vehicle::VehicleState& /*truth: never read*/,
                              const records::SensorSample& s) {
  if (!s.any()) return;
  // What a log row holds (the simulator's truth about the sample is not passed in), at the
  // simulator's time (a logged time jump does not reach the loop).
  records::SensorSample sample = s;
  sample.time_us = time_us;
  if (!filter_.initialised()) {
    if (time_us < config_.init_window_us) {
      // Held still: average what the sensors see.
      if (s.acc_m_s2) still_.add_acc(*s.acc_m_s2);
      if (s.mag) still_.add_unit_mag(s.mag->normalized());
      still_.add_ranges(s.ir_m);
      runner_.hold(sample);
      last_sample_us_ = time_us;
      return;
    }
    try {
      initialise();
    } catch (const EstimatorDiverged&) {
      throw;
    } catch (const std::exception& e) {
      throw EstimatorDiverged(time_us, std::string("initialisation threw: ") + e.what());
    }
  }
  EstimatorStep step;
  step.time_us = time_us;
  try {
    // The step `quadnav estimate` runs on a log row.
    if (runner_.step(sample, row_)) step.row = &row_;
    step.reset = runner_.last_reset();
  } catch (const std::exception& e) {
    throw EstimatorDiverged(time_us, std::string("the filter threw: ") + e.what());
  }
  check(time_us);
  if (step_observer_) step_observer_(step);
}

control::NavState EstimatorSource::nav_state(std::uint64_t /*time_us*/) const {
  if (!filter_.initialised()) throw std::logic_error("EstimatorSource::nav_state before the filter is initialised");
  const auto& x = filter_.state();
  control::NavState n;
  n.position_ned_m = x.segment<3>(estimation::kNavX);
  n.euler_rad = x.segment<3>(estimation::kNavPhi);
  const Eigen::Vector3d v_body = x.segment<3>(estimation::kNavU);
  n.velocity_ned_m_s = math::dcm_from_euler(n.euler_rad(0), n.euler_rad(1), n.euler_rad(2)) * v_body;  // (3-4)
  // The gyro is an input of the model (6-29), not a state: its latest sample less the estimated
  // bias is the filter's own best rate (what it integrates the attitude with).
  const Eigen::Vector3d gyro = runner_.stepper().last_gyro() ? *runner_.stepper().last_gyro() : Eigen::Vector3d::Zero();
  n.rate_body_rad_s = gyro - x.segment<3>(estimation::kNavBiasP);
  // Not flown on what the filter does not vouch for (docs/control.md, "Flying on the estimate"):
  // the horizontal loops need a valid position; the height loop a valid position or, when only
  // the horizontal axes are lost, a height whose sigma is inside the position bound.
  const estimation::Validity v = runner_.validity();
  const double sigma_z = std::sqrt(std::max(0.0, filter_.covariance()(estimation::kNavZ, estimation::kNavZ)));
  n.horizontal_valid = v.position;
  n.altitude_valid = v.position || (v.attitude && sigma_z <= config_.faults.validity.max_position_sigma_m);
  return n;
}

}  // namespace quadnav::sim
