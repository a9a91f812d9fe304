#pragma once
// What the navigation filter's host tests share: the onboard nominal (float) from a double one.

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "quadnav/onboard/nav_filter.hpp"

namespace quadnav::onboard::test {

inline NavNominal to_float_nominal(const Eigen::Vector3d& p, const Eigen::Vector3d& v, const Eigen::Vector3d& ba,
                                   const Eigen::Quaterniond& q, const Eigen::Vector3d& bg) {
  NavNominal f;
  for (int i = 0; i < 3; ++i) {
    f.p[i] = static_cast<float>(p(i));
    f.v[i] = static_cast<float>(v(i));
    f.ba[i] = static_cast<float>(ba(i));
    f.bg[i] = static_cast<float>(bg(i));
  }
  f.q[0] = static_cast<float>(q.w());
  f.q[1] = static_cast<float>(q.x());
  f.q[2] = static_cast<float>(q.y());
  f.q[3] = static_cast<float>(q.z());
  return f;
}

}  // namespace quadnav::onboard::test
