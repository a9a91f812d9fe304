// The fitting commands recover the calibration constants of simulated data (fit.hpp).

#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <numbers>
#include <vector>

#include "helpers.hpp"
#include "quadnav/calibration/adc.hpp"
#include "quadnav/calibration/calibrate.hpp"
#include "quadnav/calibration/fit.hpp"
#include "quadnav/calibration/ir_signal.hpp"
#include "quadnav/io/csv.hpp"
#include "quadnav/io/error.hpp"
#include "quadnav/math/room.hpp"
#include "quadnav/math/rotation.hpp"

namespace quadnav::calibration {
namespace {

double rel_err(double got, double want) { return std::fabs(got - want) / std::fabs(want); }

// A lab calibration: the sensor in front of a board at `distances` metres, `per_distance` ADC
// readings at each (noise in counts: the distance is set with a tape measure).
std::vector<IrPair> ir_lab_pairs(const IrTypeParams& t, int distances, int per_distance, double noise_counts,
                                 std::uint64_t seed) {
  Generator gen(seed);
  std::vector<IrPair> pairs;
  for (int i = 0; i < distances; ++i) {
    const double d = t.min_range_m + (t.max_range_m - t.min_range_m) * i / (distances - 1.0);
    const double clean = t.curve.a_count_m / (d - t.curve.b_m);  // inverse of (9-1)
    for (int j = 0; j < per_distance; ++j) {
      pairs.push_back({std::nearbyint(clean + noise_counts * math::standard_normal(gen)), d, 0});
    }
  }
  return pairs;
}

TEST(CalibrationFit, IrCurveRecoveredWithinOnePercent) {
  const IrCalibration ir;
  for (int k = 0; k < kIrTypeCount; ++k) {
    const IrTypeParams& t = ir.types[static_cast<std::size_t>(k)];
    // 15 distances x 1000 readings (10 s at the downlink rate each), 1 count of ADC noise.
    const std::vector<IrPair> pairs = ir_lab_pairs(t, 15, 1000, 1.0, 100 + static_cast<std::uint64_t>(k));
    const char* names[] = {" plain linear 1/IR (thesis): ", " weighted linear 1/IR: ", " nonlinear counts: "};
    double eb_plain = 0.0;
    double eb_weighted = 0.0;
    for (IrFitMethod method :
         {IrFitMethod::kLinearInverse, IrFitMethod::kWeightedLinearInverse, IrFitMethod::kNonlinearCounts}) {
      const IrFitResult r = fit_ir_curve(pairs, method);
      const double ea = rel_err(r.curve.a_count_m, t.curve.a_count_m);
      const double eb = rel_err(r.curve.b_m, t.curve.b_m);
      std::cout << "[ IR fit ] " << ir_type_name(static_cast<IrType>(k)) << names[static_cast<int>(method)] << "a "
                << r.curve.a_count_m << " (" << 100.0 * ea << " %), b " << r.curve.b_m << " (" << 100.0 * eb
                << " %), rms residual " << r.rms_residual_m << " m / " << r.rms_residual_counts << " counts\n";
      EXPECT_LT(ea, 0.01);
      if (method == IrFitMethod::kLinearInverse) {
        eb_plain = eb;  // biased by the noise on 1/IR: only looser (docs/calibration.md)
        EXPECT_LT(eb, 0.10);
      } else {
        EXPECT_LT(eb, 0.01);
      }
      if (method == IrFitMethod::kWeightedLinearInverse) eb_weighted = eb;
      EXPECT_EQ(r.pairs, pairs.size());
      // The residual is the noise: 1 count plus the rounding (1/12 count^2).
      EXPECT_NEAR(r.rms_residual_counts, std::sqrt(1.0 + 1.0 / 12.0), 0.1);
      EXPECT_GT(r.max_abs_residual_m, r.rms_residual_m);
    }
    EXPECT_LT(eb_weighted, eb_plain);
  }
}

TEST(CalibrationFit, IrCurveJacobianMatchesNumericalDifferentiation) {
  Generator gen(151);
  for (int i = 0; i < 200; ++i) {
    const IrCurve c{100.0 + 900.0 * math::uniform01(gen), -0.1 + 0.1 * math::uniform01(gen)};
    const double d = 0.15 + 5.0 * math::uniform01(gen);
    const Eigen::Vector2d J = ir_counts_jacobian(c, d);
    auto ir = [d](double a, double b) { return a / (d - b); };
    const double ha = 1e-6 * c.a_count_m;
    const double hb = 1e-7;
    const double num_a = (ir(c.a_count_m + ha, c.b_m) - ir(c.a_count_m - ha, c.b_m)) / (2.0 * ha);
    const double num_b = (ir(c.a_count_m, c.b_m + hb) - ir(c.a_count_m, c.b_m - hb)) / (2.0 * hb);
    EXPECT_NEAR(J(0), num_a, 1e-7 * std::fabs(num_a));
    EXPECT_NEAR(J(1), num_b, 1e-6 * std::fabs(num_b));
  }
}

TEST(CalibrationFit, IrFitRejectsDegenerateInput) {
  std::vector<IrPair> two{{400, 1.0, 3}, {300, 2.0, 4}};
  EXPECT_THROW((void)fit_ir_curve(two), io::InputError);
  std::vector<IrPair> zero{{400, 1.0, 3}, {0, 2.0, 7}, {200, 3.0, 8}};
  try {
    (void)fit_ir_curve(zero);
    FAIL();
  } catch (const io::InputError& e) {
    EXPECT_EQ(e.line(), 7U);
    EXPECT_EQ(e.key(), "raw_counts");
  }
  std::vector<IrPair> one_distance{{400, 1.0, 0}, {401, 1.0, 0}, {399, 1.0, 0}};
  EXPECT_THROW((void)fit_ir_curve(one_distance), io::InputError);
  // From a table, with the column names of the fit command.
  const io::CsvTable t = io::parse_csv("distance_m,raw_counts\n1.0,890\n2.0,451\n,300\n3.0,301\n", "pairs.csv");
  const std::vector<IrPair> p = ir_pairs_from_table(t);
  ASSERT_EQ(p.size(), 3U);
  EXPECT_EQ(p[2].line, 5U);
  const IrFitResult r = fit_ir_curve(p);
  EXPECT_NEAR(r.curve.a_count_m, 905.0, 20.0);
  EXPECT_THROW((void)ir_pairs_from_table(t, "counts"), io::InputError);
}

// A throttle sweep, vehicle tied down, 0 -> 1 -> 0 over `minutes`, A-2 magnetometer noise.
struct Sweep {
  RawLog log;
  std::array<double, 3> field_counts{};
};
Sweep throttle_sweep(const CalibrationConfig& cfg, double minutes, std::uint64_t seed) {
  Sweep s;
  const Eigen::Vector3d field = Eigen::Vector3d(0.31, -0.12, 0.94).normalized();
  for (int k = 0; k < 3; ++k) s.field_counts[static_cast<std::size_t>(k)] = cfg.magnetometer.field_counts * field(k);
  const Eigen::Vector3d sigma(0.0056, 0.0068, 0.0024);  // App. A-2, in units of the field
  Generator gen(seed);
  const auto packs = static_cast<std::int64_t>(minutes * 60.0 * test::kDownlinkHz);
  for (std::int64_t k = 0; k < packs; ++k) {
    const double phase = static_cast<double>(k) / static_cast<double>(packs - 1);
    SiSample si;
    si.throttle = 1.0 - std::fabs(2.0 * phase - 1.0);
    Eigen::Vector3d m = field;
    for (int a = 0; a < 3; ++a) m(a) += sigma(a) * math::standard_normal(gen);
    si.mag_body = m;
    s.log.samples.push_back(test::raw_sample(test::pack_time_us(k), to_raw_counts(si, cfg)));
  }
  return s;
}

// Largest |fitted - true| of the curve over u in [0, 1], relative to the largest |true|.
// ignore_c0: compare the shapes c2 u^2 + c1 u only.
double curve_error(std::array<double, 3> fit, std::array<double, 3> truth, bool ignore_c0) {
  if (ignore_c0) {
    fit[2] = 0.0;
    truth[2] = 0.0;
  }
  double worst = 0.0;
  double scale = 0.0;
  for (int i = 0; i <= 100; ++i) {
    const double u = i / 100.0;
    worst = std::max(worst, std::fabs(throttle_effect_counts(fit, u) - throttle_effect_counts(truth, u)));
    scale = std::max(scale, std::fabs(throttle_effect_counts(truth, u)));
  }
  return worst / scale;
}

TEST(CalibrationFit, ThrottlePolynomialRecoveredFromASweep) {
  const CalibrationConfig cfg;  // App. C polynomials drive the simulated motors' field
  const Sweep s = throttle_sweep(cfg, 20.0, 201);
  const std::vector<ThrottleSample> samples = throttle_sweep_from_raw(s.log, cfg);
  ASSERT_EQ(samples.size(), s.log.samples.size());
  ThrottleFitOptions with_baseline;
  with_baseline.baseline_counts = s.field_counts;  // measured with the motors disconnected
  const ThrottleFitResult r = fit_throttle_polynomial(samples, with_baseline);
  const ThrottleFitResult r0 = fit_throttle_polynomial(samples);  // baseline from throttle <= 0.02
  EXPECT_GT(r0.baseline_samples, 100U);
  EXPECT_NEAR(r.throttle_min, 0.0, 1e-3);
  EXPECT_NEAR(r.throttle_max, 1.0, 1e-3);
  const char* axis = "xyz";
  for (std::size_t k = 0; k < 3; ++k) {
    const auto& truth = cfg.magnetometer.throttle_poly_counts[k];
    const double e = curve_error(r.poly_counts[k], truth, false);
    const double e0 = curve_error(r0.poly_counts[k], truth, true);
    std::cout << "[ throttle fit ] " << axis[k] << ": [" << r.poly_counts[k][0] << ", " << r.poly_counts[k][1] << ", "
              << r.poly_counts[k][2] << "] vs App. C [" << truth[0] << ", " << truth[1] << ", " << truth[2]
              << "]; curve error " << 100.0 * e << " % of full scale (own-baseline fit: " << 100.0 * e0
              << " %, c0 " << r0.poly_counts[k][2] << "); residual " << r.rms_residual_counts[k] << " counts\n";
    const double sigma = std::array<double, 3>{0.0056, 0.0068, 0.0024}[k] * cfg.magnetometer.field_counts;
    EXPECT_LT(e, 0.01);
    EXPECT_LT(e0, 0.01);
    // Against its own zero-throttle baseline the offset c0 is not observable: what comes out is
    // the baseline's own noise, within 4 standard errors of zero.
    EXPECT_LT(std::fabs(r0.poly_counts[k][2]), 4.0 * sigma / std::sqrt(static_cast<double>(r0.baseline_samples)));
    // The residual is the magnetometer noise (A-2 sigma x field counts, plus rounding).
    EXPECT_NEAR(r.rms_residual_counts[k], std::sqrt(sigma * sigma + 1.0 / 12.0), 0.05 * sigma);
  }
  // The large, well-determined coefficient: c2 of z within 1 %.
  EXPECT_LT(rel_err(r.poly_counts[2][0], cfg.magnetometer.throttle_poly_counts[2][0]), 0.01);
}

TEST(CalibrationFit, ThrottleFitRejectsASweepThatDoesNotSweep) {
  std::vector<ThrottleSample> flat;
  for (int i = 0; i < 100; ++i) flat.push_back({0.5 + 0.001 * (i % 3), {1.0, 2.0, 3.0}});
  EXPECT_THROW((void)fit_throttle_polynomial(flat), io::InputError);
  std::vector<ThrottleSample> no_baseline;
  for (int i = 0; i < 100; ++i) no_baseline.push_back({0.3 + 0.007 * i, {1.0, 2.0, 3.0}});
  EXPECT_THROW((void)fit_throttle_polynomial(no_baseline), io::InputError);
  ThrottleFitOptions given;
  given.baseline_counts = std::array<double, 3>{1.0, 2.0, 3.0};
  const ThrottleFitResult r = fit_throttle_polynomial(no_baseline, given);
  for (const auto& p : r.poly_counts) {
    for (double c : p) EXPECT_NEAR(c, 0.0, 1e-9);
  }
}

Eigen::Vector3d body_field(const math::Room& room, double incl, double decl, double phi, double theta, double psi) {
  return math::dcm_from_euler(phi, theta, psi).transpose() * math::magnetic_reference_ned(room, incl, decl);
}

TEST(CalibrationFit, InclinationRecoveredFromAStaticSegment) {
  const math::Room room = app_c_room();
  const Eigen::Vector3d sigma(0.0056, 0.0068, 0.0024);  // App. A-2
  Generator gen(301);
  for (double incl_deg : {60.0, 67.0, 20.0, -35.0}) {
    const double incl = math::deg_to_rad(incl_deg);
    const double phi = math::deg_to_rad(2.0);
    const double theta = math::deg_to_rad(-3.0);
    std::vector<records::SensorSample> rows;
    for (int k = 0; k < 1000; ++k) {  // 10 s at 100 Hz
      Eigen::Vector3d m = body_field(room, incl, math::deg_to_rad(1.0), phi, theta, 0.7);
      for (int a = 0; a < 3; ++a) m(a) += sigma(a) * math::standard_normal(gen);
      m.normalize();  // as calibrate writes it (9-1-3)
      records::SensorSample r;
      r.time_us = static_cast<std::uint64_t>(test::pack_time_us(k));
      r.mag = m;
      rows.push_back(r);
    }
    const InclinationResult known_tilt = fit_inclination(rows, phi, theta);
    const InclinationResult level = fit_inclination(rows);  // the thesis: held "horizontal"
    std::cout << "[ inclination ] true " << incl_deg << " deg: fit " << math::rad_to_deg(known_tilt.inclination_rad)
              << " deg (tilt compensated), " << math::rad_to_deg(level.inclination_rad) << " deg assumed level; spread "
              << math::rad_to_deg(known_tilt.spread_rad) << " deg\n";
    EXPECT_EQ(known_tilt.samples, 1000U);
    EXPECT_LT(rel_err(known_tilt.inclination_rad, incl), 0.01);
    EXPECT_LT(std::fabs(known_tilt.inclination_rad - incl), std::fabs(level.inclination_rad - incl) + 1e-3);
  }
  EXPECT_THROW((void)fit_inclination(std::vector<records::SensorSample>{}), io::InputError);
}

// Range of a sensor from its App. C mounting point to the first wall its ray meets.
double sensors_free_range(const math::Room& room, math::IrSensor s, const Eigen::Vector3d& p, const Eigen::Matrix3d& R) {
  const Eigen::Vector3d origin = math::ir_origin_ned(p, R, math::ir_default_offset_body_m(s));
  return math::first_hit(room, origin, Eigen::Vector3d(R * math::ir_axis_body<double>(s))).distance_m;
}

// One static sample of the six ranges (exact ray geometry, math::room), the accelerometer and
// the magnetometer, for a vehicle at p with attitude (phi, theta, psi).
records::SensorSample room_sample(const math::Room& room, const Eigen::Vector3d& p, double phi, double theta,
                                  double psi, double decl, bool with_lever_arm, double ir_sigma, Generator& gen) {
  const Eigen::Matrix3d R = math::dcm_from_euler(phi, theta, psi);
  records::SensorSample r;
  for (int k = 0; k < kIrChannelCount; ++k) {
    const auto s = static_cast<math::IrSensor>(k);
    double d = sensors_free_range(room, s, p, R) + ir_sigma * math::standard_normal(gen);
    if (with_lever_arm) d += math::ir_default_offset_body_m(s).norm();
    r.ir_m[static_cast<std::size_t>(k)] = d;
  }
  Eigen::Vector3d f = math::specific_force_at_rest(phi, theta, 9.8065);
  Eigen::Vector3d m = body_field(room, math::deg_to_rad(60.0), decl, phi, theta, psi);
  for (int a = 0; a < 3; ++a) {
    f(a) += 0.3 * math::standard_normal(gen);
    m(a) += 0.006 * math::standard_normal(gen);
  }
  m.normalize();
  r.acc_m_s2 = f;
  r.mag = m;
  return r;
}

TEST(CalibrationFit, RoomSizeAndHeadingRecoveredFromAStaticMeasurement) {
  const math::Room room = app_c_room();  // 4.05 x 3.82 x 2.56 m, psi_room 87 deg
  struct Case {
    double psi_deg;
    double decl_deg;
    bool lever;
  };
  Generator gen(401);
  for (const Case c : {Case{0.0, 0.0, false}, Case{90.0, 0.0, false}, Case{180.0, 2.0, true}, Case{-90.0, -1.0, false}}) {
    const double phi = math::deg_to_rad(1.5);
    const double theta = math::deg_to_rad(-2.0);
    const double psi = math::deg_to_rad(c.psi_deg);
    const double decl = math::deg_to_rad(c.decl_deg);
    const Eigen::Vector3d p(1.7, 2.2, -1.1);
    std::vector<records::SensorSample> rows;
    for (int k = 0; k < 700; ++k) {  // 10 s of a 70 Hz sensor, App. A-2 IR noise 0.1 m
      rows.push_back(room_sample(room, p, phi, theta, psi, decl, c.lever, 0.1, gen));
    }
    RoomFitOptions o;
    o.vehicle_psi_rad = psi;
    o.declination_rad = decl;
    if (c.lever) o.spacing_m = {0.0, 0.0, 0.0};
    const RoomFitResult r = fit_room(rows, o);
    ASSERT_TRUE(r.x_room_m && r.y_room_m && r.z_room_m);
    std::cout << "[ room fit ] psi " << c.psi_deg << " deg: " << *r.x_room_m << " x " << *r.y_room_m << " x "
              << *r.z_room_m << " m, psi_room " << math::rad_to_deg(r.psi_room_rad) << " deg; tilt "
              << math::rad_to_deg(r.roll_rad) << ", " << math::rad_to_deg(r.pitch_rad) << " deg\n";
    EXPECT_LT(rel_err(*r.x_room_m, room.x_room_m), 0.01);
    EXPECT_LT(rel_err(*r.y_room_m, room.y_room_m), 0.01);
    EXPECT_LT(rel_err(*r.z_room_m, room.z_room_m), 0.01);
    EXPECT_LT(std::fabs(math::wrap_pi(r.psi_room_rad - room.psi_room_rad)), 0.01 * room.psi_room_rad);
    EXPECT_NEAR(r.roll_rad, phi, math::deg_to_rad(0.2));
    EXPECT_NEAR(r.pitch_rad, theta, math::deg_to_rad(0.2));
  }
  // Not square to a wall, or no magnetometer: errors.
  std::vector<records::SensorSample> rows{room_sample(room, Eigen::Vector3d(1.7, 2.2, -1.1), 0, 0, 0, 0, false, 0.0, gen)};
  RoomFitOptions skew;
  skew.vehicle_psi_rad = math::deg_to_rad(45.0);
  EXPECT_THROW((void)fit_room(rows, skew), io::InputError);
  for (auto& r : rows) r.mag.reset();
  EXPECT_THROW((void)fit_room(rows), io::InputError);
}

// The whole ground path of a room measurement: simulated raw counts with interference ->
// calibrate (static segment, preprocessing) -> fit_room over the static segment.
TEST(CalibrationFit, RoomFromRawCountsThroughThePipeline) {
  CalibrationConfig cfg;
  cfg.ir.downward_pair = false;  // a sixth GP2Y0A700K0F looking up, as in the simulations
  cfg.ir.channel_type[5] = IrType::kGp2y0a700k0f;
  const math::Room room = app_c_room();
  const Eigen::Vector3d p(2.0, 1.9, -1.2);  // on a 1.2 m stand: every range above 1 m
  const double psi = math::deg_to_rad(90.0);
  const Eigen::Matrix3d R = math::dcm_from_euler(0.0, 0.0, psi);
  const Eigen::Vector3d m_body = R.transpose() * math::magnetic_reference_ned(room, math::deg_to_rad(60.0), 0.0);
  std::vector<IrRawSimulator> ir;
  std::vector<Generator> ir_gen;
  for (int k = 0; k < kIrChannelCount; ++k) {
    IrInterferenceConfig ic;
    ic.range_noise_sigma_m = 0.01;
    ic.phase_us = 1700 * k;
    ir.emplace_back(cfg.ir.params(static_cast<IrChannel>(k)).curve, ic);
    ir_gen.emplace_back(500 + static_cast<std::uint64_t>(k));
  }
  Generator gen(501);
  RawLog log;
  for (int k = 0; k < 1512; ++k) {  // 15 s
    const std::int64_t t = test::pack_time_us(k);
    SiSample si;
    Eigen::Vector3d w(0.0, 0.0, 0.0);
    Eigen::Vector3d f = math::specific_force_at_rest(0.0, 0.0, 9.8065);
    Eigen::Vector3d m = m_body;
    for (int a = 0; a < 3; ++a) {
      w(a) += 0.01 * math::standard_normal(gen);
      f(a) += 0.05 * math::standard_normal(gen);
      m(a) += 0.003 * math::standard_normal(gen);
    }
    si.rate_body_rad_s = w;
    si.specific_force_body_m_s2 = f;
    si.mag_body = m;
    si.throttle = 0.0;
    RawCounts rc = to_raw_counts(si, cfg);
    for (int c = 0; c < kIrChannelCount; ++c) {
      const auto s = static_cast<math::IrSensor>(c);
      const double d = sensors_free_range(room, s, p, R);
      const IrRawSimulator::Output o = ir[static_cast<std::size_t>(c)].sample(t, d, ir_gen[static_cast<std::size_t>(c)]);
      rc.value[static_cast<std::size_t>(telemetry::kIrX1 + c)] = o.counts.value;
      rc.present_mask |= 1U << (telemetry::kIrX1 + c);
    }
    log.samples.push_back(test::raw_sample(t, rc));
  }
  const CalibrationResult cal = calibrate(log, cfg);
  ASSERT_TRUE(cal.segment.has_value());
  const RoomFitResult r = fit_room_from_raw(log, cfg, psi);
  ASSERT_TRUE(r.x_room_m && r.y_room_m && r.z_room_m);
  std::cout << "[ room fit, raw path ] " << *r.x_room_m << " x " << *r.y_room_m << " x " << *r.z_room_m
            << " m, psi_room " << math::rad_to_deg(r.psi_room_rad) << " deg over "
            << static_cast<double>(cal.segment->end_us - cal.segment->start_us) * 1e-6 << " s\n";
  EXPECT_LT(rel_err(*r.x_room_m, room.x_room_m), 0.01);
  EXPECT_LT(rel_err(*r.y_room_m, room.y_room_m), 0.01);
  EXPECT_LT(rel_err(*r.z_room_m, room.z_room_m), 0.01);
  EXPECT_LT(std::fabs(math::wrap_pi(r.psi_room_rad - room.psi_room_rad)), 0.01 * room.psi_room_rad);
  // Most of what is left is the running maximum's bias (about -1 sigma of the 1 cm update
  // noise per sensor, 2 cm a pair); the bias correction removes it.
  CalibrationConfig corrected = cfg;
  corrected.ir.types[1].bias_correction_m = 0.01;
  const RoomFitResult rc = fit_room_from_raw(log, corrected, psi);
  std::cout << "[ room fit, raw path, bias corrected ] " << *rc.x_room_m << " x " << *rc.y_room_m << " x "
            << *rc.z_room_m << " m\n";
  EXPECT_LT(rel_err(*rc.x_room_m, room.x_room_m), 0.003);
  EXPECT_LT(rel_err(*rc.y_room_m, room.y_room_m), 0.003);
  EXPECT_LT(rel_err(*rc.z_room_m, room.z_room_m), 0.003);
  EXPECT_LT(std::fabs(*rc.x_room_m - room.x_room_m), std::fabs(*r.x_room_m - room.x_room_m));
  // The same static segment gives the inclination (5-3-3).
  const InclinationResult i = fit_inclination_from_raw(log, cfg);
  EXPECT_LT(rel_err(i.inclination_rad, math::deg_to_rad(60.0)), 0.01);
  // The fitted room pasted into a calibration file reads back.
  const CalibrationConfig back = load_calibration_config_string(room_fit_yaml(r), "room.yaml");
  EXPECT_EQ(back.room.x_room_m, *r.x_room_m);
  EXPECT_EQ(back.room.y_room_m, *r.y_room_m);
  EXPECT_EQ(back.room.z_room_m, *r.z_room_m);
  EXPECT_NEAR(back.room.psi_room_rad, r.psi_room_rad, 1e-15);
}

TEST(CalibrationFit, FitResultsAsYamlReadBackIntoTheConfig) {
  const IrCalibration ir;
  const IrFitResult f = fit_ir_curve(ir_lab_pairs(ir.types[0], 8, 20, 1.0, 601));
  const CalibrationConfig c = load_calibration_config_string(ir_fit_yaml(f, IrType::kGp2y0a02yk), "ir.yaml");
  EXPECT_EQ(c.ir.types[0].curve, f.curve);
  EXPECT_EQ(c.ir.types[1], IrCalibration{}.types[1]);
  ThrottleFitResult t;
  t.poly_counts = {{{-61.1, -3.3, -0.1}, {12.5, 20.25, 0.3}, {-1.0 / 3.0, 2.0, 3.0}}};
  const CalibrationConfig ct = load_calibration_config_string(throttle_fit_yaml(t), "t.yaml");
  EXPECT_EQ(ct.magnetometer.throttle_poly_counts, t.poly_counts);
}

}  // namespace
}  // namespace quadnav::calibration
