// The full filter's error-state engine (full.formulation: mekf), instantiated once here (the
// `extern template` declarations in full_filter.hpp keep every other translation unit from
// instantiating it).
#include "quadnav/estimation/full_filter.hpp"
#include "quadnav/estimation/ekf.hpp"

namespace quadnav::estimation {

template class Ekf<NavMekfModel, kFullKinds>;
template UpdateResult Ekf<NavMekfModel, kFullKinds>::update(const FullErrorStateMagMeasurement&, const Eigen::Vector3d&);
template UpdateResult Ekf<NavMekfModel, kFullKinds>::update(const FullErrorStateIrMeasurement&,
                                                             const Eigen::Matrix<double, 1, 1>&);

}  // namespace quadnav::estimation
