// The full filter's unscented engine, instantiated once here (the `extern template`
// declarations in full_filter.hpp keep every other translation unit from instantiating it).
#include "quadnav/estimation/full_filter.hpp"
#include "quadnav/estimation/ukf.hpp"

namespace quadnav::estimation {

template class Ukf<NavModel, kFullKinds>;
template UpdateResult Ukf<NavModel, kFullKinds>::update(const FullMagMeasurement&, const Eigen::Vector3d&);
template UpdateResult Ukf<NavModel, kFullKinds>::update(const FullIrMeasurement&, const Eigen::Matrix<double, 1, 1>&);

}  // namespace quadnav::estimation
