// IR preprocessing (9-1-4) against brute force, and its effect on an interference-laden signal
// (5-4-1): the measured error reduction factor.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <numbers>
#include <vector>

#include "helpers.hpp"
#include "quadnav/calibration/calibrate.hpp"
#include "quadnav/calibration/ir_signal.hpp"

namespace quadnav::calibration {
namespace {

TEST(CalibrationIrSignal, RunningMaxAndMedianMatchBruteForce) {
  Generator gen(21);
  for (int n : {1, 2, 3, 5, 8}) {
    for (int m : {1, 2, 4, 5}) {
      RunningMax rmax(n);
      RunningMedian rmed(m);
      std::vector<double> xs;
      for (int i = 0; i < 400; ++i) {
        // Many ties (integer counts), as the ADC gives.
        const double x = std::floor(20.0 * math::uniform01(gen));
        xs.push_back(x);
        const std::optional<double> got_max = rmax.push(x);
        const std::optional<double> got_med = rmed.push(x);
        const auto sz = xs.size();
        if (sz < static_cast<std::size_t>(n)) {
          ASSERT_FALSE(got_max.has_value());
        } else {
          const double want = *std::max_element(xs.end() - n, xs.end());
          ASSERT_EQ(*got_max, want) << "n=" << n << " i=" << i;
        }
        if (sz < static_cast<std::size_t>(m)) {
          ASSERT_FALSE(got_med.has_value());
        } else {
          std::vector<double> w(xs.end() - m, xs.end());
          std::sort(w.begin(), w.end());
          const double want = (m % 2 == 1) ? w[static_cast<std::size_t>(m / 2)]
                                           : 0.5 * (w[static_cast<std::size_t>(m / 2 - 1)] + w[static_cast<std::size_t>(m / 2)]);
          ASSERT_EQ(*got_med, want) << "m=" << m << " i=" << i;
        }
      }
      rmax.reset();
      rmed.reset();
      EXPECT_FALSE(rmax.push(1.0).has_value() && n > 1);
      EXPECT_FALSE(rmed.push(1.0).has_value() && m > 1);
    }
  }
  EXPECT_THROW(RunningMax(0), std::invalid_argument);
  EXPECT_THROW(RunningMedian(0), std::invalid_argument);
}

struct IrErrors {
  double raw_rms_m{0.0};
  double pre_rms_m{0.0};
  double clean_raw_rms_m{0.0};  // the same sensor without interference, no preprocessing
  std::size_t interfered{0};
  std::size_t samples{0};
};

// 120 s of downlink samples of one sensor watching a wall that moves slowly (8 s period).
IrErrors run_interference(const IrTypeParams& type, double mid_m, double amp_m, int n, int m, std::uint64_t seed) {
  IrInterferenceConfig cfg;
  cfg.update_rate_hz = type.update_rate_hz;
  IrInterferenceConfig clean_cfg = cfg;
  clean_cfg.p_start = 0.0;
  IrRawSimulator sim(type.curve, cfg);
  IrRawSimulator clean(type.curve, clean_cfg);
  IrPreprocessor pre(n, m);
  Generator gen(seed);
  Generator gen_clean(seed);
  IrErrors e;
  double s_raw = 0.0;
  double s_pre = 0.0;
  double s_clean = 0.0;
  const std::int64_t packs = static_cast<std::int64_t>(120.0 * test::kDownlinkHz);
  for (std::int64_t k = 0; k < packs; ++k) {
    const std::int64_t t = test::pack_time_us(k);
    const double truth = mid_m + amp_m * std::sin(2.0 * std::numbers::pi * static_cast<double>(t) * 1e-6 / 8.0);
    const IrRawSimulator::Output o = sim.sample(t, truth, gen);
    const IrRawSimulator::Output oc = clean.sample(t, truth, gen_clean);
    const std::optional<double> p = pre.push(o.counts.value);
    if (k < 50) continue;  // windows filling
    e.interfered += o.interfered ? 1U : 0U;
    ++e.samples;
    const double d_raw = *ir_counts_to_distance(type.curve, o.counts.value);  // (9-1) on the raw counts
    const double d_clean = *ir_counts_to_distance(type.curve, oc.counts.value);
    const double d_pre = *ir_counts_to_distance(type.curve, *p);
    s_raw += (d_raw - truth) * (d_raw - truth);
    s_clean += (d_clean - truth) * (d_clean - truth);
    s_pre += (d_pre - truth) * (d_pre - truth);
  }
  const double nn = static_cast<double>(e.samples);
  e.raw_rms_m = std::sqrt(s_raw / nn);
  e.pre_rms_m = std::sqrt(s_pre / nn);
  e.clean_raw_rms_m = std::sqrt(s_clean / nn);
  return e;
}

TEST(CalibrationIrSignal, PreprocessingLowersTheErrorOfAnInterferenceLadenSignal) {
  const IrCalibration ir;
  struct Case {
    const char* name;
    IrTypeParams type;
    double mid;
    double amp;
  };
  const Case cases[] = {{"GP2Y0A700K0F (70 Hz), 1.6..3.2 m", ir.types[1], 2.4, 0.8},
                        {"GP2Y0A02YK (26 Hz), 0.3..0.9 m", ir.types[0], 0.6, 0.3}};
  for (const Case& c : cases) {
    const IrErrors e = run_interference(c.type, c.mid, c.amp, c.type.max_window, c.type.median_window, 31);
    const double factor = e.raw_rms_m / e.pre_rms_m;
    std::cout << "[ IR error ] " << c.name << ": " << e.interfered << " of " << e.samples
              << " samples interfered; RMS error raw " << e.raw_rms_m << " m, preprocessed (n=" << c.type.max_window
              << ", m=" << c.type.median_window << ") " << e.pre_rms_m << " m, factor " << factor
              << "; clean signal without preprocessing " << e.clean_raw_rms_m << " m\n";
    ::testing::Test::RecordProperty(std::string("factor_") + (c.type.update_rate_hz > 50 ? "700k0f" : "02yk"),
                                    std::to_string(factor));
    EXPECT_GT(e.interfered, e.samples / 20);  // the signal really is interference-laden
    EXPECT_GT(factor, 5.0);
    // What is left is of the order of the clean noise, not of the interference.
    EXPECT_LT(e.pre_rms_m, 2.0 * e.clean_raw_rms_m + 0.01);
  }
}

TEST(CalibrationIrSignal, TableOfWindowSizes) {
  // Not a pass/fail of its own beyond sanity: prints the error for other n, m (docs/calibration.md).
  const IrCalibration ir;
  for (int t = 0; t < 2; ++t) {
    const IrTypeParams& type = ir.types[static_cast<std::size_t>(t)];
    const double mid = t == 0 ? 0.6 : 2.4;
    const double amp = t == 0 ? 0.3 : 0.8;
    std::cout << "[ IR n x m ] " << ir_type_name(static_cast<IrType>(t)) << " RMS error [m]:";
    double best = 1e9;
    double none = 0.0;
    for (int n : {1, 2, 3, 4, 5, 6, 7, 9}) {
      for (int m : {1, 3, 5, 7, 9}) {
        const IrErrors e = run_interference(type, mid, amp, n, m, 32);
        if (n == 1 && m == 1) none = e.pre_rms_m;
        best = std::min(best, e.pre_rms_m);
        std::cout << " n" << n << "m" << m << "=" << e.pre_rms_m;
      }
    }
    std::cout << "\n";
    EXPECT_LT(best, none);
  }
}

// The running maximum reads short: it picks the highest of several noisy counts. Measured on a
// still wall without interference, for the default windows: about -1 sigma of the range noise.
TEST(CalibrationIrSignal, TheMaximumFilterReadsShortByAboutOneSigmaOfTheRangeNoise) {
  const IrCalibration ir;
  for (int k = 0; k < kIrTypeCount; ++k) {
    const IrTypeParams& t = ir.types[static_cast<std::size_t>(k)];
    const double d0 = k == 0 ? 0.6 : 2.4;
    for (double sigma : {0.02, 0.1}) {
      IrInterferenceConfig cfg;
      cfg.update_rate_hz = t.update_rate_hz;
      cfg.range_noise_sigma_m = sigma;
      cfg.p_start = 0.0;
      cfg.p_continue = 0.0;
      IrRawSimulator sim(t.curve, cfg);
      IrPreprocessor pre(t.max_window, t.median_window);
      Generator gen(51);
      double sum_pre = 0.0;
      double sum_raw = 0.0;
      int n = 0;
      for (int i = 0; i < 30000; ++i) {
        const IrRawSimulator::Output o = sim.sample(test::pack_time_us(i), d0, gen);
        const std::optional<double> p = pre.push(o.counts.value);
        if (i < 50) continue;
        sum_pre += *ir_counts_to_distance(t.curve, *p) - d0;
        sum_raw += *ir_counts_to_distance(t.curve, o.counts.value) - d0;
        ++n;
      }
      const double bias_pre = sum_pre / n;
      const double bias_raw = sum_raw / n;
      std::cout << "[ IR bias ] " << ir_type_name(static_cast<IrType>(k)) << " sigma " << sigma << " m: preprocessed "
                << bias_pre << " m (" << bias_pre / sigma << " sigma), raw " << bias_raw << " m\n";
      EXPECT_LT(bias_pre, -0.5 * sigma);
      EXPECT_GT(bias_pre, -1.3 * sigma);
      EXPECT_LT(std::fabs(bias_raw), 0.1 * sigma);
    }
  }
}

TEST(CalibrationIrSignal, BiasCorrectionShiftsEveryCalibratedRange) {
  CalibrationConfig cfg;
  cfg.static_segment.mode = StaticMode::kNone;
  cfg.ir.downward_pair = false;
  cfg.ir.channel_type[5] = IrType::kGp2y0a700k0f;
  RawLog log;
  for (int k = 0; k < 40; ++k) {
    SiSample si;
    for (auto& d : si.ir_distance_m) d = 2.0;
    log.samples.push_back(test::raw_sample(test::pack_time_us(k), to_raw_counts(si, cfg)));
  }
  const CalibrationResult plain = calibrate(log, cfg);
  cfg.ir.types[1].bias_correction_m = 0.07;
  const CalibrationResult shifted = calibrate(log, cfg);
  ASSERT_EQ(plain.rows.size(), shifted.rows.size());
  ASSERT_FALSE(plain.rows.empty());
  for (std::size_t i = 0; i < plain.rows.size(); ++i) {
    for (std::size_t c = 0; c < 6; ++c) {
      EXPECT_NEAR(test::cells(shifted.rows[i])[test::kIrX1Col + c] - test::cells(plain.rows[i])[test::kIrX1Col + c], 0.07, 1e-12);
    }
  }
}

TEST(CalibrationIrSignal, InterferenceReadsALongerRangeAtTheSensorsOwnRate) {
  IrCurve curve = IrCalibration{}.types[1].curve;
  IrInterferenceConfig cfg;
  cfg.update_rate_hz = 70.0;
  cfg.adc_noise_sigma_counts = 0.0;
  cfg.range_noise_sigma_m = 0.0;
  cfg.p_start = 0.3;
  IrRawSimulator sim(curve, cfg);
  Generator gen(41);
  const int clean = ir_distance_to_counts(curve, 2.0).value;
  int previous = -1;
  int changes = 0;
  int interfered = 0;
  const int packs = 10081;  // 100 s
  for (int k = 0; k < packs; ++k) {
    const IrRawSimulator::Output o = sim.sample(test::pack_time_us(k), 2.0, gen);
    if (o.interfered) {
      ++interfered;
      EXPECT_LT(o.counts.value, clean);  // lower count = longer range: the max filter removes it
      EXPECT_GE(o.counts.value, static_cast<int>(0.2 * clean) - 1);
    } else {
      EXPECT_EQ(o.counts.value, clean);
    }
    if (o.counts.value != previous) ++changes;
    previous = o.counts.value;
  }
  EXPECT_GT(interfered, packs / 10);
  // The held output can only change at an update: at most 70 changes a second.
  EXPECT_LE(changes, 70 * 100 + 1);
}

TEST(CalibrationIrSignal, SameSeedSameStreamOtherSeedOtherStream) {
  const IrCurve curve = IrCalibration{}.types[0].curve;
  IrInterferenceConfig cfg;
  cfg.update_rate_hz = 26.0;
  auto run = [&](std::uint64_t seed) {
    IrRawSimulator sim(curve, cfg);
    Generator gen(seed);
    std::vector<std::int32_t> v;
    for (int k = 0; k < 3000; ++k) v.push_back(sim.sample(test::pack_time_us(k), 0.5 + 0.1 * std::sin(k * 0.01), gen).counts.value);
    return v;
  };
  EXPECT_EQ(run(7), run(7));
  EXPECT_NE(run(7), run(8));
  // The normal sampler itself: mean 0, variance 1 within sampling error.
  Generator gen(9);
  double s = 0.0;
  double s2 = 0.0;
  const int n = 200000;
  for (int i = 0; i < n; ++i) {
    const double x = math::standard_normal(gen);
    s += x;
    s2 += x * x;
  }
  EXPECT_NEAR(s / n, 0.0, 0.01);
  EXPECT_NEAR(s2 / n, 1.0, 0.01);
}

}  // namespace
}  // namespace quadnav::calibration
