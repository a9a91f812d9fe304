#include "quadnav/math/linalg.hpp"

namespace quadnav::math {

Eigen::MatrixXd expm_dynamic(const Eigen::MatrixXd& a) { return expm(a); }

DiscreteSystem<Eigen::Dynamic> van_loan_dynamic(const Eigen::MatrixXd& F, const Eigen::MatrixXd& G,
                                                const Eigen::MatrixXd& Qc, double dt_s) {
  return van_loan<Eigen::Dynamic, Eigen::Dynamic>(F, G, Qc, dt_s);
}

}  // namespace quadnav::math
