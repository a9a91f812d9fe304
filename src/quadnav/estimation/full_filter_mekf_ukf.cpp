// The full filter's unscented error-state engine (full.formulation: mekf with full.engine: ukf),
// instantiated once here (the `extern template` declarations in full_filter.hpp keep every other
// translation unit from instantiating it).
#include "quadnav/estimation/full_filter.hpp"
#include "quadnav/estimation/ukf.hpp"

namespace quadnav::estimation {

template class Ukf<NavMekfModel, kFullKinds>;
template UpdateResult Ukf<NavMekfModel, kFullKinds>::update(const FullErrorStateMagMeasurement&, const Eigen::Vector3d&);
template UpdateResult Ukf<NavMekfModel, kFullKinds>::update(const FullErrorStateIrMeasurement&,
                                                             const Eigen::Matrix<double, 1, 1>&);

}  // namespace quadnav::estimation
