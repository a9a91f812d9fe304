// configs/estimate.yaml is the built-in default field by field; configs/real-imu.yaml loads and
// sets the real-data options; the new keys are validated.

#include <filesystem>
#include <fstream>
#include <limits>
#include <string>

#include <unistd.h>

#include <gtest/gtest.h>

#include "quadnav/io/error.hpp"
#include "quadnav/replay/estimate.hpp"

namespace quadnav::replay {
namespace {

const std::string kConfigs = std::string(QUADNAV_SOURCE_DIR) + "/configs/";

void expect_gate_eq(const estimation::GateConfig& a, const estimation::GateConfig& b, const char* what) {
  EXPECT_EQ(a.enabled, b.enabled) << what;
  EXPECT_EQ(a.probability, b.probability) << what;
}

void expect_ekf_eq(const estimation::EkfOptions& a, const estimation::EkfOptions& b) {
  EXPECT_EQ(a.integrator, b.integrator);
  EXPECT_EQ(a.discretisation, b.discretisation);
  EXPECT_EQ(a.expm, b.expm);
  EXPECT_EQ(a.series_tolerance, b.series_tolerance);
  EXPECT_EQ(a.series_max_terms, b.series_max_terms);
  EXPECT_EQ(a.sequential_scalar_updates, b.sequential_scalar_updates);
}

TEST(EstimateConfig, TemplateEqualsTheBuiltInDefaultsFieldByField) {
  const EstimateConfig c = load_estimate_config(kConfigs + "estimate.yaml");
  const EstimateConfig d{};
  EXPECT_EQ(c.filter, d.filter);
  EXPECT_EQ(c.ir, d.ir);
  EXPECT_EQ(c.init_window_s, d.init_window_s);
  EXPECT_EQ(c.estimate_mag_reference, d.estimate_mag_reference);
  EXPECT_EQ(c.score_after_s, d.score_after_s);
  EXPECT_EQ(c.init_gyro_bias_from_window, d.init_gyro_bias_from_window);
  EXPECT_EQ(c.init_max_rate_rad_s, d.init_max_rate_rad_s);
  EXPECT_EQ(c.gyro_hold, d.gyro_hold);
  // Setups (room and field; degrees in the file, so a conversion may round by an ulp).
  const auto room_eq = [](const math::Room& a, const math::Room& b) {
    EXPECT_EQ(a.x_room_m, b.x_room_m);
    EXPECT_EQ(a.y_room_m, b.y_room_m);
    EXPECT_EQ(a.z_room_m, b.z_room_m);
    EXPECT_DOUBLE_EQ(a.psi_room_rad, b.psi_room_rad);
  };
  room_eq(c.ahrs_setup.room, d.ahrs_setup.room);
  room_eq(c.full_setup.room, d.full_setup.room);
  EXPECT_EQ(c.ahrs_setup.gravity_m_s2, d.ahrs_setup.gravity_m_s2);
  EXPECT_DOUBLE_EQ(c.ahrs_setup.mag_inclination_rad, d.ahrs_setup.mag_inclination_rad);
  EXPECT_DOUBLE_EQ(c.ahrs_setup.mag_declination_rad, d.ahrs_setup.mag_declination_rad);
  EXPECT_DOUBLE_EQ(c.full_setup.mag_inclination_rad, d.full_setup.mag_inclination_rad);
  EXPECT_DOUBLE_EQ(c.full_setup.mag_declination_rad, d.full_setup.mag_declination_rad);
  EXPECT_FALSE(c.ahrs_setup.mag_reference_ned.has_value());
  EXPECT_FALSE(c.full_setup.mag_reference_ned.has_value());
  EXPECT_FALSE(c.ahrs_setup.mag_reference_norm.has_value());
  // AHRS tuning.
  const estimation::AhrsTuning& a = c.ahrs_tuning;
  const estimation::AhrsTuning& b = d.ahrs_tuning;
  EXPECT_EQ(a.gyro_noise_var, b.gyro_noise_var);
  EXPECT_EQ(a.gyro_bias_walk_var, b.gyro_bias_walk_var);
  EXPECT_EQ(a.q_sample_period_s, b.q_sample_period_s);
  EXPECT_EQ(a.acc_var, b.acc_var);
  EXPECT_EQ(a.mag_var, b.mag_var);
  EXPECT_EQ(a.initial_sigma_gyro_bias_rad_s, b.initial_sigma_gyro_bias_rad_s);
  EXPECT_EQ(a.initial_sigma_acc_bias_m_s2, b.initial_sigma_acc_bias_m_s2);
  EXPECT_EQ(a.initial_sigma_min_yaw_rad, b.initial_sigma_min_yaw_rad);
  expect_ekf_eq(a.ekf, b.ekf);
  expect_gate_eq(a.accel_gate, b.accel_gate, "accel_gate");
  expect_gate_eq(a.mag_gate, b.mag_gate, "mag_gate");
  expect_gate_eq(a.rest_gate, b.rest_gate, "rest_gate");
  EXPECT_EQ(a.accel_motion.enabled, b.accel_motion.enabled);
  EXPECT_EQ(a.accel_motion.norm_gain, b.accel_motion.norm_gain);
  EXPECT_EQ(a.accel_motion.rate_gain_m_s2_per_rad_s, b.accel_motion.rate_gain_m_s2_per_rad_s);
  EXPECT_EQ(a.accel_motion.reject_norm_m_s2, b.accel_motion.reject_norm_m_s2);
  EXPECT_EQ(a.mag_disturbance.heading_only, b.mag_disturbance.heading_only);
  EXPECT_EQ(a.mag_disturbance.heading_var_rad2, b.mag_disturbance.heading_var_rad2);
  EXPECT_EQ(a.mag_disturbance.norm_tolerance, b.mag_disturbance.norm_tolerance);
  EXPECT_EQ(a.mag_disturbance.dip_tolerance_rad, b.mag_disturbance.dip_tolerance_rad);
  EXPECT_EQ(a.mag_disturbance.recovery_s, b.mag_disturbance.recovery_s);
  EXPECT_FALSE(a.mag_disturbance.active());
  EXPECT_EQ(a.rest.enabled, b.rest.enabled);
  EXPECT_EQ(a.rest.gyro_threshold_rad_s, b.rest.gyro_threshold_rad_s);
  EXPECT_EQ(a.rest.acc_threshold_m_s2, b.rest.acc_threshold_m_s2);
  EXPECT_EQ(a.rest.min_duration_s, b.rest.min_duration_s);
  EXPECT_EQ(a.rest.rate_var, b.rest.rate_var);
  // Full tuning.
  const estimation::FullTuning& f = c.full_tuning;
  const estimation::FullTuning& g = d.full_tuning;
  EXPECT_EQ(f.gyro_noise_var, g.gyro_noise_var);
  EXPECT_EQ(f.gyro_bias_walk_var, g.gyro_bias_walk_var);
  EXPECT_EQ(f.acc_noise_var, g.acc_noise_var);
  EXPECT_EQ(f.acc_bias_walk_var, g.acc_bias_walk_var);
  EXPECT_EQ(f.q_sample_period_s, g.q_sample_period_s);
  EXPECT_EQ(f.mag_var, g.mag_var);
  EXPECT_EQ(f.ir_var_m2, g.ir_var_m2);
  EXPECT_EQ(f.ir_form, g.ir_form);
  expect_ekf_eq(f.ekf, g.ekf);
  expect_gate_eq(f.mag_gate, g.mag_gate, "full mag_gate");
  for (std::size_t i = 0; i < 6; ++i) expect_gate_eq(f.ir_gates[i], g.ir_gates[i], "ir_gate");
  const estimation::ImuGuardConfig &ig = f.imu_guard, &jg = g.imu_guard;
  EXPECT_EQ(ig.enabled, jg.enabled);
  EXPECT_DOUBLE_EQ(ig.gyro_limit_rad_s, jg.gyro_limit_rad_s);
  EXPECT_DOUBLE_EQ(ig.acc_limit_m_s2, jg.acc_limit_m_s2);
  EXPECT_EQ(ig.limit_fraction, jg.limit_fraction);
  EXPECT_EQ(ig.clipped_gyro_var, jg.clipped_gyro_var);
  EXPECT_EQ(ig.clipped_acc_var, jg.clipped_acc_var);
  EXPECT_EQ(ig.gap_periods, jg.gap_periods);
  EXPECT_EQ(ig.gap_q_scale, jg.gap_q_scale);
  EXPECT_EQ(c.faults.ir_min_m, d.faults.ir_min_m);
  EXPECT_EQ(c.faults.ir_max_m, d.faults.ir_max_m);
  const estimation::SupervisorConfig &s = c.faults.supervisor, &t = d.faults.supervisor;
  EXPECT_EQ(s.enabled, t.enabled);
  EXPECT_EQ(s.room_margin_m, t.room_margin_m);
  EXPECT_EQ(s.nis_window_s, t.nis_window_s);
  EXPECT_EQ(s.nis_hold_s, t.nis_hold_s);
  EXPECT_EQ(s.nis_probability, t.nis_probability);
  EXPECT_EQ(s.mag_nis, t.mag_nis);
  EXPECT_EQ(s.min_interval_s, t.min_interval_s);
  EXPECT_EQ(s.reinit_window_s, t.reinit_window_s);
}

// Issue 8's Euler set, kept beside the error-state profile as docs/estimation.md's comparison.
TEST(EstimateConfig, RealImuEulerIsIssue8sSetOnTheEulerAhrs) {
  const EstimateConfig e = load_estimate_config(kConfigs + "real-imu-euler.yaml");
  const EstimateConfig m = load_estimate_config(kConfigs + "real-imu.yaml");
  EXPECT_EQ(e.ahrs_tuning.formulation, estimation::AhrsFormulation::kEuler);
  EXPECT_EQ(m.ahrs_tuning.formulation, estimation::AhrsFormulation::kMekf);
  EXPECT_TRUE(e.estimate_mag_reference);
  EXPECT_TRUE(e.ahrs_tuning.mag_disturbance.heading_only);
  EXPECT_TRUE(e.ahrs_tuning.rest.enabled);
  EXPECT_EQ(e.gyro_hold, GyroHold::kCurrent);
}

TEST(EstimateConfig, RealImuSetsTheRealDataOptions) {
  const EstimateConfig c = load_estimate_config(kConfigs + "real-imu.yaml");
  EXPECT_TRUE(c.estimate_mag_reference);
  EXPECT_TRUE(c.init_gyro_bias_from_window);
  EXPECT_EQ(c.gyro_hold, GyroHold::kCurrent);
  EXPECT_EQ(c.init_window_s, 1.0);
  EXPECT_EQ(c.ahrs_tuning.q_sample_period_s, 0.0035);
  EXPECT_EQ(c.ahrs_tuning.ekf.integrator, estimation::Integrator::kRk4);
  EXPECT_TRUE(c.ahrs_tuning.mag_disturbance.heading_only);
  EXPECT_EQ(c.ahrs_tuning.mag_disturbance.norm_tolerance, 0.1);
  EXPECT_NEAR(c.ahrs_tuning.mag_disturbance.dip_tolerance_rad, 10.0 * 3.14159265358979 / 180.0, 1e-12);
  EXPECT_TRUE(c.ahrs_tuning.rest.enabled);
  EXPECT_EQ(c.ahrs_tuning.rest.gyro_threshold_rad_s, 0.02);
}

// Under the process id: ctest -j runs the tests of this file in parallel processes, and two of
// them write a file of the same name (quadnav_cfg_bad.yaml: one read the other's text).
std::string write_temp(const std::string& name, const std::string& text) {
  const auto path = std::filesystem::temp_directory_path() / ("quadnav_" + std::to_string(::getpid()) + "_" + name);
  std::ofstream(path) << text;
  return path.string();
}

TEST(EstimateConfig, FaultKeysAreReadAndCheckedWithTheirLine) {
  const std::string ok = write_temp("quadnav_est_faults.yaml",
                                    "faults:\n  ir_min_m: 0.2\n  ir_max_m: 5.5\n  supervisor:\n    enabled: true\n"
                                    "    nis_hold_s: 3\nfull:\n  imu_guard:\n    gyro_limit_deg_s: 300\n");
  const EstimateConfig c = load_estimate_config(ok);
  EXPECT_EQ(c.faults.ir_min_m, 0.2);
  EXPECT_EQ(c.faults.ir_max_m, 5.5);
  EXPECT_TRUE(c.faults.supervisor.enabled);
  EXPECT_EQ(c.faults.supervisor.nis_hold_s, 3.0);
  EXPECT_NEAR(c.full_tuning.imu_guard.gyro_limit_rad_s, 300.0 * 3.14159265358979 / 180.0, 1e-12);
  const std::string bad = write_temp("quadnav_est_faults_bad.yaml", "faults:\n  ir_min_m: 2\n  ir_max_m: 1\n");
  try {
    (void)load_estimate_config(bad);
    FAIL() << "ir_max_m below ir_min_m accepted";
  } catch (const io::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("ir_max_m"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(":3"), std::string::npos) << e.what();
  }
  const std::string unknown = write_temp("quadnav_est_faults_unknown.yaml", "faults:\n  supervisor:\n    enable: true\n");
  EXPECT_THROW((void)load_estimate_config(unknown), io::InputError);
}


TEST(EstimateConfig, TheProfilesSetTheAhrsMagnetometerGate) {
  // The robust default gates the AHRS's magnetometer (a magnet turned its heading 39 deg with the
  // attitude flagged valid: tests/integration/fault_matrix_test.cpp); the thesis runs without.
  const EstimateConfig robust{};
  EXPECT_TRUE(robust.ahrs_tuning.mag_gate.enabled);
  EXPECT_EQ(robust.ahrs_tuning.mag_gate.probability, 0.999);
  EXPECT_FALSE(robust.ahrs_tuning.accel_gate.enabled);
  EXPECT_TRUE(estimate_config_for(estimation::Profile::kRobust).ahrs_tuning.mag_gate.enabled);
  EXPECT_FALSE(estimate_config_for(estimation::Profile::kThesis).ahrs_tuning.mag_gate.enabled);
  const EstimateConfig thesis = load_estimate_config(kConfigs + "thesis.yaml");
  EXPECT_FALSE(thesis.ahrs_tuning.mag_gate.enabled);
  EXPECT_FALSE(thesis.ahrs_tuning.accel_gate.enabled);
}

TEST(EstimateConfig, FilterEngineKeysAreReadAndCheckedWithTheirKey) {
  const EstimateConfig d = load_estimate_config(kConfigs + "estimate.yaml");
  EXPECT_EQ(d.full_tuning.engine, estimation::FilterEngine::kEkf);
  EXPECT_EQ(d.full_tuning.ukf.alpha, estimation::UkfOptions{}.alpha);
  EXPECT_EQ(d.full_tuning.ukf.beta, estimation::UkfOptions{}.beta);
  EXPECT_EQ(d.full_tuning.ukf.kappa, estimation::UkfOptions{}.kappa);
  EXPECT_EQ(d.full_tuning.ukf.skip_ambiguous_association, estimation::UkfOptions{}.skip_ambiguous_association);
  const EstimateConfig u = load_estimate_config(kConfigs + "full-ukf.yaml");  // scripts/demo's
  EXPECT_EQ(u.full_tuning.engine, estimation::FilterEngine::kUkf);
  EXPECT_EQ(u.full_tuning.ukf.alpha, estimation::UkfOptions{}.alpha);
  EXPECT_TRUE(u.full_tuning.ukf.skip_ambiguous_association);
  const EstimateConfig c = load_estimate_config(write_temp(
      "quadnav_cfg_ukf.yaml", "full:\n  engine: ukf\n  ukf: {alpha: 0.5, beta: 0.0, kappa: -12, skip_ambiguous: false}\n"));
  EXPECT_EQ(c.full_tuning.engine, estimation::FilterEngine::kUkf);
  EXPECT_EQ(c.full_tuning.ukf.alpha, 0.5);
  EXPECT_EQ(c.full_tuning.ukf.beta, 0.0);
  EXPECT_EQ(c.full_tuning.ukf.kappa, -12.0);
  EXPECT_FALSE(c.full_tuning.ukf.skip_ambiguous_association);
  for (const std::string bad : {"full: {engine: pf}\n", "full: {ukf: {alpha: 0}}\n", "full: {ukf: {kappa: -15}}\n",
                                "full: {ukf: {lambda: 1}}\n"}) {
    try {
      load_estimate_config(write_temp("quadnav_cfg_bad.yaml", bad));
      ADD_FAILURE() << "accepted: " << bad;
    } catch (const io::InputError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("quadnav_cfg_bad.yaml"), std::string::npos) << what;
      EXPECT_NE(what.find(":1"), std::string::npos) << what;  // the line
    }
  }
}

TEST(EstimateConfig, FullFormulationKeyIsReadAndChecked) {
  const EstimateConfig d = load_estimate_config(kConfigs + "estimate.yaml");
  EXPECT_EQ(d.full_tuning.formulation, estimation::FullFormulation::kEuler);
  EXPECT_EQ(d.full_tuning.formulation, estimation::FullTuning{}.formulation);
  EXPECT_FALSE(d.full_tuning.mag_heading_only);
  const EstimateConfig m = load_estimate_config(write_temp(
      "quadnav_cfg_mekf.yaml", "full:\n  formulation: mekf\n  mag_heading_only: true\n  mag_heading_var_rad2: 0.5\n"));
  EXPECT_EQ(m.full_tuning.formulation, estimation::FullFormulation::kMekf);
  EXPECT_TRUE(m.full_tuning.mag_heading_only);
  EXPECT_EQ(m.full_tuning.mag_heading_var_rad2, 0.5);
  try {
    load_estimate_config(write_temp("quadnav_cfg_bad.yaml", "full: {formulation: quaternion}\n"));
    ADD_FAILURE() << "accepted formulation: quaternion";
  } catch (const io::InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("formulation"), std::string::npos) << what;
    EXPECT_NE(what.find(":1"), std::string::npos) << what;
  }
}

// Either engine runs either formulation; what FullFilter refuses is named with its key and line.
TEST(EstimateConfig, ErrorStateOnTheUnscentedEngineIsAcceptedAndBadCombinationsNamed) {
  const EstimateConfig u = load_estimate_config(
      write_temp("quadnav_cfg_mekf_ukf.yaml", "full:\n  formulation: mekf\n  engine: ukf\n  ukf: {alpha: 0.5}\n"));
  EXPECT_EQ(u.full_tuning.formulation, estimation::FullFormulation::kMekf);
  EXPECT_EQ(u.full_tuning.engine, estimation::FilterEngine::kUkf);
  EXPECT_EQ(u.full_tuning.ukf.alpha, 0.5);
  EXPECT_NO_THROW(estimation::FullFilter(u.full_setup, u.full_tuning));
  const struct {
    const char* yaml;
    const char* key;
    const char* line;
  } bad[] = {{"full:\n  formulation: mekf\n  engine: ukf\n  ir_form: small_angle\n", "full.ir_form", ":4"},
             {"full:\n  engine: ukf\n  mag_heading_only: true\n", "full.mag_heading_only", ":3"}};
  for (const auto& b : bad) {
    try {
      load_estimate_config(write_temp("quadnav_cfg_bad.yaml", b.yaml));
      ADD_FAILURE() << "accepted: " << b.yaml;
    } catch (const io::InputError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find(b.key), std::string::npos) << what;
      EXPECT_NE(what.find(b.line), std::string::npos) << what;
    }
  }
}

TEST(EstimateConfig, NewKeysAreParsedAndValidated) {
  const std::string ok = write_temp("quadnav_cfg_ok.yaml",
                                    "gyro_hold: current\n"
                                    "init_max_rate_rad_s: 0.1\n"
                                    "magnetometer: {reference_norm: 48.5}\n"
                                    "ahrs:\n"
                                    "  gate: true\n"
                                    "  accel_motion: {enabled: true, norm_gain: 2.0, rate_gain_m_s2_per_rad_s: 0.5,\n"
                                    "                 reject_norm_m_s2: 4.0, gate: false}\n"
                                    "  mag_disturbance: {heading_only: true, heading_var_rad2: 0.02, norm_tolerance: 0.2,\n"
                                    "                    dip_tolerance_deg: 5.0, recovery_s: 2.0, gate_probability: 0.99}\n"
                                    "  rest: {enabled: true, gyro_threshold_rad_s: 0.03, acc_threshold_m_s2: 0.2,\n"
                                    "         min_duration_s: 1.0, rate_var: [1.0e-6, 2.0e-6, 3.0e-6]}\n");
  const EstimateConfig c = load_estimate_config(ok);
  EXPECT_EQ(c.gyro_hold, GyroHold::kCurrent);
  EXPECT_EQ(c.init_max_rate_rad_s, 0.1);
  ASSERT_TRUE(c.ahrs_setup.mag_reference_norm.has_value());
  EXPECT_EQ(*c.ahrs_setup.mag_reference_norm, 48.5);
  EXPECT_FALSE(c.ahrs_tuning.accel_gate.enabled);  // the section's gate overrides ahrs.gate
  EXPECT_TRUE(c.ahrs_tuning.mag_gate.enabled);
  EXPECT_EQ(c.ahrs_tuning.mag_gate.probability, 0.99);
  EXPECT_EQ(c.ahrs_tuning.accel_motion.norm_gain, 2.0);
  EXPECT_EQ(c.ahrs_tuning.accel_motion.rate_gain_m_s2_per_rad_s, 0.5);
  EXPECT_EQ(c.ahrs_tuning.accel_motion.reject_norm_m_s2, 4.0);
  EXPECT_EQ(c.ahrs_tuning.mag_disturbance.heading_var_rad2, 0.02);
  EXPECT_EQ(c.ahrs_tuning.mag_disturbance.recovery_s, 2.0);
  EXPECT_EQ(c.ahrs_tuning.rest.rate_var, Eigen::Vector3d(1e-6, 2e-6, 3e-6));
  EXPECT_EQ(c.ahrs_tuning.rest.min_duration_s, 1.0);
  for (const std::string bad : {"gyro_hold: later\n", "ahrs: {accel_motion: {norm_gain: -1}}\n",
                                "ahrs: {mag_disturbance: {norm_tolerance: 0}}\n",
                                "ahrs: {mag_disturbance: {heading_sigma: 1}}\n",
                                "ahrs: {rest: {rate_var: [1, 0, 1]}}\n", "init_max_rate_rad_s: -1\n",
                                "magnetometer: {reference_norm: 0}\n"}) {
    EXPECT_THROW(load_estimate_config(write_temp("quadnav_cfg_bad.yaml", bad)), io::InputError) << bad;
  }
}

}  // namespace
}  // namespace quadnav::replay
