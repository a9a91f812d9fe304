#pragma once
// The configuration keys of the estimation structs that more than one file reads: the full
// filter's engine, the IMU guard and the fault handling (IR plausibility range, divergence
// supervisor). `quadnav estimate`'s config (replay) and a scenario's in-loop `estimator` block
// (sim) read them through these, with the file/key/line errors of io::ConfigNode.

#include "quadnav/estimation/full_filter.hpp"
#include "quadnav/estimation/supervisor.hpp"
#include "quadnav/io/config.hpp"

namespace quadnav::estimation {

/// Key `engine` (ekf, ukf) and child `ukf` (alpha, beta, kappa, skip_ambiguous).
void read_filter_engine(const io::ConfigNode& node, FilterEngine& engine, UkfOptions& ukf);
/// The `imu_guard` block (docs/reliability.md, "Faults").
void read_imu_guard(const io::ConfigNode& node, ImuGuardConfig& g);
/// The `faults` block: ir_min_m, ir_max_m and child `supervisor`.
void read_fault_handling(const io::ConfigNode& node, FaultHandlingConfig& f);

}  // namespace quadnav::estimation
