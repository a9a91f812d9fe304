#include "quadnav/replay/estimate.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <numbers>
#include <optional>
#include <utility>

#include "quadnav/estimation/initialisation.hpp"
#include "quadnav/estimation/so3.hpp"
#include "quadnav/io/error.hpp"
#include "quadnav/math/rotation.hpp"
#include "quadnav/math/statistics.hpp"
#include "quadnav/math/time.hpp"
#include "quadnav/replay/start.hpp"

namespace quadnav::replay {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

struct InitSamples {
  std::uint64_t time_us{0};
  std::size_t next_row{0};
  estimation::StillWindow still;  // specific force, unit field, ranges
  Eigen::Vector3d acc{0, 0, 0}, mag{0, 0, 0}, gyro{0, 0, 0};  // means: still's two, the gyro's
  int n_acc{0}, n_gyro{0};
  double mag_norm{0.0};  // mean raw norm, data unit
  double max_rate{0.0};
};

InitSamples collect_init(const records::SensorLog& log, double window_s) {
  InitSamples s;
  const std::uint64_t t0 = log.rows.front().time_us;
  const std::uint64_t end = t0 + math::to_microseconds(window_s);
  std::size_t k = 0;
  for (; k < log.rows.size() && (log.rows[k].time_us <= end || s.still.acc_samples() == 0 || s.still.mag_samples() == 0);
       ++k) {
    const records::SensorSample& r = log.rows[k];
    if (r.acc_m_s2) s.still.add_acc(*r.acc_m_s2);
    if (r.mag) { s.still.add_unit_mag(r.mag->normalized()); s.mag_norm += r.mag->norm(); }
    if (r.gyro_rad_s) { s.gyro += *r.gyro_rad_s; s.max_rate = std::max(s.max_rate, r.gyro_rad_s->norm()); ++s.n_gyro; }
    s.still.add_ranges(r.ir_m);
    s.time_us = r.time_us;
  }
  if (s.still.acc_samples() == 0) throw io::InputError(log.file, 0, "acc_x_m_s2", "no accelerometer sample to initialise the filter");
  if (s.still.mag_samples() == 0) throw io::InputError(log.file, 0, "mag_x", "no magnetometer sample to initialise the filter");
  s.n_acc = s.still.acc_samples();
  s.acc = s.still.mean_acc();
  s.mag = s.still.mean_mag();
  // Input errors of the log, named here rather than by the filters' argument checks.
  const std::size_t first_line = log.rows.front().line;
  if (!(s.acc.norm() > 0.0)) {
    throw io::InputError(log.file, first_line, "acc_x_m_s2",
                         "the accelerometer reads zero over the init window: no gravity to level the filter by");
  }
  if (!(s.mag.norm() > 0.0)) {
    throw io::InputError(log.file, first_line, "mag_x", "the magnetometer reads zero over the init window: no heading");
  }
  s.mag_norm /= s.still.mag_samples();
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

// Running sums of the scores, indexed by the filter's state (StateGroup::first + axis).
struct Scorer {
  explicit Scorer(std::size_t n_states) : sq(n_states, 0.0), n(n_states, 0) {}
  std::vector<double> sq;
  std::vector<std::uint64_t> n;
  double q_total{0}, q_heading{0}, q_incl{0};
  std::uint64_t q_n{0};
  double nees_sum{0};
  std::uint64_t nees_n{0};
  int nees_dof{0};
  std::uint64_t rows{0};
  void add(Eigen::Index i, double e) {
    sq[static_cast<std::size_t>(i)] += e * e;
    ++n[static_cast<std::size_t>(i)];
  }
  void add_attitude(const math::EarthAttitudeError& e) {
    q_total += e.total_rad * e.total_rad;
    q_heading += e.heading_rad * e.heading_rad;
    q_incl += e.inclination_rad * e.inclination_rad;
    ++q_n;
  }
  // One row's NEES of a 3-dof group against the 99 % bound of one row.
  struct Consistency {
    double sum{0};
    std::uint64_t n{0}, inside{0};
    void add(double nees) {
      sum += nees;
      ++n;
      if (nees <= kBound99) ++inside;
    }
    EstimateSummary::Consistency summary() const {
      EstimateSummary::Consistency c;
      c.rows = n;
      if (n) {
        c.mean_nees = sum / static_cast<double>(n);
        c.inside_99 = static_cast<double>(inside) / static_cast<double>(n);
      }
      return c;
    }
    static inline const double kBound99 = math::chi2_quantile(0.99, 3);
  };
  Consistency attitude, position;
  /// The RMS over the group's three components from `first` times sqrt(per): per 3 gives the RMS
  /// of the 3-D error norm, per 1 the RMS over the components (NaN if it was never scored).
  double group_rmse(int first, double per) const {
    double sum = 0.0;
    std::uint64_t count = 0;
    for (int k = 0; k < 3; ++k) {
      sum += sq[static_cast<std::size_t>(first + k)];
      count += n[static_cast<std::size_t>(first + k)];
    }
    return count ? std::sqrt(per * sum / static_cast<double>(count)) : kNaN;
  }
};

// The reference's value of a quantity, if it has it.
const std::optional<Eigen::Vector3d>& reference_value(const records::ReferenceRow& ref, estimation::Quantity q) {
  switch (q) {
    case estimation::Quantity::kPosition: return ref.position_ned_m;
    case estimation::Quantity::kVelocityBody: return ref.velocity_body_m_s;
    case estimation::Quantity::kAccBias: return ref.acc_bias_m_s2;
    case estimation::Quantity::kEuler: return ref.euler_rad;
    case estimation::Quantity::kGyroBias: return ref.gyro_bias_rad_s;
  }
  return ref.position_ned_m;
}

using Vec3Field = std::optional<Eigen::Vector3d> records::SensorSample::*;

// The median interval [us] between the rows of the log's first `rows` rows that have `field`; none
// with fewer than two such rows.
std::optional<std::uint64_t> median_interval_us(const records::SensorLog& log, Vec3Field field, std::size_t rows) {
  std::vector<std::uint64_t> dts;
  std::optional<std::uint64_t> prev;
  for (std::size_t k = 0; k < rows && k < log.rows.size(); ++k) {
    if (!(log.rows[k].*field)) continue;
    if (prev && log.rows[k].time_us > *prev) dts.push_back(log.rows[k].time_us - *prev);
    prev = log.rows[k].time_us;
  }
  if (dts.empty()) return std::nullopt;
  std::nth_element(dts.begin(), dts.begin() + static_cast<std::ptrdiff_t>(dts.size() / 2), dts.end());
  return dts[dts.size() / 2];
}

// The IMU guard's nominal period, if not set: the median gyro interval of the init window.
estimation::FullTuning with_imu_period(estimation::FullTuning t, const records::SensorLog& log, std::size_t init_rows) {
  if (t.imu_guard.nominal_period_s > 0.0) return t;
  if (const auto dt = median_interval_us(log, &records::SensorSample::gyro_rad_s, init_rows)) {
    t.imu_guard.nominal_period_s = math::to_seconds(*dt);
  }
  return t;
}

}  // namespace

std::unique_ptr<StartedRun> start_run(const records::SensorLog& log, const EstimateConfig& config, bool imu_delayed) {
  if (config.imu_delay_s != 0.0 && !imu_delayed) {
    throw io::InputError("", 0, "imu_delay_s",
                         "a filter stepped sample by sample reads no sample ahead; the batch estimate applies the IMU's delay");
  }
  const InitSamples init = collect_init(log, config.init_window_s);
  if (init.max_rate > config.init_max_rate_rad_s) {
    throw io::InputError(log.file, 0, "gyro",
                         "the init window (first " + std::to_string(config.init_window_s) +
                             " s) is not still: gyro rate " + std::to_string(init.max_rate) + " rad/s > init_max_rate_rad_s " +
                             std::to_string(config.init_max_rate_rad_s) + "; start the log at rest or shorten init_window_s");
  }
  if (config.init_gyro_bias_from_window && init.n_gyro == 0) {
    throw io::InputError(log.file, 0, "gyro_x_rad_s", "init_gyro_bias_from_window: no gyro sample in the init window");
  }
  auto s = std::make_unique<StartedRun>();
  if (config.filter == FilterKind::kFull) {
    estimation::FullSetup full_setup = config.full_setup;
    if (config.estimate_mag_reference) full_setup.mag_reference_ned = reference_from_still(init);
    s->nav.emplace(full_setup, with_imu_period(config.full_tuning, log, init.next_row));
    s->nav->initialise_from_samples(init.time_us, init.acc, init.mag, init.still.mean_ranges(config.ir), init.n_acc);
    s->mag_reference_ned = s->nav->mag_reference_ned();
    s->runner = std::make_unique<estimation::FullRunner>(*s->nav, config.faults, config.ir, config.gyro_hold);
  } else {
    estimation::AhrsSetup ahrs_setup = config.ahrs_setup;
    if (config.estimate_mag_reference) {
      ahrs_setup.mag_reference_ned = reference_from_still(init);
      ahrs_setup.mag_reference_norm = init.mag_norm;
    }
    s->ahrs.emplace(ahrs_setup, config.ahrs_tuning);
    std::optional<Eigen::Vector3d> bias;
    if (config.init_gyro_bias_from_window) bias = init.gyro;
    s->ahrs->initialise_from_samples(init.time_us, init.acc, init.mag, init.n_acc, bias);
    s->mag_reference_ned = ahrs_setup.reference_ned();
    s->mag_reference_norm = ahrs_setup.mag_reference_norm;
    s->runner = std::make_unique<estimation::AhrsRunner>(*s->ahrs, config.gyro_hold, estimation::ValidityConfig{},
                                                         config.faults.mag_fusion_timeout_s);
  }
  for (std::size_t k = 0; k < init.next_row; ++k) s->runner->hold(log.rows[k]);
  s->next_row = init.next_row;
  s->init_time_us = init.time_us;
  s->init_max_rate_rad_s = init.max_rate;
  s->init_gyro_mean_rad_s = init.gyro;
  return s;
}

records::SensorLog with_imu_delay(const records::SensorLog& log, double delay_s,
                                  const estimation::ImuGuardConfig* guard, std::uint64_t* unread) {
  records::SensorLog out = log;
  if (unread) *unread = 0;
  if (delay_s == 0.0) return out;
  const double delay_us = static_cast<double>(std::llround(delay_s * 1e6));
  // One sensor at a time: its rows' times and values, each row's value read at t + delay.
  // `clipped`: whether an axis value is at the guard's clip level (ImuGuardConfig::gyro_clipped,
  // acc_clipped): such an axis reads the limit whatever the motion was, and stays as it is, so that
  // the guard sees it clipped.
  const auto shift = [&](Vec3Field field, const auto& clipped) {
    std::vector<std::size_t> rows;
    for (std::size_t k = 0; k < log.rows.size(); ++k) {
      if (log.rows[k].*field) rows.push_back(k);
    }
    const std::optional<std::uint64_t> period = median_interval_us(log, field, log.rows.size());
    if (!period) return;  // fewer than two samples
    const auto period_us = static_cast<double>(*period);
    std::size_t j = 0;  // the last of the sensor's rows at or before the target time
    for (const std::size_t k : rows) {
      const double target = static_cast<double>(log.rows[k].time_us) + delay_us;
      while (j + 1 < rows.size() && static_cast<double>(log.rows[rows[j + 1]].time_us) <= target) ++j;
      std::optional<Eigen::Vector3d>& cell = out.rows[k].*field;
      const double ta = static_cast<double>(log.rows[rows[j]].time_us);
      const Eigen::Vector3d& va = *(log.rows[rows[j]].*field);
      if (target < ta || (j + 1 == rows.size() && target > ta)) {
        cell.reset();  // before the first or after the last sample: nothing to read
        if (unread) ++*unread;
        continue;
      }
      if (target == ta) {
        cell = va;
        continue;
      }
      const double tb = static_cast<double>(log.rows[rows[j + 1]].time_us);
      const Eigen::Vector3d& vb = *(log.rows[rows[j + 1]].*field);
      if (tb - ta > 2.0 * period_us) {
        // Across a gap nothing is invented: the nearer sample if within half a period, else none.
        const bool near_a = target - ta <= tb - target;
        if ((near_a ? target - ta : tb - target) <= 0.5 * period_us) {
          cell = near_a ? va : vb;
        } else {
          cell.reset();
          if (unread) ++*unread;
        }
        continue;
      }
      const double w = (target - ta) / (tb - ta);
      Eigen::Vector3d v;
      for (int i = 0; i < 3; ++i) {
        v(i) = clipped(va(i)) ? va(i) : clipped(vb(i)) ? vb(i) : (1.0 - w) * va(i) + w * vb(i);  // NaN stays NaN
      }
      cell = v;
    }
  };
  const bool guarded = guard != nullptr && guard->enabled;
  shift(&records::SensorSample::gyro_rad_s, [&](double v) { return guarded && guard->gyro_clipped(v); });
  shift(&records::SensorSample::acc_m_s2, [&](double v) { return guarded && guard->acc_clipped(v); });
  return out;
}

EstimateRun run_estimate(const records::SensorLog& log, const EstimateConfig& config, const records::ReferenceLog* reference,
                         const StepObserver& observe) {
  EstimateRun run;
  const bool full = config.filter == FilterKind::kFull;
  // The IMU read imu_delay_s after each row's time (with_imu_delay); the log itself is untouched.
  std::optional<records::SensorLog> delayed;
  EstimateSummary& s = run.summary;
  if (config.imu_delay_s != 0.0) {
    s.imu_delay_s = config.imu_delay_s;
    delayed = with_imu_delay(log, config.imu_delay_s, full ? &config.full_tuning.imu_guard : nullptr, &s.imu_cells_unread);
  }
  const records::SensorLog& in = delayed ? *delayed : log;

  // The filter, initialised from the init window, behind its runner.
  const std::unique_ptr<StartedRun> started = start_run(in, config, delayed.has_value());
  estimation::FilterRunner& runner = *started->runner;
  s.mag_reference_ned = started->mag_reference_ned;
  if (started->mag_reference_norm) s.mag_reference_norm = *started->mag_reference_norm;
  run.schema = runner.schema();
  run.error_schema.states = run.schema.states;
  const auto n_states = static_cast<Eigen::Index>(run.schema.states.size());
  if (observe) observe(nullptr, runner);
  const std::uint64_t score_from_us = started->init_time_us + math::duration_us(config.score_after_s);
  s.init_max_rate_rad_s = started->init_max_rate_rad_s;
  s.init_gyro_mean_rad_s = started->init_gyro_mean_rad_s;

  Scorer score(run.schema.states.size());
  records::EstimateRow row(run.schema);
  std::vector<std::string> kind_names;
  std::vector<int> kind_dof;
  for (const records::MeasurementColumns& kc : run.schema.kinds) {
    kind_names.push_back(kc.name);
    kind_dof.push_back(kc.dim());
  }
  estimation::VerdictBuilder verdict(config.verdict, run.schema.validity, kind_names, kind_dof);
  std::vector<bool> valid(run.schema.validity.size());
  std::vector<double> nis(kind_names.size());
  for (std::size_t k = started->next_row; k < in.rows.size(); ++k) {
    const records::SensorSample& r = in.rows[k];
    if (!runner.step(r, row)) continue;
    if (observe) observe(&r, runner);
    run.rows.push_back(row.cells());
    // The row's validity flags and NIS for the verdict; its NEES is added below when scored.
    const std::vector<double>& cells = row.cells();
    for (std::size_t g = 0; g < valid.size(); ++g) valid[g] = cells[run.schema.validity_offset() + g] == 1.0;
    for (std::size_t i = 0; i < nis.size(); ++i) nis[i] = cells[run.schema.nis_offset() + i];
    double row_nees = kNaN;
    int row_nees_dof = 0;
    const auto add_verdict_row = [&] { verdict.add_row(r.time_us, valid, row_nees, row_nees_dof, nis); };

    if (!reference || r.time_us < score_from_us) {
      add_verdict_row();
      continue;
    }
    const records::ReferenceRow* ref = reference->at(r.time_us);
    if (ref == nullptr || (ref->moving && !*ref->moving)) {
      add_verdict_row();
      continue;
    }
    ++score.rows;
    const Eigen::VectorXd x = runner.state();
    // Error over the states the reference has, for RMSE and NEES.
    Eigen::VectorXd e = Eigen::VectorXd::Constant(n_states, kNaN);
    for (const estimation::StateGroup& g : runner.groups()) {
      const std::optional<Eigen::Vector3d>& want = reference_value(*ref, g.quantity);
      if (!want) continue;
      for (int i = 0; i < 3; ++i) {
        const double err = x(g.first + i) - (*want)(i);
        e(g.first + i) = g.quantity == estimation::Quantity::kEuler ? wrap(err) : err;
        score.add(g.first + i, e(g.first + i));
      }
    }
    std::vector<double> error_row{math::to_seconds(r.time_us)};
    error_row.resize(run.error_schema.width(), kNaN);
    for (Eigen::Index i = 0; i < n_states; ++i) error_row[1 + static_cast<std::size_t>(i)] = e(i);
    // The BROAD attitude metric and the attitude NEES wherever the reference has an attitude: the
    // earth-frame error R_ref = Exp(dtheta) R and its covariance, defined at any tilt.
    if (ref->q_ned_body) {
      const Eigen::Quaterniond q = runner.attitude();
      const math::EarthAttitudeError ae = math::attitude_error_earth(q, *ref->q_ned_body);
      score.add_attitude(ae);
      error_row[run.error_schema.attitude_offset()] = ae.total_rad;
      error_row[run.error_schema.attitude_offset() + 1] = ae.heading_rad;
      error_row[run.error_schema.attitude_offset() + 2] = ae.inclination_rad;
      const Eigen::Vector3d dtheta = estimation::vector_from_quaternion(*ref->q_ned_body * q.conjugate());
      const double nees = math::nees(dtheta, runner.attitude_error_covariance());
      score.attitude.add(nees);
      error_row[run.error_schema.nees_offset()] = nees;
    }
    // NEES over the states the reference has.
    std::vector<Eigen::Index> have;
    for (Eigen::Index i = 0; i < e.size(); ++i) if (!std::isnan(e(i))) have.push_back(i);
    const Eigen::MatrixXd P = runner.covariance();
    for (const estimation::StateGroup& g : runner.groups()) {
      if (g.quantity != estimation::Quantity::kPosition || std::isnan(e(g.first))) continue;
      const double nees = math::nees(Eigen::Vector3d(e.segment<3>(g.first)), Eigen::Matrix3d(P.block<3, 3>(g.first, g.first)));
      score.position.add(nees);
      error_row[run.error_schema.nees_offset() + 1] = nees;
    }
    if (!have.empty()) {
      Eigen::VectorXd es(static_cast<Eigen::Index>(have.size()));
      Eigen::MatrixXd Ps(es.size(), es.size());
      for (std::size_t a = 0; a < have.size(); ++a) {
        es(static_cast<Eigen::Index>(a)) = e(have[a]);
        for (std::size_t b = 0; b < have.size(); ++b) Ps(static_cast<Eigen::Index>(a), static_cast<Eigen::Index>(b)) = P(have[a], have[b]);
      }
      row_nees = math::nees(es, Ps);
      row_nees_dof = static_cast<int>(have.size());
      score.nees_sum += row_nees;
      ++score.nees_n;
      score.nees_dof = row_nees_dof;
      error_row[run.error_schema.nees_offset() + 2] = row_nees;
      error_row[run.error_schema.nees_offset() + 3] = row_nees_dof;
    }
    run.error_rows.push_back(std::move(error_row));
    add_verdict_row();
  }

  s.filter = full ? "full" : "ahrs";
  s.engine = full && config.full_tuning.engine == estimation::FilterEngine::kUkf ? "ukf" : "ekf";
  s.sensors_file = log.file;
  if (reference) s.reference_file = reference->file;
  s.rows = run.rows.size();
  s.scored_rows = score.rows;
  s.skipped_rows = log.skipped.size();
  for (std::size_t i = 0; i < score.sq.size(); ++i) {
    if (score.n[i] == 0) continue;
    s.rmse.push_back({run.schema.states[i], static_cast<int>(i), std::sqrt(score.sq[i] / static_cast<double>(score.n[i])),
                      score.n[i]});
  }
  // Position (and every other group) RMSE = RMS of the 3-D error norm; attitude RMSE = RMS over
  // the three angles.
  s.position_rmse_m = s.velocity_rmse_m_s = s.acc_bias_rmse_m_s2 = s.gyro_bias_rmse_rad_s = s.euler_rms_rad = kNaN;
  for (const estimation::StateGroup& g : runner.groups()) {
    const double r = score.group_rmse(g.first, 3.0);
    switch (g.quantity) {
      case estimation::Quantity::kPosition: s.position_rmse_m = r; break;
      case estimation::Quantity::kVelocityBody: s.velocity_rmse_m_s = r; break;
      case estimation::Quantity::kAccBias: s.acc_bias_rmse_m_s2 = r; break;
      case estimation::Quantity::kGyroBias: s.gyro_bias_rmse_rad_s = r; break;
      case estimation::Quantity::kEuler: s.euler_rms_rad = score.group_rmse(g.first, 1.0); break;
    }
  }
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
  s.attitude_consistency = score.attitude.summary();
  s.position_consistency = score.position.summary();
  for (const estimation::KindReport& k : runner.kinds()) {
    KindStats ks;
    ks.name = k.name;
    ks.accepted = k.stats.accepted;
    ks.rejected = k.stats.rejected;
    ks.invalid = k.stats.invalid;
    ks.ambiguous = k.stats.ambiguous;
    ks.downweighted = k.downweighted;
    ks.rejected_by_check = k.rejected_by_check;
    ks.mean_nis = k.stats.mean_nis();
    ks.dof = k.stats.last_dof;
    if (k.stats.nis_count > 0 && k.stats.last_dof > 0) {
      ks.nis_bounds = math::chi2_average_interval(0.95, k.stats.last_dof, static_cast<int>(k.stats.nis_count));
    }
    s.measurements.push_back(ks);
  }
  s.faults = runner.faults();
  if (started->ahrs) s.ahrs_counters = started->ahrs->counters();
  s.profile = estimation::profile_name(config.profile);
  verdict.add_events(runner.events());
  estimation::add_fault_degradations(s.faults, s.skipped_rows, verdict);
  s.verdict = verdict.finish();
  return run;
}

std::pair<double, double> apply_window(records::SensorLog& log, const std::string& spec,
                                       const records::ReferenceLog* reference) {
  const auto fail = [&](const std::string& why) { throw io::InputError("", 0, "--window", why); };
  double from = -std::numeric_limits<double>::infinity();
  double to = std::numeric_limits<double>::infinity();
  if (spec == "reference") {
    if (!reference) fail("`reference` needs --reference");
    const auto seen = [](const records::ReferenceRow& r) { return r.position_ned_m || r.q_ned_body; };
    const auto first = std::find_if(reference->rows.begin(), reference->rows.end(), seen);
    const auto last = std::find_if(reference->rows.rbegin(), reference->rows.rend(), seen);
    if (first == reference->rows.end()) fail("the reference " + reference->file + " has no row with a position or an attitude");
    from = math::to_seconds(first->time_us);
    to = math::to_seconds(last->time_us);
  } else {
    const std::size_t colon = spec.find(':');
    if (colon == std::string::npos) fail("'" + spec + "' is not FROM:TO (seconds) or `reference`");
    const auto number = [&](const std::string& text, double& v) {
      if (text.empty()) return;
      std::size_t used = 0;
      try {
        v = std::stod(text, &used);
      } catch (const std::exception&) {
        used = 0;
      }
      if (used != text.size() || !std::isfinite(v)) fail("'" + text + "' in '" + spec + "' is not a number of seconds");
    };
    number(spec.substr(0, colon), from);
    number(spec.substr(colon + 1), to);
    if (!(from <= to)) fail("'" + spec + "': FROM is after TO");
  }
  const double first_s = log.rows.empty() ? 0.0 : math::to_seconds(log.rows.front().time_us);
  const double last_s = log.rows.empty() ? 0.0 : math::to_seconds(log.rows.back().time_us);
  std::erase_if(log.rows, [&](const records::SensorSample& r) {
    const double t = math::to_seconds(r.time_us);
    return t < from || t > to;
  });
  if (log.rows.empty()) {
    char why[200];
    std::snprintf(why, sizeof why, "'%s' leaves no row of %s (its rows span %.6g to %.6g s)", spec.c_str(),
                  log.file.c_str(), first_s, last_s);
    fail(why);
  }
  return {math::to_seconds(log.rows.front().time_us), math::to_seconds(log.rows.back().time_us)};
}

io::JsonObject EstimateSummary::json() const {
  io::JsonObject j;
  j.add("filter", filter);
  j.add("engine", engine);
  if (!sensors_file.empty()) j.add("sensors", sensors_file);
  if (!reference_file.empty()) j.add("reference", reference_file);
  if (setup) j.add("setup", *setup);
  if (window_s) j.add("window_s", std::vector<double>{window_s->first, window_s->second});
  if (imu_delay_s != 0.0) {
    j.add("imu_delay_s", imu_delay_s);
    j.add("imu_cells_unread", static_cast<unsigned long long>(imu_cells_unread));
  }
  j.add("rows", static_cast<unsigned long long>(rows));
  j.add("scored_rows", static_cast<unsigned long long>(scored_rows));
  j.add("skipped_input_rows", static_cast<unsigned long long>(skipped_rows));
  io::JsonObject r;
  for (const auto& sc : rmse) r.add(sc.name, sc.rmse);
  j.add("rmse", r);
  io::JsonObject agg;
  agg.add("position_m", position_rmse_m).add("euler_rms_rad", euler_rms_rad);
  agg.add("attitude_total_rad", attitude_total_rmse_rad).add("attitude_heading_rad", attitude_heading_rmse_rad);
  agg.add("attitude_inclination_rad", attitude_inclination_rmse_rad);
  agg.add("attitude_total_deg", math::rad_to_deg(attitude_total_rmse_rad));
  j.add("rmse_summary", agg);
  io::JsonObject nees;
  nees.add("mean", mean_nees).add("dof", nees_dof).add("lower_95", nees_bounds.lower).add("upper_95", nees_bounds.upper);
  j.add("nees", nees);
  // The attitude and position on their own: how often their 3-dof NEES is inside one row's 99 % bound.
  io::JsonObject consistency;
  for (const auto& [name, c] : {std::pair{"attitude", &attitude_consistency}, std::pair{"position", &position_consistency}}) {
    if (c->rows == 0) continue;
    io::JsonObject o;
    o.add("rows", c->rows).add("mean_nees", c->mean_nees).add("inside_99", c->inside_99);
    consistency.add(name, o);
  }
  j.add("consistency", consistency);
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
  if (filter == "full") {
    j.add("faults", faults.json());
  } else {
    // The AHRS's fault handling: rows back in time, the magnetometer's fusion timeout.
    io::JsonObject f;
    f.add("mag_fusion_timeout_resets", static_cast<unsigned long long>(faults.mag_fusion_timeout_resets));
    f.add("time_backwards_rows", static_cast<unsigned long long>(faults.time_backwards_rows));
    j.add("faults", f);
  }
  j.add("profile", profile);
  j.add("verdict", estimation::verdict_name(verdict.verdict));
  j.add("verdict_detail", verdict.json());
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
  records::EstimateCsvWriter csv(out_dir + "/estimate.csv", run.schema);
  for (const auto& r : run.rows) csv.write(r);
  std::optional<io::CsvWriter> errors;
  if (!run.error_rows.empty()) {
    errors.emplace(out_dir + "/errors.csv", run.error_schema.columns());
    for (const auto& r : run.error_rows) errors->row(r.data(), r.size());
  }
  csv.commit();
  if (errors) errors->commit();
  io::write_text_file(out_dir + "/summary.json", run.summary.json().str() + "\n");
}

}  // namespace quadnav::replay
