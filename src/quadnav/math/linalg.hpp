#pragma once
// Matrix exponential and the discretisation of a continuous linear(ised) system
// x_dot = F x + G w, E[w w^T] = Qc delta(t), used by the continuous-discrete EKF (6-11...6-15).
//
// - expm: Pade scaling and squaring (Higham 2005, degrees 3/5/7/9/13), for fixed or dynamic sizes.
// - van_loan: A = e^{F dt} and Qd = int_0^dt e^{F s} G Qc G^T e^{F^T s} ds from one block
//   exponential (Van Loan 1978).
// - thesis_discretisation: A = e^{F dt} (6-12) and W = (int_0^dt e^{F s} ds) G (6-13), Qd = W Q W^T
//   with Q = Qc / dt, the variance of a zero-order-held noise sample (so both forms agree to O(dt^2)).
// - propagate_covariance_series: P(dt) = A P A^T + Qd from the Taylor series of the Lyapunov
//   equation P_dot = F P + P F^T + G Qc G^T, exploiting the sparsity of F; the fast path of the EKF.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>

#include <Eigen/Core>
#include <Eigen/LU>

namespace quadnav::math {

/// Compile-time size of a block matrix of a + b rows (Dynamic if either is Dynamic).
constexpr int block_size(int a, int b) {
  return (a == Eigen::Dynamic || b == Eigen::Dynamic) ? Eigen::Dynamic : a + b;
}

/// Induced 1-norm (maximum absolute column sum).
template <typename Derived>
double norm1(const Eigen::MatrixBase<Derived>& a) {
  if (a.size() == 0) return 0.0;
  return a.cwiseAbs().colwise().sum().maxCoeff();
}

/// Symmetrises a square matrix in place: P <- (P + P^T) / 2.
template <typename Derived>
void symmetrise(Eigen::MatrixBase<Derived>& p) {
  const auto n = p.rows();
  for (Eigen::Index j = 0; j < n; ++j) {
    for (Eigen::Index i = j + 1; i < n; ++i) {
      const double m = 0.5 * (p(i, j) + p(j, i));
      p(i, j) = m;
      p(j, i) = m;
    }
  }
}

/// Matrix exponential e^A by Pade approximation with scaling and squaring (Higham 2005,
/// "The scaling and squaring method for the matrix exponential revisited", Alg. 2.3).
template <typename Derived>
typename Derived::PlainObject expm(const Eigen::MatrixBase<Derived>& a_in) {
  using Mat = typename Derived::PlainObject;
  const Mat a = a_in;
  const Eigen::Index n = a.rows();
  const Mat ident = Mat::Identity(n, n);
  const double norm = norm1(a);
  if (norm == 0.0) return ident;

  // Highest norm for which each degree is accurate to double precision (Higham table 2.3).
  constexpr double kTheta3 = 1.495585217958292e-2;
  constexpr double kTheta5 = 2.539398330063230e-1;
  constexpr double kTheta7 = 9.504178996162932e-1;
  constexpr double kTheta9 = 2.097847961257068e0;
  constexpr double kTheta13 = 5.371920351148152e0;

  auto pade_low = [&](const double* b, int m) {
    const Mat a2 = a * a;
    Mat u_even = b[1] * ident;  // coefficients of odd powers, without the factor a
    Mat v = b[0] * ident;
    Mat power = ident;
    for (int k = 2; k <= m; k += 2) {
      power = power * a2;
      v += b[k] * power;
      u_even += b[k + 1] * power;
    }
    const Mat u = a * u_even;
    return Mat((v - u).partialPivLu().solve(v + u));
  };

  if (norm <= kTheta3) {
    static constexpr double b[] = {120.0, 60.0, 12.0, 1.0};
    return pade_low(b, 2);
  }
  if (norm <= kTheta5) {
    static constexpr double b[] = {30240.0, 15120.0, 3360.0, 420.0, 30.0, 1.0};
    return pade_low(b, 4);
  }
  if (norm <= kTheta7) {
    static constexpr double b[] = {17297280.0, 8648640.0, 1995840.0, 277200.0,
                                   25200.0,    1512.0,    56.0,      1.0};
    return pade_low(b, 6);
  }
  if (norm <= kTheta9) {
    static constexpr double b[] = {17643225600.0, 8821612800.0, 2075673600.0, 302702400.0,
                                   30270240.0,    2162160.0,    110880.0,     3960.0,
                                   90.0,          1.0};
    return pade_low(b, 8);
  }
  // Degree 13 with scaling s so that ||A / 2^s|| <= theta13.
  const int s = std::max(0, static_cast<int>(std::ceil(std::log2(norm / kTheta13))));
  const Mat as = a / std::ldexp(1.0, s);
  static constexpr double b[] = {64764752532480000.0, 32382376266240000.0, 7771770303897600.0,
                                 1187353796428800.0,  129060195264000.0,   10559470521600.0,
                                 670442572800.0,      33522128640.0,       1323241920.0,
                                 40840800.0,          960960.0,            16380.0,
                                 182.0,               1.0};
  const Mat a2 = as * as;
  const Mat a4 = a2 * a2;
  const Mat a6 = a4 * a2;
  const Mat u = as * (a6 * (b[13] * a6 + b[11] * a4 + b[9] * a2) + b[7] * a6 + b[5] * a4 +
                      b[3] * a2 + b[1] * ident);
  const Mat v =
      a6 * (b[12] * a6 + b[10] * a4 + b[8] * a2) + b[6] * a6 + b[4] * a4 + b[2] * a2 + b[0] * ident;
  Mat r = (v - u).partialPivLu().solve(v + u);
  for (int k = 0; k < s; ++k) r = r * r;
  return r;
}

/// e^A by its Taylor series with scaling and squaring; a slow, independent reference for tests.
template <typename Derived>
typename Derived::PlainObject expm_taylor(const Eigen::MatrixBase<Derived>& a_in, int terms = 30) {
  using Mat = typename Derived::PlainObject;
  const Mat a = a_in;
  const Eigen::Index n = a.rows();
  const double norm = norm1(a);
  const int s = norm > 0.5 ? static_cast<int>(std::ceil(std::log2(norm / 0.5))) : 0;
  const Mat as = a / std::ldexp(1.0, s);
  Mat sum = Mat::Identity(n, n);
  Mat term = Mat::Identity(n, n);
  for (int k = 1; k <= terms; ++k) {
    term = term * as / static_cast<double>(k);
    sum += term;
  }
  for (int k = 0; k < s; ++k) sum = sum * sum;
  return sum;
}

/// The discrete-time transition A = e^{F dt} with the process-noise covariance Qd of one step.
template <int N>
struct DiscreteSystem {
  Eigen::Matrix<double, N, N> A;
  Eigen::Matrix<double, N, N> Qd;
};

/// Van Loan (1978): exp([[-F, G Qc G^T], [0, F^T]] dt) = [[., B12], [0, B22]]; A = B22^T, Qd = A B12.
template <int N, int L>
DiscreteSystem<N> van_loan(const Eigen::Matrix<double, N, N>& F, const Eigen::Matrix<double, N, L>& G,
                           const Eigen::Matrix<double, L, L>& Qc, double dt_s) {
  constexpr int kM = block_size(N, N);
  const Eigen::Index n = F.rows();
  Eigen::Matrix<double, kM, kM> m = Eigen::Matrix<double, kM, kM>::Zero(2 * n, 2 * n);
  m.topLeftCorner(n, n) = -F * dt_s;
  m.topRightCorner(n, n) = G * Qc * G.transpose() * dt_s;
  m.bottomRightCorner(n, n) = F.transpose() * dt_s;
  const Eigen::Matrix<double, kM, kM> e = expm(m);
  DiscreteSystem<N> out;
  out.A = e.bottomRightCorner(n, n).transpose();
  out.Qd = out.A * e.topRightCorner(n, n);
  symmetrise(out.Qd);
  return out;
}

/// (6-12), (6-13): A = e^{F dt}, W = (int_0^dt e^{F s} ds) G from exp([[F, G], [0, 0]] dt) =
/// [[A, W], [0, I]]. The thesis applies W Q W^T (6-11) with Q the variance of a noise sample held
/// over the step; for a white noise of spectral density Qc that sample variance is Q = Qc / dt.
template <int N, int L>
struct ThesisDiscreteSystem {
  Eigen::Matrix<double, N, N> A;
  Eigen::Matrix<double, N, L> W;
  Eigen::Matrix<double, N, N> Qd;
};

template <int N, int L>
ThesisDiscreteSystem<N, L> thesis_discretisation(const Eigen::Matrix<double, N, N>& F,
                                                 const Eigen::Matrix<double, N, L>& G,
                                                 const Eigen::Matrix<double, L, L>& Qc, double dt_s) {
  constexpr int kM = block_size(N, L);
  const Eigen::Index n = F.rows();
  const Eigen::Index l = G.cols();
  Eigen::Matrix<double, kM, kM> m = Eigen::Matrix<double, kM, kM>::Zero(n + l, n + l);
  // Element by element: for N = L = 1 GCC 12 takes the vectorised block copy of a 1x1 product for
  // a 16-byte read of an 8-byte object (-Warray-bounds, a false positive).
  for (Eigen::Index j = 0; j < n; ++j) {
    for (Eigen::Index i = 0; i < n; ++i) m(i, j) = F(i, j) * dt_s;
  }
  for (Eigen::Index j = 0; j < l; ++j) {
    for (Eigen::Index i = 0; i < n; ++i) m(i, n + j) = G(i, j) * dt_s;
  }
  const Eigen::Matrix<double, kM, kM> e = expm(m);
  ThesisDiscreteSystem<N, L> out;
  out.A = e.topLeftCorner(n, n);
  out.W = e.topRightCorner(n, l);
  out.Qd = out.W * (Qc / dt_s) * out.W.transpose();
  symmetrise(out.Qd);
  return out;
}

/// Row-wise non-zero pattern of a matrix, to multiply by a sparse Jacobian without a sparse
/// library (the EKF Jacobians are ~70 % zeros). Fixed capacity, no heap.
template <int Rows, int Cols>
struct RowSparsity {
  static_assert(Rows > 0 && Cols > 0, "fixed sizes only");
  std::array<int, Rows * Cols> col{};
  std::array<double, Rows * Cols> value{};
  std::array<int, Rows + 1> start{};

  template <typename Derived>
  explicit RowSparsity(const Eigen::MatrixBase<Derived>& m) {
    int k = 0;
    for (int i = 0; i < Rows; ++i) {
      start[i] = k;
      for (int j = 0; j < Cols; ++j) {
        const double v = m(i, j);
        if (v != 0.0) {
          col[k] = j;
          value[k] = v;
          ++k;
        }
      }
    }
    start[Rows] = k;
  }
  int non_zeros() const { return start[Rows]; }
};

/// C = S * F^T for symmetric S (so C^T = F S), using the sparsity of F: column i of C is
/// sum_j F(i, j) S.col(j).
template <int N>
void multiply_symmetric_by_transpose(const Eigen::Matrix<double, N, N>& S, const RowSparsity<N, N>& F,
                                     Eigen::Matrix<double, N, N>& C) {
  for (int i = 0; i < N; ++i) {
    auto ci = C.col(i);
    ci.setZero();
    for (int k = F.start[i]; k < F.start[i + 1]; ++k) ci.noalias() += F.value[k] * S.col(F.col[k]);
  }
}

/// Result of the series propagation: the number of terms used, and whether it converged.
struct SeriesResult {
  int terms{0};
  bool converged{false};
};

/// P <- e^{F dt} P e^{F^T dt} + Qd (Van Loan) via the Taylor series of the Lyapunov ODE
/// P_dot = F P + P F^T + GQGt, with F frozen over the step:
///   P(dt) = sum_k dt^k / k! D_k,  D_0 = P,  D_1 = F P + P F^T + GQGt,  D_{k+1} = F D_k + D_k F^T.
/// Stops (after at least two terms) when a term's largest entry is below rel_tol times the largest entry of the sum.
/// Leaves P unchanged and returns converged = false when max_terms was not enough.
template <int N>
SeriesResult propagate_covariance_series(Eigen::Matrix<double, N, N>& P,
                                         const Eigen::Matrix<double, N, N>& F,
                                         const Eigen::Matrix<double, N, N>& GQGt, double dt_s,
                                         double rel_tol, int max_terms) {
  const RowSparsity<N, N> sparse_f(F);
  Eigen::Matrix<double, N, N> d = P;
  Eigen::Matrix<double, N, N> c;
  Eigen::Matrix<double, N, N> sum = P;
  // The sum's scale barely changes over one step; the larger of P's and GQGt dt's sets it.
  const double scale = std::max(P.cwiseAbs().maxCoeff(), dt_s * GQGt.cwiseAbs().maxCoeff());
  double factor = 1.0;
  for (int k = 1; k <= max_terms; ++k) {
    multiply_symmetric_by_transpose(d, sparse_f, c);  // c = D F^T, so F D = c^T
    factor *= dt_s / static_cast<double>(k);
    double largest = 0.0;
    for (int j = 0; j < N; ++j) {  // D_k = F D + D F^T (+ GQGt for k = 1), lower triangle
      for (int i = j; i < N; ++i) {
        double v = c(i, j) + c(j, i);
        if (k == 1) v += GQGt(i, j);
        d(i, j) = v;
        d(j, i) = v;
        largest = std::max(largest, std::abs(v));
        sum(i, j) += factor * v;
        if (i != j) sum(j, i) = sum(i, j);
      }
    }
    if (k >= 2 && factor * largest <= rel_tol * scale) {
      P = sum;
      return {k, true};
    }
  }
  return {max_terms, false};
}

/// (6-12), (6-13) by truncated series: A = sum (F dt)^k / k!, W = sum dt^(k+1) / (k+1)! F^k G,
/// Qd = W (Qc / dt) W^T. Returns false (out untouched) when max_terms did not reach rel_tol.
template <int N, int L>
bool thesis_discretisation_series(const Eigen::Matrix<double, N, N>& F,
                                  const Eigen::Matrix<double, N, L>& G,
                                  const Eigen::Matrix<double, L, 1>& qc_diagonal, double dt_s,
                                  double rel_tol, int max_terms, ThesisDiscreteSystem<N, L>& out) {
  const Eigen::Index n = F.rows();
  Eigen::Matrix<double, N, N> a = Eigen::Matrix<double, N, N>::Identity(n, n);
  Eigen::Matrix<double, N, N> a_term = a;
  Eigen::Matrix<double, N, L> w_term = G * dt_s;
  Eigen::Matrix<double, N, L> w = w_term;
  for (int k = 1; k <= max_terms; ++k) {
    a_term = (F * a_term) * (dt_s / k);
    w_term = (F * w_term) * (dt_s / (k + 1));
    a += a_term;
    w += w_term;
    const double rel_a = a_term.cwiseAbs().maxCoeff() / a.cwiseAbs().maxCoeff();
    const double w_max = w.cwiseAbs().maxCoeff();
    const double rel_w = w_max > 0.0 ? w_term.cwiseAbs().maxCoeff() / w_max : 0.0;
    if (k >= 2 && rel_a <= rel_tol && rel_w <= rel_tol) {
      out.A = a;
      out.W = w;
      out.Qd = w * (qc_diagonal / dt_s).asDiagonal() * w.transpose();
      symmetrise(out.Qd);
      return true;
    }
  }
  return false;
}

}  // namespace quadnav::math

namespace quadnav::math {

/// Non-template entry points for dynamic sizes (compiled once in linalg.cpp).
Eigen::MatrixXd expm_dynamic(const Eigen::MatrixXd& a);

/// The exponentials of the square sizes the filters use (the AHRS's Van Loan and thesis blocks,
/// 12; the navigation filter's thesis block N + L = 27 and Van Loan block 2N = 30) are
/// instantiated once, in linalg.cpp: each took seconds of compile time in every file that used it
/// (issue 13 item 8, CI time). Same code, same flags: the same bits. The sizes of the tests' own
/// models are instantiated once for the tests (tests/support/numerics.hpp).
template <int N>
using SquareMatrix = Eigen::Matrix<double, N, N>;
extern template SquareMatrix<12> expm<SquareMatrix<12>>(const Eigen::MatrixBase<SquareMatrix<12>>&);
extern template SquareMatrix<27> expm<SquareMatrix<27>>(const Eigen::MatrixBase<SquareMatrix<27>>&);
extern template SquareMatrix<30> expm<SquareMatrix<30>>(const Eigen::MatrixBase<SquareMatrix<30>>&);
DiscreteSystem<Eigen::Dynamic> van_loan_dynamic(const Eigen::MatrixXd& F, const Eigen::MatrixXd& G,
                                                const Eigen::MatrixXd& Qc, double dt_s);

}  // namespace quadnav::math
