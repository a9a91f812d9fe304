#include "quadnav/hil/onboard_tour.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

#include <Eigen/Geometry>

#include "quadnav/estimation/full_filter.hpp"
#include "quadnav/estimation/runner.hpp"
#include "quadnav/io/output.hpp"
#include "quadnav/math/rotation.hpp"
#include "quadnav/math/statistics.hpp"
#include "quadnav/math/time.hpp"
#include "quadnav/records/estimate_csv.hpp"
#include "quadnav/records/metadata.hpp"
#include "quadnav/records/reference.hpp"
#include "quadnav/records/sensor_sample.hpp"
#include "quadnav/sim/flight.hpp"
#include "quadnav/vehicle/dynamics.hpp"

namespace quadnav::hil {
namespace {

constexpr std::uint64_t kGridUs = 10'000;  // 100 Hz: truth.csv and the tracking score

std::vector<control::Waypoint> tour_or_hold(const OnboardFlightConfig& c) {
  if (!c.navigation.waypoints.empty()) return c.navigation.waypoints;
  return {control::Waypoint{0.0, c.initial.position_ned_m, 0.0}};
}

double wall_distance_m(const math::Room& room, const Eigen::Vector3d& p) {
  return std::min({p.x(), room.x_room_m - p.x(), p.y(), room.y_room_m - p.y(), -p.z(), room.z_room_m + p.z()});
}

// status_<kind> of one step from the counters it moved (mag: kind 0, IR X1 ... Z2: 1 ... 6).
void put_statuses(const onboard::NavState& now, const onboard::NavState& before, records::EstimateRow& row) {
  auto put = [&](std::size_t kind, const onboard::NavCounters& a, const onboard::NavCounters& b) {
    if (a.accepted != b.accepted) {
      row.set_status(kind, records::MeasurementStatus::kAccepted);
    } else if (a.rejected != b.rejected) {
      row.set_status(kind, records::MeasurementStatus::kRejectedByGate);
    } else if (a.invalid != b.invalid) {
      row.set_status(kind, records::MeasurementStatus::kInvalid);
    }
  };
  put(0, now.mag, before.mag);
  for (std::size_t s = 0; s < 6; ++s) put(1 + s, now.ir[s], before.ir[s]);
}

// The onboard filter's float vectors and quaternion (w, x, y, z) in double.
Eigen::Vector3d to_double(const float v[3]) {
  return Eigen::Vector3d(static_cast<double>(v[0]), static_cast<double>(v[1]), static_cast<double>(v[2]));
}
Eigen::Quaterniond to_double_quaternion(const float q[4]) {
  return Eigen::Quaterniond(static_cast<double>(q[0]), static_cast<double>(q[1]), static_cast<double>(q[2]),
                            static_cast<double>(q[3]));
}

io::JsonObject counters_json(const onboard::NavCounters& c) {
  io::JsonObject j;
  j.add("accepted", static_cast<unsigned long long>(c.accepted));
  j.add("rejected", static_cast<unsigned long long>(c.rejected));
  j.add("invalid", static_cast<unsigned long long>(c.invalid));
  return j;
}

}  // namespace

NavErrorVector nav_error(const OnboardNavRecord& r) {
  const onboard::NavNominal& x = r.estimate.x;
  NavErrorVector e;
  const Eigen::Quaterniond q_true = r.truth.q_ned_body.normalized();
  const Eigen::Vector3d v_true = q_true * r.truth.velocity_body_m_s;  // (3-4)
  const Eigen::Quaterniond q_est = to_double_quaternion(x.q);
  const Eigen::AngleAxisd d(q_true * q_est.normalized().conjugate());  // R_true = Exp(dtheta) R
  const Eigen::Vector3d dtheta = d.angle() * d.axis();
  for (int k = 0; k < 3; ++k) {
    e(onboard::kNavDp + k) = r.truth.position_ned_m(k) - static_cast<double>(x.p[k]);
    e(onboard::kNavDv + k) = v_true(k) - static_cast<double>(x.v[k]);
    e(onboard::kNavDba + k) = r.true_acc_bias_m_s2(k) - static_cast<double>(x.ba[k]);
    e(onboard::kNavDtheta + k) = dtheta(k);
    e(onboard::kNavDbg + k) = r.true_gyro_bias_rad_s(k) - static_cast<double>(x.bg[k]);
  }
  return e;
}

NavErrorMatrix nav_covariance(const onboard::NavState& s) {
  NavErrorMatrix P;
  for (std::uint8_t i = 0; i < onboard::kNavStates; ++i) {
    for (std::uint8_t j = 0; j < onboard::kNavStates; ++j) P(i, j) = static_cast<double>(s.P[onboard::nav_pidx(i, j)]);
  }
  return P;
}

TourScorer::TourScorer(const OnboardFlightConfig& config)
    : tour_(tour_or_hold(config), config.navigation.trajectory_mode), room_(config.room),
      release_us_(config.release_us) {}

void TourScorer::on_physics(std::uint64_t time_us, const vehicle::VehicleState& truth) {
  min_wall_m_ = std::min(min_wall_m_, wall_distance_m(room_, truth.position_ned_m));
  if (time_us < release_us_ || time_us % kGridUs != 0) return;
  const double e = (truth.position_ned_m - tour_.sample(math::to_seconds(time_us)).position_ned_m).norm();
  track_sq_ += e * e;
  ++track_n_;
  tracking_max_m_ = std::max(tracking_max_m_, e);
  final_error_m_ = e;
}

void TourScorer::on_nav(const OnboardNavRecord& record) { on_nav(record, nav_covariance(record.estimate)); }

void TourScorer::on_nav(const OnboardNavRecord& record, const NavErrorMatrix& P) {
  const NavErrorVector e = nav_error(record);
  pos_sq_ += e.segment<3>(onboard::kNavDp).squaredNorm();
  att_sq_ += e.segment<3>(onboard::kNavDtheta).squaredNorm();
  nees_.push_back(math::normalised_squared_error(e, P));
  for (int b = 0; b < 5; ++b) {
    const Eigen::Matrix3d Pb = P.block<3, 3>(3 * b, 3 * b);
    const Eigen::Vector3d eb = e.segment<3>(3 * b);
    block_sum_[static_cast<std::size_t>(b)] += eb.dot(Pb.ldlt().solve(eb));
  }
}

double TourScorer::tracking_rms_m() const {
  return track_n_ > 0 ? std::sqrt(track_sq_ / static_cast<double>(track_n_)) : 0.0;
}
double TourScorer::position_rmse_m() const {
  return nees_.empty() ? 0.0 : std::sqrt(pos_sq_ / static_cast<double>(nees_.size()));
}
double TourScorer::attitude_rmse_rad() const {
  return nees_.empty() ? 0.0 : std::sqrt(att_sq_ / static_cast<double>(nees_.size()));
}
double TourScorer::mean_nees() const {
  double s = 0.0;
  for (double v : nees_) s += v;
  return nees_.empty() ? 0.0 : s / static_cast<double>(nees_.size());
}

OnboardTourSummary fly_onboard(const sim::Scenario& scenario, const OnboardFlightConfig& config,
                               const std::string& out_dir) {
  const auto wall_start = std::chrono::steady_clock::now();
  OnboardFlight flight(config);
  TourScorer scorer(config);

  records::ReferenceColumns truth_columns;
  truth_columns.gyro_bias = false;  // the scores use the biases the filter sees (OnboardNavRecord)
  truth_columns.acc_bias = false;
  records::ReferenceCsvWriter truth(out_dir + "/truth.csv", truth_columns);
  const records::EstimateSchema& schema = estimation::full_filter_schema();
  records::EstimateCsvWriter estimate(out_dir + "/estimate.csv", schema);
  records::EstimateRow row(schema);
  onboard::NavState before = flight.navigator()->state;

  OnboardTourSummary sum;
  OnboardObservers obs;
  obs.physics = [&](std::uint64_t t_us, const vehicle::VehicleState& x) {
    scorer.on_physics(t_us, x);
    if (t_us % kGridUs != 0) return;
    records::ReferenceRow r = sim::truth_row(t_us, x, sensors::SampleTruth{});
    r.gyro_bias_rad_s.reset();  // not sim's sensor models: no bias columns (the header above)
    r.acc_bias_m_s2.reset();
    truth.write(r);
    ++sum.truth_rows;
  };
  obs.nav = [&](const OnboardNavRecord& rec) {
    const NavErrorMatrix P_error = nav_covariance(rec.estimate);
    scorer.on_nav(rec, P_error);
    const onboard::NavNominal& n = rec.estimate.x;
    estimation::NavModel::StateVector x;
    estimation::NavModel::StateMatrix P;
    estimation::euler_view_of_error_state(to_double(n.p), to_double(n.v), to_double(n.ba),
                                          to_double_quaternion(n.q).normalized(), to_double(n.bg), P_error, x, P);
    row.start(rec.time_us);
    row.set_state(x, P);
    put_statuses(rec.estimate, before, row);
    before = rec.estimate;
    estimate.write(row);
  };
  flight.run(obs);

  const onboard::Navigator& nav = *flight.navigator();
  sum.duration_s = math::to_seconds(config.duration_us);
  sum.tracking_rms_m = scorer.tracking_rms_m();
  sum.tracking_max_m = scorer.tracking_max_m();
  sum.final_error_m = scorer.final_error_m();
  sum.min_wall_distance_m = scorer.min_wall_distance_m();
  sum.nav_rate_hz = 1.0 / (static_cast<double>(flight.navigator_params().step_slots) *
                           static_cast<double>(flight.navigator_params().nav.slot_dt_s));
  sum.steps = scorer.steps();
  sum.position_rmse_m = scorer.position_rmse_m();
  sum.attitude_rmse_rad = scorer.attitude_rmse_rad();
  sum.mean_nees = scorer.mean_nees();
  sum.overruns = nav.overruns;

  truth.commit();
  estimate.commit();
  records::write_metadata(out_dir + "/meta.yaml", sim::log_metadata(scenario, "quadnav simulate --fly-on onboard"));
  sum.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();

  io::JsonObject j;
  j.add("scenario", scenario.name).add("source", scenario.source);
  j.add("seed", static_cast<unsigned long long>(scenario.seed));
  j.add("model", scenario.vehicle.fidelity == vehicle::ModelFidelity::kComplete ? "complete" : "simplified");
  j.add("duration_s", sum.duration_s);
  j.add("fly_on", "onboard");
  io::JsonObject tracking;
  tracking.add("rms_m", sum.tracking_rms_m).add("max_m", sum.tracking_max_m).add("final_error_m", sum.final_error_m);
  tracking.add("min_wall_distance_m", sum.min_wall_distance_m);
  j.add("tracking", tracking);
  io::JsonObject e;
  e.add("filter", "onboard");  // onboard/nav_filter.hpp: the error-state 15-state filter in float
  e.add("rate_hz", sum.nav_rate_hz);
  e.add("rows", static_cast<unsigned long long>(sum.steps));
  e.add("position_rmse_m", sum.position_rmse_m);
  e.add("attitude_rmse_rad", sum.attitude_rmse_rad).add("attitude_rmse_deg", math::rad_to_deg(sum.attitude_rmse_rad));
  e.add("mean_nees", sum.mean_nees).add("nees_dof", 15);
  e.add("overruns", static_cast<unsigned long long>(sum.overruns));
  io::JsonObject m;
  m.add("mag", counters_json(nav.state.mag));
  for (std::size_t s = 0; s < 6; ++s) m.add("ir_" + records::ir_column_stem(s), counters_json(nav.state.ir[s]));
  e.add("measurements", m);
  j.add("estimation", e);
  io::JsonObject perf;
  perf.add("wall_time_s", sum.wall_time_s);
  j.add("performance", perf);
  io::write_text_file(out_dir + "/summary.json", j.str() + "\n");
  return sum;
}

}  // namespace quadnav::hil
