#pragma once
// The continuous-discrete unscented Kalman filter engine: the sigma-point alternative to the EKF
// the thesis recommends in 6-6, with the same process and measurement models, Q, R and gates as
// Ekf, so a filter can run on either engine (FullTuning::engine).
//
// Sigma points (scaled unscented transform, Wan & van der Merwe 2000): lambda = alpha^2 (n +
// kappa) - n, X_0 = x, X_{+-j} = x +- column j of chol((n + lambda) P); weights
// Wm_0 = lambda / (n + lambda), Wc_0 = Wm_0 + 1 - alpha^2 + beta, Wm_j = Wc_j = 1 / (2 (n + lambda)).
// Prediction: each sigma point integrated by (6-10) (Euler) or RK4 with the input held, the mean
// and covariance of the propagated points, plus the additive Qd of the EKF's discretisation at
// the prior mean (Van Loan, or (6-12, 6-13)); the model's angles are wrapped in every difference
// (ProcessModel::normalise applied to differences), so a mean near +-pi is right.
// Update: h at every sigma point, S = R + sum Wc dz dz^T, Pxz = sum Wc dx dz^T, K = Pxz S^-1,
// x += K (z - z_mean), P -= K S K^T, symmetrised. A measurement with a data association (the IR
// ray's wall, `association(x)` / `with_association(a)`) is evaluated at every sigma point against
// the wall assigned at the mean; when the sigma points do not all meet that wall first the sample
// is ambiguous and, by default, skipped and counted (UkfOptions::skip_ambiguous_association): one
// wrong assignment is a gross error that no Gaussian can describe. Measurements are assumed to live
// in a vector space (no angular measurement components).

#include <array>
#include <cmath>
#include <concepts>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <utility>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/Eigenvalues>

#include "quadnav/estimation/ekf.hpp"
#include "quadnav/math/linalg.hpp"

namespace quadnav::estimation {

struct UkfOptions {
  double alpha{1.0};   // spread; 1 keeps every weight but Wc_0 at 1 / 2n (tried 1e-3..1: same results)
  double beta{2.0};    // prior knowledge of the distribution (2: Gaussian)
  double kappa{0.0};
  bool skip_ambiguous_association{true};
};

/// A measurement model with a data association: association(x) names what the measurement refers
/// to at state x (the IR ray's first wall), and with_association(a) is the same model held to a.
template <class Meas, int N>
concept AssociatedMeasurement =
    MeasurementModel<Meas, N> && requires(const Meas m, const Eigen::Matrix<double, N, 1>& x) {
      { m.association(x) } -> std::convertible_to<int>;
      { m.with_association(0) } -> std::same_as<Meas>;
    };

template <ProcessModel Model, int Kinds>
class Ukf : public EngineCore<Model, Kinds> {
  using Core = EngineCore<Model, Kinds>;
  using Core::ledger_;
  using Core::model_;
  using Core::options_;
  using Core::P_;
  using Core::x_;

 public:
  static constexpr int N = Model::kStates;
  static constexpr int L = Model::kNoise;
  static constexpr int kPoints = 2 * N + 1;
  using StateVector = typename Model::StateVector;
  using StateMatrix = typename Model::StateMatrix;
  using InputVector = typename Model::InputVector;
  using NoiseVector = typename Model::NoiseVector;
  using NoiseMatrix = typename Model::NoiseMatrix;

  explicit Ukf(Model model = Model(), EkfOptions options = EkfOptions(), UkfOptions ukf = UkfOptions())
      : Core(std::move(model), options), ukf_(ukf) {
    if (!(ukf.alpha > 0.0) || !std::isfinite(ukf.alpha) || !std::isfinite(ukf.beta) || !std::isfinite(ukf.kappa) ||
        !(N + ukf.kappa > 0.0)) {
      throw std::invalid_argument("Ukf: alpha must be > 0 and n + kappa > 0, got alpha " + std::to_string(ukf.alpha) +
                                  ", kappa " + std::to_string(ukf.kappa));
    }
    const double lambda = ukf.alpha * ukf.alpha * (N + ukf.kappa) - N;
    scale_ = N + lambda;
    wm_.fill(0.5 / scale_);
    wc_ = wm_;
    wm_[0] = lambda / scale_;
    wc_[0] = lambda / scale_ + (1.0 - ukf.alpha * ukf.alpha + ukf.beta);
  }

  /// Propagates the sigma points over dt_s with the input u held constant.
  void predict(const InputVector& u, double dt_s);

  /// Applies one measurement z through its model at the sigma points. Returns what happened; counts it.
  template <class Meas>
    requires MeasurementModel<Meas, Model::kStates>
  UpdateResult update(const Meas& meas_at_any, const Eigen::Matrix<double, Meas::kDim, 1>& z);

  const UkfOptions& ukf_options() const { return ukf_; }
  /// Square roots that fell back to the eigen-decomposition (P not positive definite to
  /// Cholesky's working precision).
  std::uint64_t root_fallbacks() const { return root_fallbacks_; }

 private:
  // The angle-aware difference a - b (the model's wrapping applied to the difference).
  StateVector difference(const StateVector& a, const StateVector& b) const {
    StateVector d = a - b;
    model_.normalise(d);
    return d;
  }

  // Weighted mean as X_0 plus the weighted differences from it, so angles near +-pi average right.
  StateVector mean_of(const std::array<StateVector, kPoints>& X) const {
    StateVector m = StateVector::Zero();
    for (int i = 1; i < kPoints; ++i) m += wm_[static_cast<std::size_t>(i)] * difference(X[static_cast<std::size_t>(i)], X[0]);
    StateVector x = X[0] + m;
    model_.normalise(x);
    return x;
  }

  void sigma_points(std::array<StateVector, kPoints>& X);

  // Qd of the EKF's discretisation at the prior mean (the noise enters additively).
  StateMatrix process_noise(const InputVector& u, double dt) const;

  UkfOptions ukf_;
  double scale_{0.0};  // n + lambda
  std::array<double, kPoints> wm_{}, wc_{};
  std::uint64_t root_fallbacks_{0};
};


// The heavy members, out of the class (see ekf.hpp): not inline, so an `extern template`
// declaration of an engine keeps other translation units from instantiating them.
template <ProcessModel Model, int Kinds>
void Ukf<Model, Kinds>::predict(const InputVector& u, double dt_s) {
  detail::check_predict(u, dt_s, "Ukf");
  const StateMatrix Qd = process_noise(u, dt_s);
  std::array<StateVector, kPoints> X;
  sigma_points(X);
  for (StateVector& xi : X) detail::integrate_state(model_, options_.integrator, u, dt_s, xi);  // (6-10) per point
  StateVector x = mean_of(X);
  StateMatrix P = Qd;
  for (int i = 0; i < kPoints; ++i) {
    const StateVector d = difference(X[static_cast<std::size_t>(i)], x);
    P.noalias() += wc_[static_cast<std::size_t>(i)] * d * d.transpose();
  }
  math::symmetrise(P);
  if (!x.allFinite() || !P.allFinite()) {
    throw std::runtime_error("Ukf: state or covariance became non-finite in predict; re-initialise the filter");
  }
  x_ = x;
  P_ = P;
}

template <ProcessModel Model, int Kinds>
template <class Meas>
  requires MeasurementModel<Meas, Model::kStates>
UpdateResult Ukf<Model, Kinds>::update(const Meas& meas_at_any, const Eigen::Matrix<double, Meas::kDim, 1>& z) {
  constexpr int M = Meas::kDim;
  static_assert(M >= 1 && M <= kMaxMeasurementDim, "measurement dimension out of range");
  using ZVector = Eigen::Matrix<double, M, 1>;
  using ZMatrix = Eigen::Matrix<double, M, M>;
  const int kind = ledger_.check_kind(meas_at_any.kind());
  MeasurementStats& st = ledger_.mutable_stats(kind);
  UpdateResult result;
  result.dof = M;
  const ZVector r = meas_at_any.noise_variance();
  if (!z.allFinite() || !(r.array() > 0.0).all()) {
    ++st.invalid;
    return result;
  }
  std::array<StateVector, kPoints> X;
  sigma_points(X);
  Meas meas = meas_at_any;
  if constexpr (AssociatedMeasurement<Meas, N>) {
    const int a = meas_at_any.association(x_);  // data association by the mean, as the EKF
    if (ukf_.skip_ambiguous_association) {
      for (const StateVector& xi : X) {
        if (meas_at_any.association(xi) != a) {
          ++st.ambiguous;
          result.status = UpdateStatus::kAmbiguous;
          return result;
        }
      }
    }
    meas = meas_at_any.with_association(a);
  }
  std::array<ZVector, kPoints> Z;
  Eigen::Matrix<double, M, N> unused_jacobian;
  for (int i = 0; i < kPoints; ++i) {
    const auto si = static_cast<std::size_t>(i);
    if (!meas.evaluate(X[si], Z[si], unused_jacobian) || !Z[si].allFinite()) {
      ++st.invalid;  // undefined at a sigma point (e.g. a ray parallel to its wall)
      return result;
    }
  }
  ZVector z_mean = ZVector::Zero();
  for (int i = 1; i < kPoints; ++i) z_mean += wm_[static_cast<std::size_t>(i)] * (Z[static_cast<std::size_t>(i)] - Z[0]);
  z_mean += Z[0];
  ZMatrix S = r.asDiagonal();
  Eigen::Matrix<double, N, M> Pxz = Eigen::Matrix<double, N, M>::Zero();
  for (int i = 0; i < kPoints; ++i) {
    const auto si = static_cast<std::size_t>(i);
    const ZVector dz = Z[si] - z_mean;
    S.noalias() += wc_[si] * dz * dz.transpose();
    Pxz.noalias() += wc_[si] * difference(X[si], x_) * dz.transpose();
  }
  const ZVector y = z - z_mean;
  Eigen::Matrix<double, N, M> K;
  double nis_value = 0.0;
  if constexpr (M == 1) {
    if (!(S(0, 0) > 0.0)) {
      ++st.invalid;
      return result;
    }
    nis_value = y(0) * y(0) / S(0, 0);
    K = Pxz / S(0, 0);
  } else {
    const Eigen::LDLT<ZMatrix> ldlt(S);
    if (ldlt.info() != Eigen::Success || !(ldlt.vectorD().array() > 0.0).all()) {
      ++st.invalid;
      return result;
    }
    nis_value = y.dot(ldlt.solve(y));
    const Eigen::Matrix<double, M, N> Kt = ldlt.solve(Pxz.transpose());
    K = Kt.transpose();
  }
  result.nis = nis_value;
  result.innovation = y;
  result.innovation_variance = S.diagonal();
  if (ledger_.record_innovation(kind, y, nis_value)) {
    result.status = UpdateStatus::kRejected;
    return result;
  }
  StateVector x = x_ + K * y;
  model_.normalise(x);
  StateMatrix P = P_;
  P.noalias() -= K * S * K.transpose();
  math::symmetrise(P);
  if (!x.allFinite() || !P.diagonal().allFinite()) {
    throw std::runtime_error("Ukf: state or covariance became non-finite in update; re-initialise the filter");
  }
  x_ = x;
  P_ = P;
  ++st.accepted;
  result.status = UpdateStatus::kAccepted;
  return result;
}

template <ProcessModel Model, int Kinds>
void Ukf<Model, Kinds>::sigma_points(std::array<StateVector, kPoints>& X) {
  const StateMatrix scaled = scale_ * P_;
  const Eigen::LLT<StateMatrix> llt(scaled);
  StateMatrix root;
  if (llt.info() == Eigen::Success) {
    root = llt.matrixL();
  } else {
    // P lost definiteness to rounding (P - K S K^T): the symmetric root of its clipped spectrum.
    ++root_fallbacks_;
    const Eigen::SelfAdjointEigenSolver<StateMatrix> es(scaled);
    root = es.eigenvectors() * es.eigenvalues().cwiseMax(0.0).cwiseSqrt().asDiagonal();
  }
  X[0] = x_;
  for (int j = 0; j < N; ++j) {
    X[static_cast<std::size_t>(1 + j)] = x_ + root.col(j);
    X[static_cast<std::size_t>(1 + N + j)] = x_ - root.col(j);
  }
}

template <ProcessModel Model, int Kinds>
auto Ukf<Model, Kinds>::process_noise(const InputVector& u, double dt) const -> StateMatrix {
  StateMatrix F;
  NoiseMatrix G;
  model_.jacobians(x_, u, F, G);
  const NoiseVector q = model_.noise_psd();
  const Eigen::Matrix<double, L, L> qc = q.asDiagonal();
  if (options_.discretisation == Discretisation::kThesis) {
    math::ThesisDiscreteSystem<N, L> d;
    if (options_.expm != ExpmMethod::kPade &&
        math::thesis_discretisation_series<N, L>(F, G, q, dt, options_.series_tolerance, options_.series_max_terms, d)) {
      return d.Qd;
    }
    return math::thesis_discretisation<N, L>(F, G, qc, dt).Qd;  // (6-13)
  }
  if (options_.expm != ExpmMethod::kPade) {
    StateMatrix Qd = StateMatrix::Zero();
    if (math::propagate_covariance_series<N>(Qd, F, Core::gqgt(G, q), dt, options_.series_tolerance,
                                             options_.series_max_terms)
            .converged) {
      return Qd;
    }
  }
  return math::van_loan<N, L>(F, G, qc, dt).Qd;
}

}  // namespace quadnav::estimation
