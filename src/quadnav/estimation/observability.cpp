#include "quadnav/estimation/observability.hpp"

#include <algorithm>
#include <cctype>
#include <limits>
#include <stdexcept>

#include <Eigen/SVD>

#include "quadnav/estimation/measurements/accel.hpp"
#include "quadnav/estimation/measurements/mag.hpp"

namespace quadnav::estimation {

Eigen::MatrixXd observability_matrix(const Eigen::MatrixXd& F, const Eigen::MatrixXd& H) {
  const Eigen::Index n = F.rows();
  if (F.cols() != n || H.cols() != n) throw std::invalid_argument("observability_matrix: sizes");
  const Eigen::Index m = H.rows();
  Eigen::MatrixXd W(m * n, n);
  Eigen::MatrixXd block = H;
  for (Eigen::Index k = 0; k < n; ++k) {
    W.middleRows(k * m, m) = block;  // H F^k
    block = block * F;
  }
  return W;
}

ObservabilityReport analyse_observability(const Eigen::MatrixXd& F, const Eigen::MatrixXd& H,
                                          double relative_tolerance) {
  const Eigen::MatrixXd W = observability_matrix(F, H);
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(W, Eigen::ComputeFullV);
  ObservabilityReport r;
  r.states = static_cast<int>(F.rows());
  r.singular_values = svd.singularValues();
  const double smax = r.singular_values.size() > 0 ? r.singular_values(0) : 0.0;
  r.rank = 0;
  for (Eigen::Index i = 0; i < r.singular_values.size(); ++i) {
    if (r.singular_values(i) > relative_tolerance * smax) ++r.rank;
  }
  const double smin = r.singular_values.size() > 0 ? r.singular_values(r.singular_values.size() - 1)
                                                   : 0.0;
  r.condition = smin > 0.0 ? smax / smin : std::numeric_limits<double>::infinity();
  r.weakest_direction = svd.matrixV().col(svd.matrixV().cols() - 1);
  r.unobservable_basis = svd.matrixV().rightCols(svd.matrixV().cols() - r.rank);
  return r;
}

Eigen::VectorXd unobservable_shares(const ObservabilityReport& r) {
  if (r.unobservable_basis.cols() == 0) return Eigen::VectorXd::Zero(r.states);
  return r.unobservable_basis.rowwise().norm();
}

std::vector<int> unobservable_states(const ObservabilityReport& r) { return unobservable_states(unobservable_shares(r)); }

std::vector<int> unobservable_states(const Eigen::VectorXd& share) {
  std::vector<int> out;
  for (Eigen::Index i = 0; i < share.size(); ++i) {
    if (share(i) >= kUnobservableShare) out.push_back(static_cast<int>(i));
  }
  return out;
}

std::string ir_mask_name(IrMask mask) {
  static constexpr const char* kNames[math::kIrSensorCount] = {"X1", "X2", "Y1", "Y2", "Z1", "Z2"};
  std::string out;
  for (int s = 0; s < math::kIrSensorCount; ++s) {
    if (mask & (1u << s)) {
      if (!out.empty()) out += '-';
      out += kNames[s];
    }
  }
  return out.empty() ? "none" : out;
}

IrMask parse_ir_mask(const std::string& text) {
  static constexpr const char* kNames[math::kIrSensorCount] = {"X1", "X2", "Y1", "Y2", "Z1", "Z2"};
  IrMask mask = 0;
  std::string token;
  auto flush = [&]() {
    if (token.empty()) return;
    std::string up = token;
    std::transform(up.begin(), up.end(), up.begin(),
                   [](unsigned char c) { return static_cast<char>(std::toupper(c)); });
    int found = -1;
    for (int s = 0; s < math::kIrSensorCount; ++s) {
      if (up == kNames[s]) found = s;
    }
    if (found < 0) {
      throw std::invalid_argument("unknown IR sensor '" + token + "' (use X1, X2, Y1, Y2, Z1, Z2)");
    }
    mask = static_cast<IrMask>(mask | (1u << found));
    token.clear();
  };
  for (char c : text) {
    if (c == ',' || c == '-' || c == ' ') {
      flush();
    } else {
      token += c;
    }
  }
  flush();
  return mask;
}

Eigen::MatrixXd full_measurement_jacobian(const FullSetup& setup, const NavModel::StateVector& x,
                                          IrMask mask, IrModelForm form, bool include_mag) {
  constexpr int N = NavModel::kStates;
  std::vector<Eigen::Matrix<double, 1, N>> rows;
  if (include_mag) {
    const MagMeasurement<N, kNavPhi> mag(setup.reference_ned(), Eigen::Vector3d::Ones(), kFullMag);
    Eigen::Vector3d h;
    Eigen::Matrix<double, 3, N> H;
    mag.evaluate(x, h, H);
    for (int i = 0; i < 3; ++i) rows.emplace_back(H.row(i));
  }
  for (int s = 0; s < math::kIrSensorCount; ++s) {
    if (!(mask & (1u << s))) continue;
    const auto su = static_cast<std::size_t>(s);
    const IrRangeMeasurement<N, kNavX, kNavPhi> ir(setup.room, static_cast<math::IrSensor>(s),
                                                   setup.ir_offsets_body_m[su], form, 1.0,
                                                   ir_kind(s));
    Eigen::Matrix<double, 1, 1> h;
    Eigen::Matrix<double, 1, N> H;
    if (!ir.evaluate(x, h, H)) {
      throw std::invalid_argument("full_measurement_jacobian: IR " + ir_mask_name(IrMask(1u << s)) +
                                  " undefined at this state (ray parallel to its wall or outside)");
    }
    rows.push_back(H);
  }
  Eigen::MatrixXd out(static_cast<Eigen::Index>(rows.size()), N);
  for (std::size_t i = 0; i < rows.size(); ++i) out.row(static_cast<Eigen::Index>(i)) = rows[i];
  return out;
}

ObservabilityReport full_observability(const FullSetup& setup, const NavModel::StateVector& x,
                                       const NavModel::InputVector& u, IrMask mask,
                                       IrModelForm form, double relative_tolerance) {
  const NavModel model(NavModel::NoiseVector::Ones(), setup.gravity_m_s2);
  NavModel::StateMatrix F;
  NavModel::NoiseMatrix G;
  model.jacobians(x, u, F, G);
  return analyse_observability(F, full_measurement_jacobian(setup, x, mask, form),
                               relative_tolerance);
}

ObservabilityReport ahrs_observability(const AhrsSetup& setup, const AhrsModel::StateVector& x,
                                       const AhrsModel::InputVector& gyro_rad_s,
                                       double relative_tolerance) {
  constexpr int N = AhrsModel::kStates;
  const AhrsModel model(AhrsModel::NoiseVector::Ones());
  AhrsModel::StateMatrix F;
  AhrsModel::NoiseMatrix G;
  model.jacobians(x, gyro_rad_s, F, G);
  const StaticAccelMeasurement<N, kAhrsPhi> acc(setup.gravity_m_s2, Eigen::Vector3d::Ones(),
                                                kAhrsAccel);
  const MagMeasurement<N, kAhrsPhi> mag(setup.reference_ned(), Eigen::Vector3d::Ones(), kAhrsMag);
  Eigen::Vector3d h;
  Eigen::Matrix<double, 3, N> Ha, Hm;
  acc.evaluate(x, h, Ha);
  mag.evaluate(x, h, Hm);
  Eigen::MatrixXd H(6, N);
  H << Ha, Hm;  // (6-26) order
  return analyse_observability(F, H, relative_tolerance);
}

std::vector<IrSubsetRow> ir_subset_table(const FullSetup& setup, const NavModel::StateVector& x,
                                         const NavModel::InputVector& u, IrModelForm form,
                                         double relative_tolerance) {
  std::vector<IrSubsetRow> rows;
  rows.reserve(63);
  for (unsigned m = 1; m <= kAllIr; ++m) {
    IrSubsetRow row;
    row.mask = static_cast<IrMask>(m);
    row.name = ir_mask_name(row.mask);
    for (int s = 0; s < math::kIrSensorCount; ++s) row.sensors += (m >> s) & 1u;
    row.report = full_observability(setup, x, u, row.mask, form, relative_tolerance);
    rows.push_back(std::move(row));
  }
  return rows;
}

std::vector<ObservabilityReport> full_observability_along(
    const FullSetup& setup, const std::vector<NavModel::StateVector>& states,
    const std::vector<NavModel::InputVector>& inputs, IrMask mask, IrModelForm form,
    double relative_tolerance) {
  if (states.size() != inputs.size()) {
    throw std::invalid_argument("full_observability_along: states and inputs differ in length");
  }
  std::vector<ObservabilityReport> out;
  out.reserve(states.size());
  for (std::size_t i = 0; i < states.size(); ++i) {
    out.push_back(full_observability(setup, states[i], inputs[i], mask, form, relative_tolerance));
  }
  return out;
}

}  // namespace quadnav::estimation
