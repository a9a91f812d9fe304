#pragma once
// The filters' setup from a log's metadata (docs/log-format.md): the one place that turns what a
// log says about its world (gravity, the room, the magnetic reference, the IR mounting points,
// the IMU's rate and full scale) into the filters' setup. A field the metadata lacks is left as
// the caller had it (the config or the thesis defaults).

#include "quadnav/estimation/ahrs_filter.hpp"
#include "quadnav/estimation/full_filter.hpp"
#include "quadnav/estimation/observability.hpp"
#include "quadnav/records/metadata.hpp"

namespace quadnav::estimation {

/// Gravity, room, magnetic reference (reference_ned, else inclination and declination), IR offsets.
void apply_metadata(const records::LogMetadata& meta, FullSetup& setup);
/// Gravity, room, magnetic reference.
void apply_metadata(const records::LogMetadata& meta, AhrsSetup& setup);
/// The IMU guard's nominal period (the gyro's rate) and, when `limits`, its limits (full scale).
void apply_metadata(const records::LogMetadata& meta, ImuGuardConfig& guard, bool limits);
/// The IR sensors on the vehicle as a mask (bit s = X1 ... Z2).
inline IrMask ir_mask_of(const records::LogMetadata& meta) { return meta.ir_mask(); }

}  // namespace quadnav::estimation
