#include "expm_sizes.hpp"

namespace quadnav::math {

template SquareMatrix<2> expm<SquareMatrix<2>>(const Eigen::MatrixBase<SquareMatrix<2>>&);
template SquareMatrix<3> expm<SquareMatrix<3>>(const Eigen::MatrixBase<SquareMatrix<3>>&);
template SquareMatrix<4> expm<SquareMatrix<4>>(const Eigen::MatrixBase<SquareMatrix<4>>&);
template SquareMatrix<6> expm<SquareMatrix<6>>(const Eigen::MatrixBase<SquareMatrix<6>>&);
template SquareMatrix<8> expm<SquareMatrix<8>>(const Eigen::MatrixBase<SquareMatrix<8>>&);
template SquareMatrix<10> expm<SquareMatrix<10>>(const Eigen::MatrixBase<SquareMatrix<10>>&);
template SquareMatrix<16> expm<SquareMatrix<16>>(const Eigen::MatrixBase<SquareMatrix<16>>&);

}  // namespace quadnav::math
