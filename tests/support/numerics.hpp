#pragma once
// Numerics the tests share, compiled once in numerics.cpp (the test library quadnav_test_numerics)
// instead of in every test file that uses them, as math::expm's production sizes are in
// linalg.hpp (issue 13 item 8, CI time: each was seconds of compile time per file):
//   - the matrix exponentials of the sizes the tests' own models use (the linear models of the
//     engine tests: Van Loan 2N = 8, thesis N + L = 6, the scalar models' 2; linalg_test's 2 ... 8,
//     whose general discretisation tests take systems of these sizes or of the production 12, each
//     size costing ~5 s of compile);
//   - the NEES of the state sizes the tests score (the attitude 3, the linear model 4, the AHRS 6,
//     the full filter 15);
//   - eigenvalues, for the checks that a covariance stays positive definite and for loop poles.

#include <Eigen/Core>

#include "quadnav/math/linalg.hpp"
#include "quadnav/math/statistics.hpp"

namespace quadnav::test {

/// The smallest eigenvalue of the symmetric matrix s.
double min_symmetric_eigenvalue(const Eigen::MatrixXd& s);
/// The eigenvalues of the square matrix a.
Eigen::VectorXcd eigenvalues(const Eigen::MatrixXd& a);

}  // namespace quadnav::test

namespace quadnav::math {

extern template SquareMatrix<2> expm<SquareMatrix<2>>(const Eigen::MatrixBase<SquareMatrix<2>>&);
extern template SquareMatrix<3> expm<SquareMatrix<3>>(const Eigen::MatrixBase<SquareMatrix<3>>&);
extern template SquareMatrix<4> expm<SquareMatrix<4>>(const Eigen::MatrixBase<SquareMatrix<4>>&);
extern template SquareMatrix<6> expm<SquareMatrix<6>>(const Eigen::MatrixBase<SquareMatrix<6>>&);
extern template SquareMatrix<8> expm<SquareMatrix<8>>(const Eigen::MatrixBase<SquareMatrix<8>>&);

template <int N>
using ColumnVector = Eigen::Matrix<double, N, 1>;
extern template double normalised_squared_error<ColumnVector<3>, SquareMatrix<3>>(
    const Eigen::MatrixBase<ColumnVector<3>>&, const Eigen::MatrixBase<SquareMatrix<3>>&);
extern template double normalised_squared_error<ColumnVector<4>, SquareMatrix<4>>(
    const Eigen::MatrixBase<ColumnVector<4>>&, const Eigen::MatrixBase<SquareMatrix<4>>&);
extern template double normalised_squared_error<ColumnVector<6>, SquareMatrix<6>>(
    const Eigen::MatrixBase<ColumnVector<6>>&, const Eigen::MatrixBase<SquareMatrix<6>>&);
extern template double normalised_squared_error<ColumnVector<15>, SquareMatrix<15>>(
    const Eigen::MatrixBase<ColumnVector<15>>&, const Eigen::MatrixBase<SquareMatrix<15>>&);

}  // namespace quadnav::math
