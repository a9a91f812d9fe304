#pragma once
// The continuous-discrete Extended Kalman Filter engine (6-1), generic over a process model with
// static dimensions and over measurement models (one file each under measurements/).
//
// Prediction (6-9, 6-10): x <- x + int f(x, u) dt by Euler (as the thesis) or RK4, with the
// input held over the step. Covariance (6-11): P <- A P A^T + Qd with F = df/dx (6-14) and
// G = df/dw (6-15) at the state before the step, and either
//   - Van Loan (default): A = e^{F dt}, Qd = int_0^dt e^{F s} G Qc G^T e^{F^T s} ds, or
//   - the thesis (6-12, 6-13): A = e^{F dt}, W = (int A dt) G, Qd = W (Qc / dt) W^T,
// each evaluated by a truncated series that exploits the sparsity of F (used while it converges
// to series_tolerance) or by Pade expm of a block matrix (exact).
// Update: Joseph form for each measurement as it arrives, as sequential scalar updates when R is
// diagonal (equivalent to the batch update at one linearisation point), NIS recorded, optional
// chi-square gate; P symmetrised and checked finite after every step.

#include <array>
#include <cmath>
#include <concepts>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include "quadnav/math/linalg.hpp"
#include "quadnav/math/statistics.hpp"

namespace quadnav::estimation {

/// Typedefs of a process model with N states, U inputs and L process-noise components.
template <int N, int U, int L>
struct ModelTraits {
  static constexpr int kStates = N;
  static constexpr int kInputs = U;
  static constexpr int kNoise = L;
  using StateVector = Eigen::Matrix<double, N, 1>;
  using StateMatrix = Eigen::Matrix<double, N, N>;
  using InputVector = Eigen::Matrix<double, U, 1>;
  using NoiseVector = Eigen::Matrix<double, L, 1>;
  using NoiseMatrix = Eigen::Matrix<double, N, L>;
};

/// A process model: x_dot = f(x, u, w), its Jacobians F = df/dx and G = df/dw at w = 0, the
/// diagonal of the continuous-time noise spectral density Qc, and normalise() (angle wrapping).
template <class M>
concept ProcessModel = requires(const M m, const typename M::StateVector& x,
                                const typename M::InputVector& u, const typename M::NoiseVector& w,
                                typename M::StateVector& x_mut, typename M::StateMatrix& F,
                                typename M::NoiseMatrix& G) {
  { m.derivative(x, u, w) } -> std::convertible_to<typename M::StateVector>;
  m.jacobians(x, u, F, G);
  { m.noise_psd() } -> std::convertible_to<typename M::NoiseVector>;
  m.normalise(x_mut);
};

/// A measurement model for an N-state filter: h(x) and H = dh/dx (evaluate returns false where
/// the model is undefined, e.g. a ray parallel to its wall), the diagonal of R, and its kind (an
/// index into the filter's per-kind counters and gates).
template <class Meas, int N>
concept MeasurementModel =
    requires(const Meas m, const Eigen::Matrix<double, N, 1>& x,
             Eigen::Matrix<double, Meas::kDim, 1>& h, Eigen::Matrix<double, Meas::kDim, N>& H) {
      { m.evaluate(x, h, H) } -> std::same_as<bool>;
      { m.noise_variance() } -> std::convertible_to<Eigen::Matrix<double, Meas::kDim, 1>>;
      { m.kind() } -> std::convertible_to<int>;
    };

enum class Integrator { kEuler, kRk4 };
enum class Discretisation { kVanLoan, kThesis };
/// kAuto: series while it converges, Pade otherwise; kPade: always exact; kSeries: series only
/// (throws if it does not converge).
enum class ExpmMethod { kAuto, kPade, kSeries };

struct EkfOptions {
  Integrator integrator{Integrator::kEuler};                 // (6-10)
  Discretisation discretisation{Discretisation::kVanLoan};   // Van Loan or (6-12, 6-13)
  ExpmMethod expm{ExpmMethod::kAuto};
  double series_tolerance{1e-9};  // relative size of the last series term kept
  int series_max_terms{12};
  bool sequential_scalar_updates{true};  // for measurements with diagonal R
};

/// Chi-square innovation gate of one measurement kind: reject when NIS > chi2inv(probability, m).
struct GateConfig {
  bool enabled{false};
  double probability{0.999};
};

enum class UpdateStatus { kAccepted, kRejected, kInvalid, kAmbiguous };

constexpr int kMaxMeasurementDim = 6;
using InnovationVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxMeasurementDim, 1>;

/// Counters and the last innovation of one measurement kind.
struct MeasurementStats {
  std::uint64_t accepted{0};
  std::uint64_t rejected{0};  // by the gate
  std::uint64_t invalid{0};   // non-finite sample or model undefined at the estimate
  std::uint64_t ambiguous{0}; // UKF: the sigma points disagree on the data association (skipped)
  InnovationVector last_innovation;
  double last_nis{std::numeric_limits<double>::quiet_NaN()};
  int last_dof{0};
  double nis_sum{0.0};        // over every gated sample (accepted and rejected)
  std::uint64_t nis_count{0};
  double mean_nis() const {
    return nis_count > 0 ? nis_sum / static_cast<double>(nis_count)
                         : std::numeric_limits<double>::quiet_NaN();
  }
};

/// What one update did, with its aid-source record (PX4 EKF2's estimator_aid_source): the
/// innovation y = z - h(x) and the diagonal of its covariance S, set whenever the update got as
/// far as computing them (accepted or rejected by the gate), empty otherwise.
struct UpdateResult {
  UpdateStatus status{UpdateStatus::kInvalid};
  double nis{std::numeric_limits<double>::quiet_NaN()};
  int dof{0};
  InnovationVector innovation;
  InnovationVector innovation_variance;  // diag(S)
};

/// Gates, thresholds and counters of `Kinds` measurement kinds: the bookkeeping shared by the
/// EKF and UKF engines.
template <int Kinds>
class MeasurementLedger {
 public:
  MeasurementLedger() {
    for (int k = 0; k < Kinds; ++k) set_gate(k, GateConfig{});
  }
  void set_gate(int kind, const GateConfig& gate) {
    check_kind(kind);
    if (!(gate.probability > 0.0 && gate.probability < 1.0)) {
      throw std::invalid_argument("gate probability must be in (0, 1), got " +
                                  std::to_string(gate.probability));
    }
    gates_[kind] = gate;
    for (int m = 1; m <= kMaxMeasurementDim; ++m) {
      thresholds_[kind][m] = math::chi2_quantile(gate.probability, m);
    }
  }
  const GateConfig& gate(int kind) const { return gates_[check_kind(kind)]; }
  double gate_threshold(int kind, int dim) const { return thresholds_[check_kind(kind)][dim]; }
  const MeasurementStats& stats(int kind) const { return stats_[check_kind(kind)]; }
  MeasurementStats& mutable_stats(int kind) { return stats_[check_kind(kind)]; }
  void clear_stats() { stats_ = {}; }
  /// Records innovation y with its NIS for `kind`; returns true (and counts it) when the gate
  /// rejects it.
  template <int M>
  bool record_innovation(int kind, const Eigen::Matrix<double, M, 1>& y, double nis_value) {
    MeasurementStats& st = stats_[kind];
    st.last_innovation = y;
    st.last_nis = nis_value;
    st.last_dof = M;
    st.nis_sum += nis_value;
    ++st.nis_count;
    if (gates_[kind].enabled && nis_value > thresholds_[kind][M]) {
      ++st.rejected;
      return true;
    }
    return false;
  }
  static int check_kind(int kind) {
    if (kind < 0 || kind >= Kinds) {
      throw std::out_of_range("measurement kind " + std::to_string(kind) + " out of range");
    }
    return kind;
  }

 private:
  std::array<GateConfig, Kinds> gates_{};
  std::array<std::array<double, kMaxMeasurementDim + 1>, Kinds> thresholds_{};
  std::array<MeasurementStats, Kinds> stats_{};
};

namespace detail {

// Argument checks and the state integration shared by the EKF and UKF engines.
template <class X, class P>
void check_reset(const X& x, const P& cov, const char* engine) {
  if (!x.allFinite() || !cov.allFinite()) throw std::invalid_argument(std::string(engine) + "::reset: non-finite x or P");
  if (!cov.isApprox(cov.transpose(), 1e-9)) throw std::invalid_argument(std::string(engine) + "::reset: P not symmetric");
}

template <class U>
void check_predict(const U& u, double dt_s, const char* engine) {
  if (!(dt_s > 0.0) || !std::isfinite(dt_s)) {
    throw std::invalid_argument(std::string(engine) + "::predict: dt must be finite and > 0, got " + std::to_string(dt_s));
  }
  if (!u.allFinite()) throw std::invalid_argument(std::string(engine) + "::predict: non-finite input");
}

/// x <- x + int f(x, u, 0) dt with u held: Euler (6-10) or RK4.
template <ProcessModel Model>
void integrate_state(const Model& model, Integrator integrator, const typename Model::InputVector& u, double dt,
                     typename Model::StateVector& x) {
  using StateVector = typename Model::StateVector;
  const typename Model::NoiseVector w0 = Model::NoiseVector::Zero();
  if (integrator == Integrator::kEuler) {
    x += model.derivative(x, u, w0) * dt;  // (6-10)
    return;
  }
  const StateVector k1 = model.derivative(x, u, w0);
  const StateVector k2 = model.derivative(StateVector(x + 0.5 * dt * k1), u, w0);
  const StateVector k3 = model.derivative(StateVector(x + 0.5 * dt * k2), u, w0);
  const StateVector k4 = model.derivative(StateVector(x + dt * k3), u, w0);
  x += (dt / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
}

}  // namespace detail

/// What both engines (Ekf here, Ukf in ukf.hpp) hold and expose: the model, the options, the
/// estimate (x, P) and the per-kind gates and counters.
template <ProcessModel Model, int Kinds>
class EngineCore {
 public:
  using StateVector = typename Model::StateVector;
  using StateMatrix = typename Model::StateMatrix;

  EngineCore(Model model, EkfOptions options) : model_(std::move(model)), options_(options) {
    x_.setZero();
    P_.setIdentity();
  }

  /// Sets the state and covariance (P must be finite and symmetric).
  void reset(const StateVector& x, const StateMatrix& P) {
    detail::check_reset(x, P, "filter engine");
    x_ = x;
    model_.normalise(x_);
    P_ = P;
    math::symmetrise(P_);
  }

  /// Sets state i to value with standard deviation sigma, uncorrelated with the other states: the
  /// fusion-timeout reset of the state a source the gates kept rejecting measures
  /// (docs/reliability.md, "Faults"). `who` names the caller in the exception.
  void reset_entry(int i, double value, double sigma, const char* who) {
    if (i < 0 || i >= x_.size()) throw std::invalid_argument(std::string(who) + ": no such state");
    if (!std::isfinite(value) || !(sigma > 0.0) || !std::isfinite(sigma)) {
      throw std::invalid_argument(std::string(who) + ": value and sigma must be finite, sigma > 0");
    }
    x_(i) = value;
    model_.normalise(x_);
    P_.row(i).setZero();
    P_.col(i).setZero();
    P_(i, i) = sigma * sigma;
  }

  void set_gate(int kind, const GateConfig& gate) { ledger_.set_gate(kind, gate); }
  const GateConfig& gate(int kind) const { return ledger_.gate(kind); }
  double gate_threshold(int kind, int dim) const { return ledger_.gate_threshold(kind, dim); }

  const StateVector& state() const { return x_; }
  const StateMatrix& covariance() const { return P_; }
  const Model& model() const { return model_; }
  Model& mutable_model() { return model_; }
  const EkfOptions& options() const { return options_; }
  void set_options(const EkfOptions& o) { options_ = o; }
  const MeasurementStats& stats(int kind) const { return ledger_.stats(kind); }
  void clear_stats() { ledger_.clear_stats(); }

 protected:
  // G diag(q) G^T using the sparsity of G's columns.
  static StateMatrix gqgt(const typename Model::NoiseMatrix& G, const typename Model::NoiseVector& q) {
    StateMatrix out = StateMatrix::Zero();
    std::array<int, Model::kStates> idx{};
    for (int l = 0; l < Model::kNoise; ++l) {
      int n = 0;
      for (int i = 0; i < Model::kStates; ++i) {
        if (G(i, l) != 0.0) idx[n++] = i;
      }
      for (int a = 0; a < n; ++a) {
        const double ga = q(l) * G(idx[a], l);
        for (int b = 0; b < n; ++b) out(idx[a], idx[b]) += ga * G(idx[b], l);
      }
    }
    return out;
  }

  Model model_;
  EkfOptions options_;
  StateVector x_;
  StateMatrix P_;
  MeasurementLedger<Kinds> ledger_;
};

/// The EKF engine for a ProcessModel with `Kinds` measurement kinds.
template <ProcessModel Model, int Kinds>
class Ekf : public EngineCore<Model, Kinds> {
  using Core = EngineCore<Model, Kinds>;
  using Core::gqgt;
  using Core::ledger_;
  using Core::model_;
  using Core::options_;
  using Core::P_;
  using Core::x_;

 public:
  static constexpr int N = Model::kStates;
  static constexpr int U = Model::kInputs;
  static constexpr int L = Model::kNoise;
  using StateVector = typename Model::StateVector;
  using StateMatrix = typename Model::StateMatrix;
  using InputVector = typename Model::InputVector;
  using NoiseVector = typename Model::NoiseVector;
  using NoiseMatrix = typename Model::NoiseMatrix;

  explicit Ekf(Model model = Model(), EkfOptions options = EkfOptions()) : Core(std::move(model), options) {}

  /// Propagates the state and covariance over dt_s with the input u held constant.
  void predict(const InputVector& u, double dt_s);

  /// Applies one measurement z through its model. Returns what happened; counts it.
  template <class Meas>
    requires MeasurementModel<Meas, Model::kStates>
  UpdateResult update(const Meas& meas, const Eigen::Matrix<double, Meas::kDim, 1>& z);

  /// Series terms used by the last covariance prediction (0: Pade; -1: the (6-12, 6-13) series).
  int last_series_terms() const { return last_series_terms_; }

 private:
  void integrate(const InputVector& u, double dt) { detail::integrate_state(model_, options_.integrator, u, dt, x_); }


  void propagate(const StateMatrix& F, const NoiseMatrix& G, double dt);

  // Joseph-form update with one scalar measurement row h, innovation y and variance r; returns
  // the state correction k y. With pht = P h^T, s = h pht + r, k = pht / s:
  //   P+ = (I - k h) P (I - k h)^T + r k k^T = P - s k k^T - (k c^T + c k^T),  c = pht - s k,
  // which holds for any gain k (as the Joseph form does). Written so that every element (i, j)
  // and (j, i) is the same floating-point expression, P+ is exactly symmetric without a mirror
  // pass; one vectorised O(N^2) pass, sparse in h.
  StateVector scalar_joseph(const Eigen::Matrix<double, 1, N>& h, double y, double r) {
    std::array<int, N> nz{};
    int n = 0;
    for (int j = 0; j < N; ++j) {
      if (h(j) != 0.0) nz[n++] = j;
    }
    StateVector pht = StateVector::Zero();
    for (int a = 0; a < n; ++a) pht.noalias() += h(nz[a]) * P_.col(nz[a]);
    return scalar_joseph(h, nz, n, pht, y, r);
  }
  // The same with P h^T and the non-zero columns of h already computed (a one-row measurement's
  // P H^T from update(): the same products in the same order, so the same bits).
  StateVector scalar_joseph(const Eigen::Matrix<double, 1, N>& h, const std::array<int, N>& nz, int n,
                            const StateVector& pht, double y, double r) {
    double hpht = 0.0;
    for (int a = 0; a < n; ++a) hpht += h(nz[a]) * pht(nz[a]);
    const double s = hpht + r;
    const StateVector k = pht / s;
    const StateVector c = pht - s * k;
    if (!k.allFinite() || !c.allFinite()) {
      throw std::runtime_error("Ekf: non-finite Kalman gain in update; re-initialise the filter");
    }
    for (int j = 0; j < N; ++j) {
      P_.col(j) -= s * (k * k(j)) + (k * c(j) + c * k(j));
    }
    return k * y;
  }

  int last_series_terms_{0};
};


// The heavy members, out of the class: they are not inline, so a translation unit that sees an
// `extern template` declaration of an engine (full_filter.hpp, ahrs_filter.hpp) does not
// instantiate them again; one source file per engine does (docs/architecture.md, "Build").
template <ProcessModel Model, int Kinds>
void Ekf<Model, Kinds>::predict(const InputVector& u, double dt_s) {
  detail::check_predict(u, dt_s, "Ekf");
  const StateVector x_prev = x_;
  StateMatrix F;
  NoiseMatrix G;
  if constexpr (requires(StateVector& xd) { model_.derivative_and_jacobians(x_, u, xd, F, G); }) {
    if (options_.integrator == Integrator::kEuler) {
      // One evaluation of the shared trig for f, F and G.
      StateVector xd;
      model_.derivative_and_jacobians(x_, u, xd, F, G);
      x_ += xd * dt_s;  // (6-10)
    } else {
      model_.jacobians(x_, u, F, G);
      integrate(u, dt_s);
    }
  } else {
    model_.jacobians(x_, u, F, G);  // (6-14), (6-15) at the state before the step
    integrate(u, dt_s);
  }
  model_.normalise(x_);
  propagate(F, G, dt_s);
  if (!x_.allFinite() || !P_.allFinite()) {
    x_ = x_prev;
    throw std::runtime_error("Ekf: state or covariance became non-finite in predict; "
                             "re-initialise the filter");
  }
}

template <ProcessModel Model, int Kinds>
template <class Meas>
  requires MeasurementModel<Meas, Model::kStates>
UpdateResult Ekf<Model, Kinds>::update(const Meas& meas, const Eigen::Matrix<double, Meas::kDim, 1>& z) {
  constexpr int M = Meas::kDim;
  static_assert(M >= 1 && M <= kMaxMeasurementDim, "measurement dimension out of range");
  const int kind = ledger_.check_kind(meas.kind());
  MeasurementStats& st = ledger_.mutable_stats(kind);
  UpdateResult result;
  result.dof = M;
  Eigen::Matrix<double, M, 1> h;
  Eigen::Matrix<double, M, N> H;
  const Eigen::Matrix<double, M, 1> r = meas.noise_variance();
  if (!z.allFinite() || !meas.evaluate(x_, h, H) || !h.allFinite() || !H.allFinite() ||
      !(r.array() > 0.0).all()) {
    ++st.invalid;
    return result;
  }
  const Eigen::Matrix<double, M, 1> y = z - h;
  // P H^T and S = H P H^T + R over the non-zero columns of H only.
  std::array<int, N> nz{};
  int nnz = 0;
  for (int j = 0; j < N; ++j) {
    if (!H.col(j).isZero(0.0)) nz[nnz++] = j;
  }
  Eigen::Matrix<double, N, M> PHt = Eigen::Matrix<double, N, M>::Zero();
  for (int a = 0; a < nnz; ++a) PHt.noalias() += P_.col(nz[a]) * H.col(nz[a]).transpose();
  Eigen::Matrix<double, M, M> S = r.asDiagonal();
  for (int a = 0; a < nnz; ++a) S.noalias() += H.col(nz[a]) * PHt.row(nz[a]);
  double nis_value = 0.0;
  Eigen::LDLT<Eigen::Matrix<double, M, M>> ldlt;
  if constexpr (M == 1) {
    if (!(S(0, 0) > 0.0)) {
      ++st.invalid;
      return result;
    }
    nis_value = y(0) * y(0) / S(0, 0);
  } else {
    ldlt.compute(S);
    if (ldlt.info() != Eigen::Success || !(ldlt.vectorD().array() > 0.0).all()) {
      ++st.invalid;
      return result;
    }
    nis_value = y.dot(ldlt.solve(y));
  }
  result.nis = nis_value;
  result.innovation = y;
  result.innovation_variance = S.diagonal();
  if (ledger_.record_innovation(kind, y, nis_value)) {
    result.status = UpdateStatus::kRejected;
    return result;
  }
  StateVector dx = StateVector::Zero();
  if constexpr (M == 1) {
    dx = scalar_joseph(H.row(0), nz, nnz, PHt.col(0), y(0), r(0));
  } else if (options_.sequential_scalar_updates) {
    // Sequential scalar updates at one linearisation point == the batch update (diagonal R).
    for (int i = 0; i < M; ++i) {
      const Eigen::Matrix<double, 1, N> hi = H.row(i);
      const double yi = y(i) - hi.dot(dx);
      dx += scalar_joseph(hi, yi, r(i));
    }
  } else {
    const Eigen::Matrix<double, N, M> K = ldlt.solve(PHt.transpose()).transpose();
    StateMatrix ikh = StateMatrix::Identity();
    ikh.noalias() -= K * H;
    const StateMatrix tmp = ikh * P_;
    P_.noalias() = tmp * ikh.transpose();
    P_.noalias() += K * r.asDiagonal() * K.transpose();
    dx = K * y;
  }
  x_ += dx;
  model_.normalise(x_);
  if (!(M == 1 || options_.sequential_scalar_updates)) math::symmetrise(P_);
  // Inputs, k and the Joseph terms were finite, so only an overflow can make P non-finite, and
  // an overflowing update reaches the diagonal; the estimate is then lost.
  if (!x_.allFinite() || !P_.diagonal().allFinite()) {
    throw std::runtime_error("Ekf: state or covariance became non-finite in update; "
                             "re-initialise the filter");
  }
  ++st.accepted;
  result.status = UpdateStatus::kAccepted;
  return result;
}

template <ProcessModel Model, int Kinds>
void Ekf<Model, Kinds>::propagate(const StateMatrix& F, const NoiseMatrix& G, double dt) {
  const NoiseVector q = model_.noise_psd();
  last_series_terms_ = 0;
  if (options_.discretisation == Discretisation::kVanLoan) {
    if (options_.expm != ExpmMethod::kPade) {
      const math::SeriesResult res = math::propagate_covariance_series<N>(
          P_, F, gqgt(G, q), dt, options_.series_tolerance, options_.series_max_terms);
      if (res.converged) {
        last_series_terms_ = res.terms;
        return;
      }
      if (options_.expm == ExpmMethod::kSeries) {
        throw std::runtime_error("Ekf::predict: covariance series did not converge; use kAuto");
      }
    }
    const Eigen::Matrix<double, L, L> qc = q.asDiagonal();
    const math::DiscreteSystem<N> d = math::van_loan<N, L>(F, G, qc, dt);
    const StateMatrix ap = d.A * P_;
    P_.noalias() = ap * d.A.transpose();
    P_ += d.Qd;
  } else {
    math::ThesisDiscreteSystem<N, L> d;
    bool done = false;
    if (options_.expm != ExpmMethod::kPade) {
      done = math::thesis_discretisation_series<N, L>(F, G, q, dt, options_.series_tolerance,
                                                      options_.series_max_terms, d);
      if (!done && options_.expm == ExpmMethod::kSeries) {
        throw std::runtime_error("Ekf::predict: (6-12) series did not converge; use kAuto");
      }
      if (done) last_series_terms_ = -1;
    }
    if (!done) {
      const Eigen::Matrix<double, L, L> qc = q.asDiagonal();
      d = math::thesis_discretisation<N, L>(F, G, qc, dt);
    }
    const StateMatrix ap = d.A * P_;
    P_.noalias() = ap * d.A.transpose();  // (6-11)
    P_ += d.Qd;
  }
  math::symmetrise(P_);
}

}  // namespace quadnav::estimation
