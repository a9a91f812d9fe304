// Flying on the estimate (issue 16 item 1): why the Table 4-1 loops lose ten times what the filter
// does, and the loops designed for the estimate (control::EstimateLoops). The figures of
// docs/control.md, "Flying on the estimate", come from here:
//   ctest --test-dir build -R FlyOnEstimateDesign -V | grep figure

#include <cmath>
#include <cstdio>
#include <deque>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "quadnav/math/rotation.hpp"
#include "quadnav/math/time.hpp"
#include "quadnav/sim/estimator_source.hpp"
#include "quadnav/sim/flight.hpp"
#include "quadnav/sim/scenario.hpp"
#include "quadnav/sim/simulator.hpp"

namespace quadnav::sim {
namespace {

Scenario on_estimate(std::uint64_t seed = 1, bool estimate_loops = true) {
  Scenario s = default_scenario();
  s.fly_on = FlyOn::kEstimate;
  s.seed = seed;
  s.controller_on_estimate.enabled = estimate_loops;
  set_estimator_profile(s.estimator, estimation::Profile::kThesis);  // the figures were measured on the thesis filter
  return s;
}

// What the truth is put back for: the NavState fields a test source takes from the truth.
struct TrueFields {
  bool position{false}, velocity{false}, attitude{false}, rates{false};
};

// In front of the in-loop estimator: hands the controller the estimate with some fields replaced
// by the truth, and/or the NavState of `delay_ticks` controller ticks ago. Analysis only: the real
// source never reads the truth (fly_on_estimate_test.cpp, ControllerNeverReadsTheTruth).
class AnalysisSource final : public StateSource {
 public:
  AnalysisSource(const Scenario& s, TrueFields fields, int delay_ticks = 0)
      : inner_(std::make_unique<EstimatorSource>(estimator_source_config(s))), fields_(fields), delay_(delay_ticks) {}
  void observe(std::uint64_t time_us, const vehicle::VehicleState& truth, const records::SensorSample& sample) override {
    truth_ = truth;
    inner_->observe(time_us, truth, sample);
  }
  control::NavState nav_state(std::uint64_t time_us) const override {
    control::NavState n = inner_->nav_state(time_us);
    const control::NavState t = nav_state_from_truth(truth_);
    if (fields_.position) n.position_ned_m = t.position_ned_m;
    if (fields_.velocity) n.velocity_ned_m_s = t.velocity_ned_m_s;
    if (fields_.attitude) n.euler_rad = t.euler_rad;
    if (fields_.rates) n.rate_body_rad_s = t.rate_body_rad_s;
    if (delay_ == 0) return n;
    history_.push_back(n);
    if (history_.size() > static_cast<std::size_t>(delay_) + 1) history_.pop_front();
    return history_.front();
  }
  std::uint64_t hold_us() const override { return inner_->hold_us(); }

 private:
  std::unique_ptr<EstimatorSource> inner_;
  TrueFields fields_;
  int delay_;
  vehicle::VehicleState truth_{};
  mutable std::deque<control::NavState> history_;
};

struct Tracking {
  double rms_m{0.0}, max_m{0.0};
  Eigen::Vector3d rms_axis_m{0, 0, 0};
};

// The tracking figures of sim::fly (the truth against the reference at the log times from the
// release on), for any source.
Tracking track(const Scenario& s, std::unique_ptr<StateSource> source) {
  Simulator sim(s, std::move(source));
  Tracking r;
  Eigen::Vector3d sq = Eigen::Vector3d::Zero();
  double sq_total = 0.0;
  std::uint64_t n = 0;
  SimObservers obs;
  obs.truth = [&](std::uint64_t time_us, const vehicle::VehicleState& x, const sensors::SampleTruth&) {
    if (time_us < sim.hold_us()) return;
    const Eigen::Vector3d e = x.position_ned_m - sim.trajectory().sample(math::to_seconds(time_us)).position_ned_m;
    sq += e.cwiseProduct(e);
    const double norm = e.norm();  // summed as sim::fly does
    sq_total += norm * norm;
    r.max_m = std::max(r.max_m, norm);
    ++n;
  };
  sim.run(obs);
  r.rms_axis_m = (sq / static_cast<double>(n)).cwiseSqrt();
  r.rms_m = std::sqrt(sq_total / static_cast<double>(n));
  return r;
}

Tracking track(const Scenario& s, TrueFields fields = {}, int delay_ticks = 0) {
  return track(s, std::make_unique<AnalysisSource>(s, fields, delay_ticks));
}

void print(const char* what, const Tracking& t) {
  std::printf("figure: %-52s tracking rms %.3f m (x %.3f, y %.3f, z %.3f), max %.3f m\n", what, t.rms_m, t.rms_axis_m(0),
              t.rms_axis_m(1), t.rms_axis_m(2), t.max_m);
}

TEST(FlyOnEstimateDesign, TheAnalysisSourceReproducesFly) {
  // With nothing put back, the test source flies the flight of sim::fly bit for bit.
  const Scenario s = on_estimate(1, false);
  const FlightSummary f = fly(s, "");
  const Tracking t = track(s);
  EXPECT_EQ(t.rms_m, f.tracking_rms_m);
  EXPECT_EQ(t.max_m, f.tracking_max_m);
}

// Putting the true quantities back one at a time, for Table 4-1's loops and for the estimate's.
TEST(FlyOnEstimateDesign, TheTruePutBackOneAtATime) {
  struct Case {
    const char* name;
    TrueFields fields;
  };
  const Case cases[] = {
      {"nothing (the estimate)", {}},
      {"rates", {.rates = true}},
      {"velocity", {.velocity = true}},
      {"position", {.position = true}},
      {"attitude", {.attitude = true}},
      {"attitude + velocity", {.velocity = true, .attitude = true}},
      {"attitude + velocity + rates", {.velocity = true, .attitude = true, .rates = true}},
      {"everything", {.position = true, .velocity = true, .attitude = true, .rates = true}},
  };
  std::vector<double> t41, est;
  for (const Case& c : cases) {
    const Tracking a = track(on_estimate(1, false), c.fields);
    const Tracking b = track(on_estimate(1, true), c.fields);
    print((std::string("Table 4-1 loops, true ") + c.name).c_str(), a);
    print((std::string("estimate loops,  true ") + c.name).c_str(), b);
    t41.push_back(a.rms_m);
    est.push_back(b.rms_m);
  }
  // Table 4-1: the attitude is the main cause, the rates hardly matter; the velocity is the second.
  EXPECT_LT(t41[4], 0.45 * t41[0]);
  EXPECT_GT(t41[1], 0.8 * t41[0]);
  EXPECT_LT(t41[5], 0.7 * t41[4]);
  // The estimate loops lose much less of it; on everything true they fly as the truth-flown flight.
  EXPECT_LT(est[0], 0.10);
  EXPECT_LT(est[0], 0.25 * t41[0]);
  EXPECT_LT(est[7], 0.06);
}

TEST(FlyOnEstimateDesign, LatencyAndTheHoldAreNotTheCause) {
  // The filter steps at the sample time in the same physics step as the controller tick that reads
  // it (Simulator::step: sensors, source->observe, controller), so the NavState is 0 ms old. Making
  // it one or two ticks older changes little; nor does a shorter or longer hold.
  for (const bool loops : {false, true}) {
    const char* name = loops ? "estimate loops" : "Table 4-1 loops";
    const Tracking now = track(on_estimate(1, loops));
    const Tracking one = track(on_estimate(1, loops), {}, 1);
    const Tracking two = track(on_estimate(1, loops), {}, 2);
    print((std::string(name) + ", NavState 0 ms old").c_str(), now);
    print((std::string(name) + ", NavState 10 ms old").c_str(), one);
    print((std::string(name) + ", NavState 20 ms old").c_str(), two);
    EXPECT_NEAR(one.rms_m, now.rms_m, 0.15 * now.rms_m) << name;
    for (const double window : {0.5, 2.0}) {
      Scenario s = on_estimate(1, loops);
      s.estimator.init_window_s = window;
      const FlightSummary f = fly(s, "");
      std::printf("figure: %s, hold %.1f s: tracking rms %.3f m, max %.3f m\n", name, window, f.tracking_rms_m,
                  f.tracking_max_m);
      EXPECT_NEAR(f.tracking_rms_m, now.rms_m, 0.15 * now.rms_m) << name << " " << window;
    }
  }
}

// The default flight on seeds 1...20 (seed 1 is the one of docs/control.md's tables).
TEST(FlyOnEstimateDesign, DefaultFlightOnTwentySeeds) {
  double sum_new = 0.0, worst_new = 0.0, worst_max = 0.0, sum_old = 0.0;
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    const FlightSummary n = fly(on_estimate(seed, true), "");
    const FlightSummary o = fly(on_estimate(seed, false), "");
    std::printf("figure: seed %2llu: estimate loops rms %.3f m max %.3f m final %.3f m | Table 4-1 loops rms %.3f m "
                "max %.3f m | estimate %.3f m, %.2f deg\n",
                static_cast<unsigned long long>(seed), n.tracking_rms_m, n.tracking_max_m, n.final_error_m,
                o.tracking_rms_m, o.tracking_max_m, n.estimate_position_rmse_m,
                math::rad_to_deg(n.estimate_attitude_rmse_rad));
    EXPECT_LE(n.tracking_rms_m, 0.10) << "seed " << seed;
    EXPECT_LT(n.tracking_max_m, 0.35) << "seed " << seed;
    EXPECT_LT(n.final_error_m, 0.15) << "seed " << seed;
    sum_new += n.tracking_rms_m;
    sum_old += o.tracking_rms_m;
    worst_new = std::max(worst_new, n.tracking_rms_m);
    worst_max = std::max(worst_max, n.tracking_max_m);
  }
  std::printf("figure: seeds 1-20: estimate loops mean rms %.3f m, worst %.3f m, worst max %.3f m | Table 4-1 loops mean "
              "rms %.3f m\n",
              sum_new / 20.0, worst_new, worst_max, sum_old / 20.0);
  EXPECT_LT(sum_new / 20.0, 0.08);
}

// Each part of the design taken out in turn (seeds 1-4): what it buys.
TEST(FlyOnEstimateDesign, EachPartOfTheDesignTakenOut) {
  struct Case {
    const char* name;
    void (*edit)(control::EstimateLoops&);
  };
  const Case cases[] = {
      {"the design", [](control::EstimateLoops&) {}},
      {"without the velocity observer (filter's velocity)",
       [](control::EstimateLoops& l) { l.velocity_observer.bandwidth_rad_s = 0.0; }},
      {"without the disturbance feed-forward", [](control::EstimateLoops& l) { l.disturbance_feedforward = false; }},
      {"with Table 4-1's roll/pitch gains",
       [](control::EstimateLoops& l) {
         l.roll = control::ControllerParams{}.roll;
         l.pitch = control::ControllerParams{}.pitch;
       }},
      {"with Table 4-1's x/y gains",
       [](control::EstimateLoops& l) {
         l.x = control::ControllerParams{}.x;
         l.y = control::ControllerParams{}.y;
       }},
  };
  std::vector<double> rms;
  for (const Case& c : cases) {
    double sum = 0.0, worst = 0.0;
    for (std::uint64_t seed = 1; seed <= 4; ++seed) {
      Scenario s = on_estimate(seed, true);
      c.edit(s.controller_on_estimate.loops);
      const FlightSummary f = fly(s, "");
      sum += f.tracking_rms_m;
      worst = std::max(worst, f.tracking_rms_m);
    }
    std::printf("figure: %-52s seeds 1-4 tracking rms mean %.3f m, worst %.3f m\n", c.name, sum / 4.0, worst);
    rms.push_back(sum / 4.0);
  }
  for (std::size_t i = 1; i < rms.size(); ++i) EXPECT_GT(rms[i], rms[0] * 1.05) << cases[i].name;
}

// Why the x/y pair is critically damped: with zeta = 0.8 (Kd = 2 0.8 w / g, otherwise the same) some
// seeds meet an estimate transient that the less damped loop follows further (seed 6: a tilt error
// of 5...7 deg near the floor at the end of the landing). Seeds 1-40.
TEST(FlyOnEstimateDesign, CriticalDampingAgainstEstimateTransients) {
  double worst[2] = {0.0, 0.0}, mean[2] = {0.0, 0.0}, worst_max[2] = {0.0, 0.0};
  int over[2] = {0, 0};
  for (std::uint64_t seed = 1; seed <= 40; ++seed) {
    for (int k = 0; k < 2; ++k) {
      Scenario s = on_estimate(seed, true);
      if (k == 1) {
        s.controller_on_estimate.loops.x.kd = -2.0 * 0.8 * 2.0 / 9.806;
        s.controller_on_estimate.loops.y.kd = 2.0 * 0.8 * 2.0 / 9.806;
      }
      const FlightSummary f = fly(s, "");
      worst[k] = std::max(worst[k], f.tracking_rms_m);
      worst_max[k] = std::max(worst_max[k], f.tracking_max_m);
      mean[k] += f.tracking_rms_m / 40.0;
      if (f.tracking_rms_m > 0.09) ++over[k];
    }
  }
  for (int k = 0; k < 2; ++k) {
    std::printf("figure: %s, seeds 1-40: tracking rms mean %.3f m, worst %.3f m, %d above 0.09 m; worst max %.3f m\n",
                k == 0 ? "zeta 1 (the design)" : "zeta 0.8", mean[k], worst[k], over[k], worst_max[k]);
  }
  EXPECT_LE(worst[0], 0.09);
  EXPECT_LT(worst_max[0], worst_max[1]);
}

// Control activity of a flight: the tilt command's change per tick, the differential inputs U2, U3,
// the motor saturation; and its tracking.
struct Activity {
  double tilt_step_deg{0.0}, u23_N{0.0}, rms_m{0.0};
  std::uint64_t saturated{0}, ticks{0};
};

Activity measure(const Scenario& s) {
  std::unique_ptr<StateSource> src;
  if (s.fly_on == FlyOn::kEstimate) src = std::make_unique<EstimatorSource>(estimator_source_config(s));
  Simulator sim(s, std::move(src));
  Activity a;
  double last_phi = 0.0, last_theta = 0.0, sq_step = 0.0, sq_u = 0.0, sq_e = 0.0;
  std::uint64_t tracked = 0;
  SimObservers obs;
  obs.command = [&](const CommandRecord& r) {
    if (a.ticks > 0) {
      const double dp = r.output.phi_d - last_phi, dt = r.output.theta_d - last_theta;
      sq_step += dp * dp + dt * dt;
    }
    last_phi = r.output.phi_d;
    last_theta = r.output.theta_d;
    sq_u += r.output.U(1) * r.output.U(1) + r.output.U(2) * r.output.U(2);
    ++a.ticks;
  };
  obs.truth = [&](std::uint64_t time_us, const vehicle::VehicleState& x, const sensors::SampleTruth&) {
    if (time_us < sim.hold_us()) return;
    const double e = (x.position_ned_m - sim.trajectory().sample(math::to_seconds(time_us)).position_ned_m).norm();
    sq_e += e * e;
    ++tracked;
  };
  sim.run(obs);
  a.tilt_step_deg = math::rad_to_deg(std::sqrt(sq_step / (2.0 * static_cast<double>(a.ticks - 1))));
  a.u23_N = std::sqrt(sq_u / (2.0 * static_cast<double>(a.ticks)));
  a.saturated = sim.saturated_ticks();
  a.rms_m = std::sqrt(sq_e / static_cast<double>(tracked));
  return a;
}

void add(Activity& sum, const Activity& a, double weight) {
  sum.tilt_step_deg += a.tilt_step_deg * weight;
  sum.u23_N += a.u23_N * weight;
  sum.rms_m += a.rms_m * weight;
  sum.saturated += a.saturated;
  sum.ticks += a.ticks;
}

// What the design costs (seeds 1-4, default flight).
TEST(FlyOnEstimateDesign, ControlActivity) {
  Activity sum[3];
  for (std::uint64_t seed = 1; seed <= 4; ++seed) {
    Scenario truth = on_estimate(seed, false);
    truth.fly_on = FlyOn::kTruth;
    add(sum[0], measure(truth), 0.25);
    add(sum[1], measure(on_estimate(seed, false)), 0.25);
    add(sum[2], measure(on_estimate(seed, true)), 0.25);
  }
  const char* names[3] = {"Table 4-1 loops on the truth", "Table 4-1 loops on the estimate", "estimate loops"};
  for (int i = 0; i < 3; ++i) {
    std::printf("figure: %-32s seeds 1-4: rms %.3f m; tilt command change per tick rms %.3f deg, U2/U3 rms %.3f N, "
                "motor saturation %llu of %llu ticks\n",
                names[i], sum[i].rms_m, sum[i].tilt_step_deg, sum[i].u23_N,
                static_cast<unsigned long long>(sum[i].saturated), static_cast<unsigned long long>(sum[i].ticks));
  }
  EXPECT_LT(sum[2].saturated, sum[2].ticks / 1000);  // < 0.1 % of the ticks
  EXPECT_LT(sum[2].u23_N, 0.5);
}

// The bandwidths: tracking against activity for the position pole w (zeta 1) and the observer's
// bandwidth w_o around the design's 2 and 6 rad/s (seeds 1-2).
TEST(FlyOnEstimateDesign, BandwidthTradeOff) {
  for (const double w : {1.5, 2.0, 2.5}) {
    for (const double wo : {4.0, 6.0, 8.0}) {
      Activity sum;
      for (std::uint64_t seed = 1; seed <= 2; ++seed) {
        Scenario s = on_estimate(seed, true);
        control::EstimateLoops& l = s.controller_on_estimate.loops;
        l.x.kp = -w * w / 9.806;
        l.x.kd = -2.0 * w / 9.806;
        l.y.kp = -l.x.kp;
        l.y.kd = -l.x.kd;
        l.velocity_observer.bandwidth_rad_s = wo;
        add(sum, measure(s), 0.5);
      }
      std::printf("figure: w %.1f rad/s, w_o %.0f rad/s: seeds 1-2 rms %.3f m; tilt change per tick %.3f deg, U2/U3 rms "
                  "%.3f N, saturation %llu ticks\n",
                  w, wo, sum.rms_m, sum.tilt_step_deg, sum.u23_N, static_cast<unsigned long long>(sum.saturated));
      if (w == 2.0 && wo == 6.0) {
        EXPECT_LE(sum.rms_m, 0.075);
      }
      if (w == 1.5 && wo == 4.0) {
        EXPECT_GT(sum.rms_m, 0.10);  // too slow for the tilt error
      }
    }
  }
}

// Flights other than the default one, on the truth, with Table 4-1 on the estimate and with the
// estimate loops (seeds 1-3): a faster tour, minimum-jerk waypoints (the acceleration feed-forward),
// 90 and 180 deg headings, the simplified vehicle model (no rotor damping), the sigma-point filter.
Scenario variant(const std::string& name, std::uint64_t seed, int design) {
  Scenario s = on_estimate(seed, design == 2);
  if (design == 0) s.fly_on = FlyOn::kTruth;
  if (name == "fast") {
    for (auto& w : s.waypoints) w.t_s *= 0.5;
    s.duration_s = 32.0;
  } else if (name == "minimum_jerk") {
    s.trajectory_mode = control::TrajectoryMode::kMinimumJerk;
  } else if (name == "headings") {
    s.initial.position_ned_m = {2.0, 2.0, -0.3};
    const double d = 3.14159265358979323846 / 180.0;
    s.waypoints = {{0, {2, 2, -0.3}, 0},          {5, {2, 2, -1.5}, 0},         {15, {2, 2, -1.5}, 90 * d},
                   {25, {3, 2, -1.5}, 90 * d},    {35, {3, 3, -1.5}, 180 * d},  {45, {2, 3, -1.5}, -90 * d},
                   {55, {2, 2, -1.0}, 0}};
  } else if (name == "simplified") {
    s.vehicle.fidelity = vehicle::ModelFidelity::kSimplified;
  } else if (name == "ukf") {
    s.estimator.engine = estimation::FilterEngine::kUkf;
  }
  return s;
}

TEST(FlyOnEstimateDesign, OtherFlights) {
  for (const char* name : {"fast", "minimum_jerk", "headings", "simplified", "ukf"}) {
    double rms[3] = {0, 0, 0}, max[3] = {0, 0, 0};
    for (int design = 0; design < 3; ++design) {
      for (std::uint64_t seed = 1; seed <= 3; ++seed) {
        const FlightSummary f = fly(variant(name, seed, design), "");
        rms[design] += f.tracking_rms_m / 3.0;
        max[design] = std::max(max[design], f.tracking_max_m);
      }
    }
    std::printf("figure: %-12s seeds 1-3 mean rms / worst max: truth-flown %.3f / %.3f m | Table 4-1 loops on the "
                "estimate %.3f / %.3f m | estimate loops %.3f / %.3f m\n",
                name, rms[0], max[0], rms[1], max[1], rms[2], max[2]);
    EXPECT_LT(rms[2], 0.10) << name;
    EXPECT_LT(rms[2], 0.3 * rms[1]) << name;
  }
  // The faster tour on minimum-jerk waypoints (peak 0.25 m/s^2): the acceleration feed-forward.
  double with = 0.0, without = 0.0;
  for (std::uint64_t seed = 1; seed <= 3; ++seed) {
    Scenario s = variant("fast", seed, 2);
    s.trajectory_mode = control::TrajectoryMode::kMinimumJerk;
    with += fly(s, "").tracking_rms_m;
    s.controller_on_estimate.loops.acceleration_feedforward = false;
    without += fly(s, "").tracking_rms_m;
  }
  std::printf("figure: fast minimum-jerk tour, seeds 1-3 mean rms: with the acceleration feed-forward %.3f m, without "
              "%.3f m\n",
              with / 3.0, without / 3.0);
  EXPECT_LT(with, 0.95 * without);
}

// Why the roll/pitch gains stop at 1.2 / 0.4 / 0.4: 2 / 0.6 / 0.4 flies the complete model no better
// and, on the simplified model (no rotor damping, docs/model.md), oscillates until the estimate
// leaves the room (seeds 1-2).
TEST(FlyOnEstimateDesign, SimplifiedModelNeedsTheInnerLoopDamping) {
  for (const bool simplified : {false, true}) {
    double rms[2] = {0.0, 0.0};
    int stopped[2] = {0, 0};
    for (std::uint64_t seed = 1; seed <= 2; ++seed) {
      for (int k = 0; k < 2; ++k) {
        Scenario s = on_estimate(seed, true);
        if (simplified) s.vehicle.fidelity = vehicle::ModelFidelity::kSimplified;
        if (k == 1) {
          for (control::PidParams* p : {&s.controller_on_estimate.loops.roll, &s.controller_on_estimate.loops.pitch}) {
            p->kp = 2.0;
            p->ki = 0.6;
            p->kd = 0.4;
          }
        }
        try {
          rms[k] += fly(s, "").tracking_rms_m;
        } catch (const EstimatorDiverged&) {
          ++stopped[k];
        }
      }
    }
    const double mean0 = rms[0] / 2.0;
    const double mean1 = stopped[1] == 2 ? 0.0 : rms[1] / (2.0 - stopped[1]);
    std::printf("figure: %s model, seeds 1-2: roll/pitch 1.2/0.4/0.4 (the design) rms %.3f m, %d stopped | 2/0.6/0.4 "
                "rms %.3f m (of those completed), %d stopped\n",
                simplified ? "simplified" : "complete", mean0, stopped[0], mean1, stopped[1]);
    EXPECT_EQ(stopped[0], 0);
    EXPECT_LE(mean0, 0.085);
    if (simplified) {
      EXPECT_EQ(stopped[1], 2);
    } else {
      EXPECT_GT(mean1, 0.95 * mean0);  // no better on the complete model
    }
  }
}

// X1 and Y1 read 9 m (outside the 4-m room) for 0.4 s at one of 8 start times; the supervisor
// resets the filter while the readings go on. Per loop set: how long after the fault's start the
// in-loop position is first flagged invalid (the controller stops flying on it: what the run's stop
// was before the validity flags; since then the supervised flight runs on), and the furthest the
// vehicle got from its reference until then. What the vehicle does after the flag is the hold's
// (docs/reliability.md, "Validity and the verdict").
TEST(FlyOnEstimateDesign, SupervisedOutOfRoomFaults) {
  double mean_worst[2] = {0.0, 0.0};
  for (const bool loops : {false, true}) {
    int flown_through = 0;
    double worst_m = 0.0, sum_m = 0.0;
    std::string flags;
    for (const double start_s : {3.0, 4.0, 4.5, 5.0, 5.5, 6.0, 7.0, 9.0}) {
      Scenario s = on_estimate(1, loops);
      s.duration_s = 14.0;
      s.estimator.faults.supervisor.enabled = true;
      sensors::Fault ir;
      ir.type = sensors::FaultType::kIrOutOfRange;
      ir.start_s = start_s;
      ir.duration_s = 0.4;
      ir.value_m = 9.0;
      for (const int sensor : {0, 2}) {  // X1, Y1
        ir.ir_sensor = sensor;
        s.faults.faults.push_back(ir);
      }
      auto source = std::make_unique<EstimatorSource>(estimator_source_config(s));
      const std::uint64_t fault_us = source->hold_us() + math::to_microseconds(start_s);
      std::optional<std::uint64_t> flagged_us;
      source->set_step_observer([&](const EstimatorStep& step) {
        if (flagged_us || step.row == nullptr || step.time_us < fault_us) return;
        if (step.row->cells()[step.row->schema().validity_offset()] != 1.0) flagged_us = step.time_us;  // position_valid
      });
      Simulator sim(s, std::move(source));
      double far_m = 0.0;
      SimObservers obs;
      obs.truth = [&](std::uint64_t time_us, const vehicle::VehicleState& x, const sensors::SampleTruth&) {
        if (flagged_us) return;
        const double t = math::to_seconds(time_us);
        far_m = std::max(far_m, (x.position_ned_m - sim.trajectory().sample(t).position_ned_m).norm());
      };
      sim.run(obs);
      char buf[32];
      if (flagged_us) {
        std::snprintf(buf, sizeof buf, " %.2f", math::to_seconds(*flagged_us - fault_us));
      } else {
        ++flown_through;
        std::snprintf(buf, sizeof buf, " -");
      }
      flags += buf;
      worst_m = std::max(worst_m, far_m);
      sum_m += far_m / 8.0;
    }
    std::printf("figure: %s, supervised 9-m X1/Y1 fault at 8 start times: %d never flagged; position flagged invalid "
                "this long after the fault's start [s]:%s; vehicle from its reference until then: mean worst %.2f m, "
                "worst %.2f m\n",
                loops ? "estimate loops" : "Table 4-1 loops", flown_through, flags.c_str(), sum_m, worst_m);
    mean_worst[loops ? 1 : 0] = sum_m;
  }
  // Neither loop set makes this fault survivable (the estimate is dragged out again), but the
  // estimate loops do not follow the wrong estimate further than Table 4-1's do.
  EXPECT_LT(mean_worst[1], mean_worst[0]);
}

// The IR plausibility range (estimator.faults.ir_max_m: 5.5, the Sharp sensors' range) refuses the
// same readings: every flight completes and the estimate loops track as without the fault.
TEST(FlyOnEstimateDesign, OutOfRoomFaultsRejectedByThePlausibilityRange) {
  double worst_rms = 0.0, worst_est = 0.0;
  for (const double start_s : {3.0, 4.0, 4.5, 5.0, 5.5, 6.0, 7.0, 9.0}) {
    Scenario s = on_estimate(1, true);
    s.estimator.faults.ir_max_m = 5.5;
    sensors::Fault ir;
    ir.type = sensors::FaultType::kIrOutOfRange;
    ir.start_s = start_s;
    ir.duration_s = 0.4;
    ir.value_m = 9.0;
    for (const int sensor : {0, 2}) {
      ir.ir_sensor = sensor;
      s.faults.faults.push_back(ir);
    }
    const FlightSummary f = fly(s, "");
    EXPECT_GT(f.estimate_faults.ir_out_of_range, 20u);
    worst_rms = std::max(worst_rms, f.tracking_rms_m);
    worst_est = std::max(worst_est, f.estimate_position_max_m);
  }
  std::printf("figure: estimate loops, 9-m X1/Y1 fault refused by ir_max_m 5.5 at 8 start times: all complete, "
              "tracking rms <= %.3f m, estimate error <= %.3f m\n",
              worst_rms, worst_est);
  EXPECT_LE(worst_rms, 0.10);
  EXPECT_LT(worst_est, 0.2);
}

}  // namespace
}  // namespace quadnav::sim
