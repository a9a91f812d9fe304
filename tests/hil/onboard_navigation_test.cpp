// The flight computer navigating on its own (issue 16 items 3 and 4): the default tour flown by
// the onboard navigation filter and position control (onboard/navigator.hpp) in the simulator in
// the loop, from the simulated sensors through the ADC model (hil::OnboardFlight).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <array>
#include <vector>

#include <Eigen/Core>

#include "quadnav/hil/onboard_tour.hpp"
#include "quadnav/math/statistics.hpp"
#include "quadnav/math/time.hpp"
#include "quadnav/sim/scenario.hpp"

namespace quadnav::hil {
namespace {

// One run of the tour: its scores (hil::TourScorer, as `quadnav simulate --fly-on onboard`
// reports them) and the navigation task's overruns.
struct TourResult {
  TourScorer scores;
  std::uint16_t overruns{0};
};

TourResult fly_tour(std::uint64_t seed) {
  sim::Scenario scenario = sim::default_scenario();
  scenario.seed = seed;
  const OnboardFlightConfig config = onboard_flight_config(scenario);
  OnboardFlight flight(config);
  TourScorer scorer(config);
  OnboardObservers obs;
  obs.physics = [&](std::uint64_t t_us, const vehicle::VehicleState& x) { scorer.on_physics(t_us, x); };
  obs.nav = [&](const OnboardNavRecord& r) { scorer.on_nav(r); };
  flight.run(obs);
  return {scorer, flight.navigator()->overruns};
}

double mean(const std::vector<double>& v) {
  double s = 0.0;
  for (double x : v) s += x;
  return s / static_cast<double>(v.size());
}

// Item 4's target: the default tour on 20 seeds, each tracked to 0.15 m RMS or better, inside the
// room throughout, every navigation step done within its period, and the estimate's NEES (15
// states, against the truth) inside the 99 % band of a 20-run average at nearly every step.
TEST(OnboardNavigation, DefaultTourOnTwentySeedsTracksWithinFifteenCentimetresWithAConsistentEstimate) {
  constexpr int kRuns = 20;
  std::vector<TourResult> runs;
  for (std::uint64_t seed = 1; seed <= kRuns; ++seed) runs.push_back(fly_tour(seed));
  double worst_rms = 0.0;
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const TourScorer& r = runs[i].scores;
    SCOPED_TRACE("seed " + std::to_string(i + 1));
    EXPECT_LE(r.tracking_rms_m(), 0.15);
    EXPECT_LE(r.tracking_max_m(), 0.35);
    EXPECT_GT(r.min_wall_distance_m(), 0.1);  // the lowest point is the start, 0.3 m over the floor
    EXPECT_LE(r.position_rmse_m(), 0.05);
    EXPECT_EQ(runs[i].overruns, 0);
    EXPECT_EQ(r.steps(), runs.front().scores.steps());
    worst_rms = std::max(worst_rms, r.tracking_rms_m());
  }
  const math::Interval band = math::chi2_average_interval(0.99, 15, kRuns);
  const std::size_t steps = runs.front().scores.steps();
  std::size_t inside = 0;
  std::vector<double> all;
  for (std::size_t k = 0; k < steps; ++k) {
    double s = 0.0;
    for (const TourResult& r : runs) s += r.scores.nees()[k];
    const double avg = s / kRuns;
    all.push_back(avg);
    if (avg >= band.lower && avg <= band.upper) ++inside;
  }
  const double fraction = static_cast<double>(inside) / static_cast<double>(steps);
  double block[5] = {0, 0, 0, 0, 0};  // the mean NEES of each 3-state block (3 if consistent)
  for (const TourResult& r : runs) {
    for (std::size_t i = 0; i < 5; ++i) block[i] += r.scores.block_nees_sum()[i] / static_cast<double>(steps * kRuns);
  }
  double est = 0.0;
  for (const TourResult& r : runs) est += r.scores.position_rmse_m() / kRuns;
  std::printf("per block (p, v, lambda_A, theta, lambda_g): %.2f %.2f %.2f %.2f %.2f; estimate position RMSE, "
              "mean over the runs: %.4f m\n",
              block[0], block[1], block[2], block[3], block[4], est);
  std::printf("20 seeds: worst tracking RMS %.4f m; NEES (15) averaged over the runs: mean %.2f, "
              "%.1f %% of %zu steps inside [%.2f, %.2f]\n",
              worst_rms, mean(all), 100.0 * fraction, steps, band.lower, band.upper);
  EXPECT_GE(fraction, 0.90);
  EXPECT_GT(mean(all), band.lower);
  EXPECT_LT(mean(all), band.upper);
}

}  // namespace
}  // namespace quadnav::hil
