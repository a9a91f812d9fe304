// The full filter's EKF engine, instantiated once here (the `extern template`
// declarations in full_filter.hpp keep every other translation unit from instantiating it).
#include "quadnav/estimation/full_filter.hpp"
#include "quadnav/estimation/ekf.hpp"

namespace quadnav::estimation {

template class Ekf<NavModel, kFullKinds>;
template UpdateResult Ekf<NavModel, kFullKinds>::update(const FullMagMeasurement&, const Eigen::Vector3d&);
template UpdateResult Ekf<NavModel, kFullKinds>::update(const FullIrMeasurement&, const Eigen::Matrix<double, 1, 1>&);

}  // namespace quadnav::estimation
