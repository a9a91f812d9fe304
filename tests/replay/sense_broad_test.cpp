// `quadnav sense` on the semi-real BROAD trials (issue 15 item 6): the rangers of
// configs/sense-broad-ranges.yaml sensed along each trial's optical reference agree in distribution
// with the ranges the data set was made with (the same geometry and noise, another draw): per
// ranger about as many readings, and against the given reading nearest in time (at most half a
// 70-Hz period away) a mean difference within the noise and a spread of sqrt(2) x 0.1 m, two
// independent 0.1-m noises.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "quadnav/records/reference.hpp"
#include "quadnav/records/sensors_csv.hpp"
#include "quadnav/sensors/sense.hpp"
#include "quadnav/sim/scenario.hpp"

namespace quadnav::replay {
namespace {

struct Column {
  std::vector<std::uint64_t> t;
  std::vector<double> v;
};

Column column(const records::SensorLog& log, std::size_t s) {
  Column c;
  for (const records::SensorSample& r : log.rows) {
    if (!r.ir_m[s]) continue;
    c.t.push_back(r.time_us);
    c.v.push_back(*r.ir_m[s]);
  }
  return c;
}

TEST(SenseBroad, RangesAlongTheOpticalReferenceMatchTheDataSetsInDistribution) {
  const std::filesystem::path dir = std::filesystem::path(QUADNAV_DATA_DIR) / "broad-ranges";
  if (!std::filesystem::exists(dir)) GTEST_SKIP() << "data folder " << dir << " not found";
  const sim::SensorSetup setup = sim::load_sensor_setup(std::string(QUADNAV_SOURCE_DIR) + "/configs/sense-broad-ranges.yaml");
  ASSERT_TRUE(setup.room.has_value());
  EXPECT_EQ(setup.room->z_room_m, 3.0);
  sensors::SenseConfig cfg;
  cfg.sensors = setup.sensors;
  cfg.seed = setup.seed;
  for (const char* trial : {"10_undisturbed_slow_translation_A", "16_undisturbed_fast_translation_B"}) {
    const records::ReferenceLog ref = records::read_reference_log((dir / (std::string(trial) + ".reference.csv")).string());
    const records::SensorLog log = records::read_sensor_log((dir / (std::string(trial) + ".sensors.csv")).string());
    const sensors::SenseResult out = sensors::sense_along(ref, cfg, &log, nullptr);
    ASSERT_EQ(out.log.rows.size(), log.rows.size());
    for (std::size_t s = 0; s < 6; ++s) {
      const Column given = column(log, s), sensed = column(out.log, s);
      ASSERT_GT(given.v.size(), 5000u) << trial << " sensor " << s;
      ASSERT_TRUE(out.counts[s].has_value());
      EXPECT_EQ(out.counts[s]->replaced, given.v.size());
      // About as many readings: the same rate, range gates and optical gaps.
      const double ratio = static_cast<double>(sensed.v.size()) / static_cast<double>(given.v.size());
      EXPECT_NEAR(ratio, 1.0, 0.02) << trial << " sensor " << s;
      double sum = 0.0, sum_sq = 0.0;
      std::size_t n = 0;
      for (std::size_t k = 0; k < sensed.t.size(); ++k) {
        const auto it = std::lower_bound(given.t.begin(), given.t.end(), sensed.t[k]);
        std::size_t best = given.t.size();
        std::uint64_t best_dt = 7'143;  // half a 70-Hz period
        for (auto j = it == given.t.begin() ? it : it - 1; j != given.t.end() && j <= it; ++j) {
          const std::uint64_t dt = *j > sensed.t[k] ? *j - sensed.t[k] : sensed.t[k] - *j;
          if (dt <= best_dt) {
            best_dt = dt;
            best = static_cast<std::size_t>(j - given.t.begin());
          }
        }
        if (best == given.t.size()) continue;
        const double d = sensed.v[k] - given.v[best];
        sum += d;
        sum_sq += d * d;
        ++n;
      }
      ASSERT_GT(n, sensed.v.size() * 9 / 10) << trial << " sensor " << s;
      const double mean = sum / static_cast<double>(n);
      const double sigma = std::sqrt(sum_sq / static_cast<double>(n) - mean * mean);
      std::printf("[ sense    ] %.2s %s: %zu readings (data set %zu), vs nearest: mean %+.4f m, sigma %.4f m (n %zu)\n",
                  trial, records::ir_column_stem(s).c_str(), sensed.v.size(), given.v.size(), mean, sigma, n);
      // Within 4 standard errors of zero (the fast trial moves up to ~1 m/s: half a period apart
      // is 7 mm at most) and sqrt(2) x 0.1 m within 5 %.
      EXPECT_LT(std::abs(mean), 4.0 * 0.1414 / std::sqrt(static_cast<double>(n)) + 0.002) << trial << " sensor " << s;
      EXPECT_NEAR(sigma, std::sqrt(2.0) * 0.1, 0.05 * std::sqrt(2.0) * 0.1) << trial << " sensor " << s;
    }
  }
}

}  // namespace
}  // namespace quadnav::replay
