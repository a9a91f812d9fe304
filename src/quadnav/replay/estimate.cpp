#include "quadnav/replay/estimate.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "quadnav/estimation/initialisation.hpp"
#include "quadnav/io/error.hpp"
#include "quadnav/math/rotation.hpp"
#include "quadnav/math/statistics.hpp"
#include "quadnav/replay/full_step.hpp"

namespace quadnav::replay {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr const char* kIrNames[6] = {"x1", "x2", "y1", "y2", "z1", "z2"};

struct InitSamples {
  std::uint64_t time_us{0};
  std::size_t next_row{0};
  Eigen::Vector3d acc{0, 0, 0}, mag{0, 0, 0}, gyro{0, 0, 0};
  int n_acc{0}, n_mag{0}, n_gyro{0};
  double mag_norm{0.0};  // mean raw norm, data unit
  double max_rate{0.0};
  std::array<double, 6> ir_sum{};
  std::array<int, 6> ir_n{};
};

InitSamples collect_init(const records::SensorLog& log, double window_s) {
  InitSamples s;
  const std::uint64_t t0 = log.rows.front().time_us;
  const std::uint64_t end = t0 + static_cast<std::uint64_t>(std::llround(window_s * 1e6));
  std::size_t k = 0;
  for (; k < log.rows.size() && (log.rows[k].time_us <= end || s.n_acc == 0 || s.n_mag == 0); ++k) {
    const records::SensorSample& r = log.rows[k];
    if (r.acc_m_s2) { s.acc += *r.acc_m_s2; ++s.n_acc; }
    if (r.mag) { s.mag += r.mag->normalized(); s.mag_norm += r.mag->norm(); ++s.n_mag; }
    if (r.gyro_rad_s) { s.gyro += *r.gyro_rad_s; s.max_rate = std::max(s.max_rate, r.gyro_rad_s->norm()); ++s.n_gyro; }
    for (std::size_t i = 0; i < 6; ++i) {
      if (r.ir_m[i]) { s.ir_sum[i] += *r.ir_m[i]; ++s.ir_n[i]; }
    }
    s.time_us = r.time_us;
  }
  if (s.n_acc == 0) throw io::InputError(log.file, 0, "acc_x_m_s2", "no accelerometer sample to initialise the filter");
  if (s.n_mag == 0) throw io::InputError(log.file, 0, "mag_x", "no magnetometer sample to initialise the filter");
  s.acc /= s.n_acc;
  s.mag /= s.n_mag;
  s.mag_norm /= s.n_mag;
  if (s.n_gyro > 0) s.gyro /= s.n_gyro;
  s.next_row = k;
  return s;
}

// Unit reference field from a still segment: the levelled body field, with magnetic north as the
// room's x axis (real logs whose reference heading is magnetic, e.g. BROAD).
Eigen::Vector3d reference_from_still(const InitSamples& s) {
  const Eigen::Vector2d rp = estimation::roll_pitch_from_accel(s.acc);
  const Eigen::Matrix3d R = math::dcm_from_euler(rp(0), rp(1), 0.0);
  const Eigen::Vector3d level = R * s.mag.normalized();
  const double inclination = std::atan2(level.z(), std::hypot(level.x(), level.y()));
  return {std::cos(inclination), 0.0, std::sin(inclination)};
}

double wrap(double a) { return math::wrap_pi(a); }

// Running sums of the scores.
struct Scorer {
  std::vector<std::string> names;
  std::vector<double> sq;
  std::vector<std::uint64_t> n;
  double q_total{0}, q_heading{0}, q_incl{0};
  std::uint64_t q_n{0};
  double nees_sum{0};
  std::uint64_t nees_n{0};
  int nees_dof{0};
  std::uint64_t rows{0};
  void add(std::size_t i, double e) {
    sq[i] += e * e;
    ++n[i];
  }
  std::size_t index(const std::string& s) {
    for (std::size_t i = 0; i < names.size(); ++i) if (names[i] == s) return i;
    names.push_back(s);
    sq.push_back(0);
    n.push_back(0);
    return names.size() - 1;
  }
  void add_attitude(const Eigen::Quaterniond& est, const Eigen::Quaterniond& ref) {
    const Eigen::Quaterniond e = est * ref.conjugate();  // earth-frame error (BROAD metric)
    const double w = std::min(1.0, std::abs(e.w()));
    q_total += std::pow(2.0 * std::acos(w), 2);
    q_heading += std::pow(2.0 * std::atan(std::abs(e.z() / e.w())), 2);
    q_incl += std::pow(2.0 * std::acos(std::min(1.0, std::sqrt(e.w() * e.w() + e.z() * e.z()))), 2);
    ++q_n;
  }
};

// The IMU guard's nominal period, if not set: the median gyro interval of the init window.
estimation::FullTuning with_imu_period(estimation::FullTuning t, const records::SensorLog& log, std::size_t init_rows) {
  if (t.imu_guard.nominal_period_s > 0.0) return t;
  std::vector<std::uint64_t> dts;
  std::optional<std::uint64_t> prev;
  for (std::size_t k = 0; k < init_rows && k < log.rows.size(); ++k) {
    if (!log.rows[k].gyro_rad_s) continue;
    if (prev && log.rows[k].time_us > *prev) dts.push_back(log.rows[k].time_us - *prev);
    prev = log.rows[k].time_us;
  }
  if (!dts.empty()) {
    std::nth_element(dts.begin(), dts.begin() + static_cast<std::ptrdiff_t>(dts.size() / 2), dts.end());
    t.imu_guard.nominal_period_s = static_cast<double>(dts[dts.size() / 2]) * 1e-6;
  }
  return t;
}

}  // namespace

std::vector<std::string> estimate_csv_columns(FilterKind filter, bool ahrs_rest) {
  const bool full = filter == FilterKind::kFull;
  static const std::vector<std::string> full_states = {"x_m", "y_m", "z_m", "u_m_s", "v_m_s", "w_m_s",
                                                       "acc_bias_x_m_s2", "acc_bias_y_m_s2", "acc_bias_z_m_s2",
                                                       "phi_rad", "theta_rad", "psi_rad",
                                                       "gyro_bias_x_rad_s", "gyro_bias_y_rad_s", "gyro_bias_z_rad_s"};
  static const std::vector<std::string> ahrs_states = {"phi_rad", "theta_rad", "psi_rad",
                                                       "gyro_bias_x_rad_s", "gyro_bias_y_rad_s", "gyro_bias_z_rad_s"};
  const auto& states = full ? full_states : ahrs_states;
  std::vector<std::string> columns{"t_s"};
  for (const auto& s : states) columns.push_back(s);
  for (const auto& s : states) columns.push_back("sigma_" + s);
  std::vector<std::string> kinds;
  if (full) {
    kinds = {"mag"};
    for (int i = 0; i < 6; ++i) kinds.push_back(std::string("ir_") + kIrNames[i]);
  } else {
    kinds = {"acc", "mag"};
    if (ahrs_rest) kinds.push_back("rest");
  }
  for (const auto& k : kinds) columns.push_back("nis_" + k);
  return columns;
}

namespace {

estimation::FullFilter started_full_filter(const records::SensorLog& log, const EstimateConfig& config, const InitSamples& init) {
  estimation::FullSetup full_setup = config.full_setup;
  if (config.estimate_mag_reference) full_setup.mag_reference_ned = reference_from_still(init);
  estimation::FullFilter nav(full_setup, with_imu_period(config.full_tuning, log, init.next_row));
  estimation::FullFilter::Ranges ranges{};
  for (std::size_t i = 0; i < 6; ++i) {
    if (init.ir_n[i] > 0 && (config.ir >> i) & 1u) ranges[i] = init.ir_sum[i] / init.ir_n[i];
  }
  nav.initialise_from_samples(init.time_us, init.acc, init.mag, ranges, init.n_acc);
  return nav;
}

}  // namespace

StartedFullFilter start_full_filter(const records::SensorLog& log, const EstimateConfig& config) {
  const InitSamples init = collect_init(log, config.init_window_s);
  return {started_full_filter(log, config, init), init.next_row};
}

EstimateRun run_estimate(const records::SensorLog& log, const EstimateConfig& config, const records::ReferenceLog* reference) {
  EstimateRun run;
  const InitSamples init = collect_init(log, config.init_window_s);
  const bool full = config.filter == FilterKind::kFull;
  if (init.max_rate > config.init_max_rate_rad_s) {
    throw io::InputError(log.file, 0, "gyro",
                         "the init window (first " + std::to_string(config.init_window_s) +
                             " s) is not still: gyro rate " + std::to_string(init.max_rate) + " rad/s > init_max_rate_rad_s " +
                             std::to_string(config.init_max_rate_rad_s) + "; start the log at rest or shorten init_window_s");
  }
  if (config.init_gyro_bias_from_window && init.n_gyro == 0) {
    throw io::InputError(log.file, 0, "gyro_x_rad_s", "init_gyro_bias_from_window: no gyro sample in the init window");
  }
  const bool rest = !full && config.ahrs_tuning.rest.enabled;
  Scorer score;
  score.nees_dof = 0;

  run.columns = estimate_csv_columns(config.filter, rest);
  const std::size_t n_states = full ? static_cast<std::size_t>(estimation::NavModel::StateVector::RowsAtCompileTime)
                                    : static_cast<std::size_t>(estimation::AhrsModel::StateVector::RowsAtCompileTime);
  // run.columns = t_s, the n_states state names, their sigmas, the NIS per kind.

  estimation::AhrsSetup ahrs_setup = config.ahrs_setup;
  if (config.estimate_mag_reference) {
    ahrs_setup.mag_reference_ned = reference_from_still(init);
    ahrs_setup.mag_reference_norm = init.mag_norm;
  }
  std::optional<estimation::AhrsFilter> ahrs;
  std::optional<estimation::FullFilter> nav;
  if (full) {
    nav.emplace(started_full_filter(log, config, init));
    run.summary.mag_reference_ned = nav->mag_reference_ned();
  } else {
    ahrs.emplace(ahrs_setup, config.ahrs_tuning);
    std::optional<Eigen::Vector3d> bias;
    if (config.init_gyro_bias_from_window) bias = init.gyro;
    ahrs->initialise_from_samples(init.time_us, init.acc, init.mag, init.n_acc, bias);
    run.summary.mag_reference_ned = ahrs_setup.reference_ned();
    if (ahrs_setup.mag_reference_norm) run.summary.mag_reference_norm = *ahrs_setup.mag_reference_norm;
  }

  // AHRS: the gyro sample held over the next prediction. Full filter: the shared step (full_step.hpp).
  std::optional<Eigen::Vector3d> last_gyro;
  std::optional<FullStepper> stepper;
  if (full) stepper.emplace(*nav, config.faults, config.ir);
  for (std::size_t k = 0; k < init.next_row; ++k) {
    if (stepper) stepper->hold(log.rows[k]);
    if (log.rows[k].gyro_rad_s) last_gyro = log.rows[k].gyro_rad_s;
  }
  const std::uint64_t score_from_us = init.time_us + static_cast<std::uint64_t>(std::llround(config.score_after_s * 1e6));

  run.summary.init_max_rate_rad_s = init.max_rate;
  run.summary.init_gyro_mean_rad_s = init.gyro;
  const bool hold_current = config.gyro_hold == GyroHold::kCurrent;
  std::vector<double> row(run.columns.size(), kNaN);
  std::uint64_t ahrs_time_backwards = 0;
  for (std::size_t k = init.next_row; k < log.rows.size(); ++k) {
    const records::SensorSample& r = log.rows[k];
    std::fill(row.begin(), row.end(), kNaN);
    const std::size_t nis0 = 1 + 2 * n_states;
    if (full) {
      const FullStepResult step = stepper->step(r);
      if (!step.used) continue;
      std::copy(step.nis.begin(), step.nis.end(), row.begin() + static_cast<std::ptrdiff_t>(nis0));
    } else {
      // A row older than the filter (a time jump back in the log) cannot be used.
      if (const auto t = ahrs->time_us(); t && r.time_us < *t) {
        ++ahrs_time_backwards;
        continue;
      }
      // Propagate to this sample's time with the last gyro sample held (6-10), or this row's own.
      if (hold_current && r.gyro_rad_s) {
        ahrs->predict(r.time_us, *r.gyro_rad_s);
      } else if (last_gyro) {
        ahrs->predict(r.time_us, *last_gyro);
      }
      if (r.acc_m_s2) row[nis0] = ahrs->update_accel(*r.acc_m_s2).nis;
      if (r.mag) row[nis0 + 1] = ahrs->update_mag(*r.mag).nis;
      if (rest && r.gyro_rad_s && r.acc_m_s2) {
        if (const auto res = ahrs->update_rest(*r.gyro_rad_s, *r.acc_m_s2)) row[nis0 + 2] = res->nis;
      }
      if (r.gyro_rad_s) last_gyro = r.gyro_rad_s;
    }

    const Eigen::VectorXd x = full ? Eigen::VectorXd(nav->state()) : Eigen::VectorXd(ahrs->state());
    const Eigen::MatrixXd P = full ? Eigen::MatrixXd(nav->covariance()) : Eigen::MatrixXd(ahrs->covariance());
    row[0] = static_cast<double>(r.time_us) * 1e-6;
    for (std::size_t i = 0; i < n_states; ++i) {
      row[1 + i] = x(static_cast<Eigen::Index>(i));
      row[1 + n_states + i] = std::sqrt(std::max(0.0, P(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(i))));
    }
    run.rows.push_back(row);

    if (!reference || r.time_us < score_from_us) continue;
    const records::ReferenceRow* ref = reference->at(r.time_us);
    if (ref == nullptr) continue;
    const int att = full ? int{estimation::kNavPhi} : int{estimation::kAhrsPhi};
    const Eigen::Vector3d euler = x.segment<3>(att);
    if (ref->moving && !*ref->moving) continue;
    ++score.rows;
    // Error vector over the states the reference has, for RMSE and NEES.
    Eigen::VectorXd e = Eigen::VectorXd::Constant(static_cast<Eigen::Index>(n_states), kNaN);
    auto put = [&](int index, double err) {
      e(index) = err;
      score.add(score.index(run.columns[1 + static_cast<std::size_t>(index)]), err);
    };
    if (full && ref->position_ned_m) for (int i = 0; i < 3; ++i) put(estimation::kNavX + i, x(estimation::kNavX + i) - (*ref->position_ned_m)(i));
    if (full && ref->velocity_body_m_s) for (int i = 0; i < 3; ++i) put(estimation::kNavU + i, x(estimation::kNavU + i) - (*ref->velocity_body_m_s)(i));
    if (full && ref->acc_bias_m_s2) for (int i = 0; i < 3; ++i) put(estimation::kNavBiasAx + i, x(estimation::kNavBiasAx + i) - (*ref->acc_bias_m_s2)(i));
    if (ref->euler_rad) for (int i = 0; i < 3; ++i) put(att + i, wrap(euler(i) - (*ref->euler_rad)(i)));
    const int gb = full ? int{estimation::kNavBiasP} : int{estimation::kAhrsBiasP};
    if (ref->gyro_bias_rad_s) for (int i = 0; i < 3; ++i) put(gb + i, x(gb + i) - (*ref->gyro_bias_rad_s)(i));
    if (ref->q_ned_body) score.add_attitude(math::quat_from_euler(Eigen::Vector3d(euler)), *ref->q_ned_body);
    // NEES over the states the reference has.
    std::vector<Eigen::Index> have;
    for (Eigen::Index i = 0; i < e.size(); ++i) if (!std::isnan(e(i))) have.push_back(i);
    if (!have.empty()) {
      Eigen::VectorXd es(static_cast<Eigen::Index>(have.size()));
      Eigen::MatrixXd Ps(es.size(), es.size());
      for (std::size_t a = 0; a < have.size(); ++a) {
        es(static_cast<Eigen::Index>(a)) = e(have[a]);
        for (std::size_t b = 0; b < have.size(); ++b) Ps(static_cast<Eigen::Index>(a), static_cast<Eigen::Index>(b)) = P(have[a], have[b]);
      }
      score.nees_sum += math::nees(es, Ps);
      ++score.nees_n;
      score.nees_dof = static_cast<int>(have.size());
    }
  }

  EstimateSummary& s = run.summary;
  s.filter = full ? "full" : "ahrs";
  s.engine = full && config.full_tuning.engine == estimation::FilterEngine::kUkf ? "ukf" : "ekf";
  s.sensors_file = log.file;
  if (reference) s.reference_file = reference->file;
  s.rows = run.rows.size();
  s.scored_rows = score.rows;
  s.skipped_rows = log.skipped.size();
  double pos_sq = 0, att_sq = 0;
  std::uint64_t pos_n = 0, att_n = 0;
  for (std::size_t i = 0; i < score.names.size(); ++i) {
    const double r = score.n[i] ? std::sqrt(score.sq[i] / static_cast<double>(score.n[i])) : kNaN;
    s.rmse.push_back({score.names[i], r, score.n[i]});
    const std::string& nm = score.names[i];
    if (nm == "x_m" || nm == "y_m" || nm == "z_m") { pos_sq += score.sq[i]; pos_n += score.n[i]; }
    if (nm == "phi_rad" || nm == "theta_rad" || nm == "psi_rad") { att_sq += score.sq[i]; att_n += score.n[i]; }
  }
  // Position RMSE = RMS of the 3-D error norm; attitude RMSE = RMS over the three angles.
  s.position_rmse_m = pos_n ? std::sqrt(3.0 * pos_sq / static_cast<double>(pos_n)) : kNaN;
  s.attitude_rmse_rad = att_n ? std::sqrt(att_sq / static_cast<double>(att_n)) : kNaN;
  if (score.q_n) {
    const double n = static_cast<double>(score.q_n);
    s.attitude_total_rmse_rad = std::sqrt(score.q_total / n);
    s.attitude_heading_rmse_rad = std::sqrt(score.q_heading / n);
    s.attitude_inclination_rmse_rad = std::sqrt(score.q_incl / n);
  } else {
    s.attitude_total_rmse_rad = s.attitude_heading_rmse_rad = s.attitude_inclination_rmse_rad = kNaN;
  }
  if (score.nees_n) {
    s.mean_nees = score.nees_sum / static_cast<double>(score.nees_n);
    s.nees_dof = score.nees_dof;
    s.nees_bounds = math::chi2_average_interval(0.95, score.nees_dof, static_cast<int>(score.nees_n));
  } else {
    s.mean_nees = kNaN;
  }
  auto add_kind = [&](const std::string& name, const estimation::MeasurementStats& st) {
    KindStats ks;
    ks.name = name;
    ks.accepted = st.accepted;
    ks.rejected = st.rejected;
    ks.invalid = st.invalid;
    ks.ambiguous = st.ambiguous;
    ks.mean_nis = st.mean_nis();
    ks.dof = st.last_dof;
    if (st.nis_count > 0 && st.last_dof > 0) {
      ks.nis_bounds = math::chi2_average_interval(0.95, st.last_dof, static_cast<int>(st.nis_count));
    }
    s.measurements.push_back(ks);
  };
  if (full) {
    s.faults = stepper->faults();
    add_kind("mag", nav->stats(estimation::kFullMag));
    for (int i = 0; i < 6; ++i) {
      add_kind(std::string("ir_") + kIrNames[i], nav->stats(static_cast<estimation::FullMeasurementKind>(estimation::ir_kind(i))));
    }
  } else {
    s.faults.time_backwards_rows = ahrs_time_backwards;
    const estimation::AhrsCounters& c = ahrs->counters();
    s.ahrs_counters = c;
    add_kind("acc", ahrs->stats(estimation::kAhrsAccel));
    s.measurements.back().downweighted = c.acc_downweighted;
    s.measurements.back().rejected_by_check = c.acc_rejected_motion;
    add_kind("mag", ahrs->stats(estimation::kAhrsMag));
    s.measurements.back().rejected_by_check = c.mag_rejected_norm + c.mag_rejected_dip + c.mag_rejected_recovery;
    if (rest) add_kind("rest", ahrs->stats(estimation::kAhrsRest));
  }
  return run;
}

io::JsonObject EstimateSummary::json() const {
  io::JsonObject j;
  j.add("filter", filter);
  j.add("engine", engine);
  if (!sensors_file.empty()) j.add("sensors", sensors_file);
  if (!reference_file.empty()) j.add("reference", reference_file);
  j.add("rows", static_cast<unsigned long long>(rows));
  j.add("scored_rows", static_cast<unsigned long long>(scored_rows));
  j.add("skipped_input_rows", static_cast<unsigned long long>(skipped_rows));
  io::JsonObject r;
  for (const auto& sc : rmse) r.add(sc.name, sc.rmse);
  j.add("rmse", r);
  io::JsonObject agg;
  agg.add("position_m", position_rmse_m).add("attitude_rad", attitude_rmse_rad);
  agg.add("attitude_total_rad", attitude_total_rmse_rad).add("attitude_heading_rad", attitude_heading_rmse_rad);
  agg.add("attitude_inclination_rad", attitude_inclination_rmse_rad);
  agg.add("attitude_total_deg", attitude_total_rmse_rad * 180.0 / std::numbers::pi);
  j.add("rmse_summary", agg);
  io::JsonObject nees;
  nees.add("mean", mean_nees).add("dof", nees_dof).add("lower_95", nees_bounds.lower).add("upper_95", nees_bounds.upper);
  j.add("nees", nees);
  io::JsonObject meas;
  for (const auto& k : measurements) {
    io::JsonObject m;
    m.add("accepted", static_cast<unsigned long long>(k.accepted));
    m.add("rejected", static_cast<unsigned long long>(k.rejected));
    m.add("invalid", static_cast<unsigned long long>(k.invalid));
    m.add("ambiguous", static_cast<unsigned long long>(k.ambiguous));
    m.add("downweighted", static_cast<unsigned long long>(k.downweighted));
    m.add("rejected_by_check", static_cast<unsigned long long>(k.rejected_by_check));
    m.add("mean_nis", k.mean_nis).add("dof", k.dof);
    m.add("nis_lower_95", k.nis_bounds.lower).add("nis_upper_95", k.nis_bounds.upper);
    meas.add(k.name, m);
  }
  j.add("measurements", meas);
  if (filter == "full") j.add("faults", faults.json());
  j.add("mag_reference_ned", std::vector<double>{mag_reference_ned(0), mag_reference_ned(1), mag_reference_ned(2)});
  j.add("mag_reference_norm", mag_reference_norm);
  io::JsonObject init;
  init.add("max_rate_rad_s", init_max_rate_rad_s);
  init.add("gyro_mean_rad_s", std::vector<double>{init_gyro_mean_rad_s(0), init_gyro_mean_rad_s(1), init_gyro_mean_rad_s(2)});
  j.add("init_window", init);
  if (ahrs_counters) {
    const estimation::AhrsCounters& c = *ahrs_counters;
    io::JsonObject a;
    a.add("acc_downweighted", static_cast<unsigned long long>(c.acc_downweighted));
    a.add("acc_rejected_motion", static_cast<unsigned long long>(c.acc_rejected_motion));
    a.add("mag_rejected_norm", static_cast<unsigned long long>(c.mag_rejected_norm));
    a.add("mag_rejected_dip", static_cast<unsigned long long>(c.mag_rejected_dip));
    a.add("mag_rejected_recovery", static_cast<unsigned long long>(c.mag_rejected_recovery));
    a.add("rest_samples", static_cast<unsigned long long>(c.rest_samples));
    j.add("ahrs_checks", a);
  }
  return j;
}

void write_estimate(const EstimateRun& run, const std::string& out_dir) {
  io::CsvWriter csv(out_dir + "/estimate.csv", run.columns);
  for (const auto& r : run.rows) csv.row(r.data(), r.size());
  csv.commit();
  io::write_text_file(out_dir + "/summary.json", run.summary.json().str() + "\n");
}

}  // namespace quadnav::replay
