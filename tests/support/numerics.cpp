#include "numerics.hpp"

#include <Eigen/Eigenvalues>

namespace quadnav::test {

double min_symmetric_eigenvalue(const Eigen::MatrixXd& s) {
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(s, Eigen::EigenvaluesOnly);
  return es.eigenvalues().minCoeff();
}

Eigen::VectorXcd eigenvalues(const Eigen::MatrixXd& a) { return a.eigenvalues(); }

}  // namespace quadnav::test

namespace quadnav::math {

template SquareMatrix<2> expm<SquareMatrix<2>>(const Eigen::MatrixBase<SquareMatrix<2>>&);
template SquareMatrix<3> expm<SquareMatrix<3>>(const Eigen::MatrixBase<SquareMatrix<3>>&);
template SquareMatrix<4> expm<SquareMatrix<4>>(const Eigen::MatrixBase<SquareMatrix<4>>&);
template SquareMatrix<6> expm<SquareMatrix<6>>(const Eigen::MatrixBase<SquareMatrix<6>>&);
template SquareMatrix<8> expm<SquareMatrix<8>>(const Eigen::MatrixBase<SquareMatrix<8>>&);

template double normalised_squared_error<ColumnVector<3>, SquareMatrix<3>>(
    const Eigen::MatrixBase<ColumnVector<3>>&, const Eigen::MatrixBase<SquareMatrix<3>>&);
template double normalised_squared_error<ColumnVector<4>, SquareMatrix<4>>(
    const Eigen::MatrixBase<ColumnVector<4>>&, const Eigen::MatrixBase<SquareMatrix<4>>&);
template double normalised_squared_error<ColumnVector<6>, SquareMatrix<6>>(
    const Eigen::MatrixBase<ColumnVector<6>>&, const Eigen::MatrixBase<SquareMatrix<6>>&);
template double normalised_squared_error<ColumnVector<15>, SquareMatrix<15>>(
    const Eigen::MatrixBase<ColumnVector<15>>&, const Eigen::MatrixBase<SquareMatrix<15>>&);

}  // namespace quadnav::math
