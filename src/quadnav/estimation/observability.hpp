#pragma once
// Observability of the linearised filters (6-2-1, 6-2-4): W = [H; HF; ...; HF^(n-1)] (6-19) at a
// state and input, from the analytic Jacobians; rank by SVD with a relative tolerance
// (sigma_i > tol * sigma_max) and the condition number sigma_max / sigma_min of the raw W (no
// state scaling, as the thesis), with the right singular vector of sigma_min (the weakest
// direction). Also per sample along a trajectory, and the table of all 63 IR subsets.

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "quadnav/estimation/ahrs_filter.hpp"
#include "quadnav/estimation/full_filter.hpp"

namespace quadnav::estimation {

struct ObservabilityReport {
  int states{0};
  int rank{0};
  double condition{0.0};             // sigma_max / sigma_min (inf when sigma_min == 0)
  Eigen::VectorXd singular_values;   // descending
  Eigen::VectorXd weakest_direction; // right singular vector of sigma_min (unit)
  Eigen::MatrixXd unobservable_basis; // right singular vectors past the rank: an orthonormal basis
                                      // of W's null space (states x (states - rank); no columns
                                      // when observable)
  bool observable() const { return rank == states; }
};

/// How much of state i lies in W's null space: the length of the unit vector e_i's projection onto
/// it (row i of unobservable_basis), 0 (observable) ... 1 (the state alone is unobservable).
Eigen::VectorXd unobservable_shares(const ObservabilityReport& r);
/// A state counts as part of the unobservable direction when its share is at least this.
constexpr double kUnobservableShare = 0.1;
/// The states in the unobservable direction, in index order (NavIndex or AhrsIndex): those whose
/// share is at least kUnobservableShare. Empty when W has full rank.
std::vector<int> unobservable_states(const ObservabilityReport& r);
/// The same from the shares already computed (unobservable_shares).
std::vector<int> unobservable_states(const Eigen::VectorXd& shares);

/// W = [H; H F; ...; H F^(n-1)] (6-19).
Eigen::MatrixXd observability_matrix(const Eigen::MatrixXd& F, const Eigen::MatrixXd& H);
/// Rank (relative tolerance), condition number and weakest direction of W(F, H).
ObservabilityReport analyse_observability(const Eigen::MatrixXd& F, const Eigen::MatrixXd& H,
                                          double relative_tolerance = 1e-10);

/// Bit s (0..5 = X1, X2, Y1, Y2, Z1, Z2) set: that IR sensor is used.
using IrMask = std::uint8_t;
constexpr IrMask kAllIr = 0x3F;
/// "X1-X2-Y1-Y2-Z1-Z2" style name ("none" for 0).
std::string ir_mask_name(IrMask mask);
/// Parses "X1,Y1,Z1" or "X1-Y1-Z1" (case-insensitive); throws std::invalid_argument naming the
/// bad token.
IrMask parse_ir_mask(const std::string& text);

/// Stacked H of the full filter: 3 magnetometer rows (if include_mag) then the selected IR rows,
/// each at its wall assigned at x.
Eigen::MatrixXd full_measurement_jacobian(const FullSetup& setup, const NavModel::StateVector& x,
                                          IrMask mask, IrModelForm form, bool include_mag = true);

ObservabilityReport full_observability(const FullSetup& setup, const NavModel::StateVector& x,
                                       const NavModel::InputVector& u, IrMask mask,
                                       IrModelForm form = IrModelForm::kExact,
                                       double relative_tolerance = 1e-10);
ObservabilityReport ahrs_observability(const AhrsSetup& setup, const AhrsModel::StateVector& x,
                                       const AhrsModel::InputVector& gyro_rad_s,
                                       double relative_tolerance = 1e-10);

struct IrSubsetRow {
  IrMask mask{0};
  std::string name;
  int sensors{0};
  ObservabilityReport report;
};
/// All 63 non-empty IR subsets at one state and input, ordered by mask.
std::vector<IrSubsetRow> ir_subset_table(const FullSetup& setup, const NavModel::StateVector& x,
                                         const NavModel::InputVector& u,
                                         IrModelForm form = IrModelForm::kExact,
                                         double relative_tolerance = 1e-10);

/// Observability degree over time: one report per (state, input) sample.
std::vector<ObservabilityReport> full_observability_along(
    const FullSetup& setup, const std::vector<NavModel::StateVector>& states,
    const std::vector<NavModel::InputVector>& inputs, IrMask mask,
    IrModelForm form = IrModelForm::kExact, double relative_tolerance = 1e-10);

}  // namespace quadnav::estimation
