#pragma once
// The matrix exponentials of the sizes the tests' own models use (the linear models of the engine
// tests: Van Loan 2N = 8, thesis N + L = 6, the scalar models' 2; linalg_test's 2 ... 16),
// instantiated once in expm_sizes.cpp (the test library quadnav_test_expm) instead of in every
// test file: as math::expm's production sizes in linalg.hpp (issue 13 item 8, CI time).

#include "quadnav/math/linalg.hpp"

namespace quadnav::math {

extern template SquareMatrix<2> expm<SquareMatrix<2>>(const Eigen::MatrixBase<SquareMatrix<2>>&);
extern template SquareMatrix<3> expm<SquareMatrix<3>>(const Eigen::MatrixBase<SquareMatrix<3>>&);
extern template SquareMatrix<4> expm<SquareMatrix<4>>(const Eigen::MatrixBase<SquareMatrix<4>>&);
extern template SquareMatrix<6> expm<SquareMatrix<6>>(const Eigen::MatrixBase<SquareMatrix<6>>&);
extern template SquareMatrix<8> expm<SquareMatrix<8>>(const Eigen::MatrixBase<SquareMatrix<8>>&);
extern template SquareMatrix<10> expm<SquareMatrix<10>>(const Eigen::MatrixBase<SquareMatrix<10>>&);
extern template SquareMatrix<16> expm<SquareMatrix<16>>(const Eigen::MatrixBase<SquareMatrix<16>>&);

}  // namespace quadnav::math
