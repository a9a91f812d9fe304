#pragma once
// The sensor models along a recorded trajectory (`quadnav sense`, issue 15 item 6): given the
// position and attitude a reference log holds (motion capture, another estimator, a truth.csv),
// the IR rangers of a setup sample as they would have on that flight — the exact ray from their
// mounting point to the first wall (IrRangeModel: types, ranges, fused pairs, rates on their own
// phase, noise, seeded) — and their readings are merged into a log of the same flight (its IMU and
// magnetometer kept). This is how a user tries a sensor layout on their own IMU recordings.
//
// Each tick of a ranger takes the pose at its own time: position interpolated linearly and
// attitude by slerp between the two reference rows around it, if both have a pose and lie at most
// max_pose_gap_s apart (else the tick has no pose: no reading, counted, its noise drawn all the
// same). A reading lands on the first row of the log at or after its time (the log's rows keep
// their times); without a log every reading is a row of its own.

#include <array>
#include <cstdint>
#include <optional>

#include "quadnav/records/metadata.hpp"
#include "quadnav/records/reference.hpp"
#include "quadnav/records/sensors_csv.hpp"
#include "quadnav/sensors/suite.hpp"

namespace quadnav::sensors {

struct SenseConfig {
  SensorConfig sensors{};   // its room and its IR rangers (enabled ones with a bit in ir_mask)
  std::uint8_t ir_mask{0x3F};  // which rangers to sense (bit s: math::IrSensor s)
  std::uint64_t seed{1};       // stream kIrX1 + s (and kIrNearX1 + s) of make_generator, as SensorSuite
  double max_pose_gap_s{0.05};  // reference rows further apart than this give no pose between them
};

/// Per ranger, what happened to its ticks.
struct SenseCounts {
  std::uint64_t ticks{0};         // due samples over the time both the reference and the log cover
  std::uint64_t readings{0};      // log rows holding a sensed reading
  std::uint64_t no_pose{0};       // the reference had no pose there
  std::uint64_t no_reading{0};    // a pose but no reading: the true distance outside the range of
                                  // the channel that was due (or a fused pair's other channel's turn)
  std::uint64_t replaced{0};      // log cells that held a reading of this ranger before
  std::uint64_t superseded{0};    // two readings on one log row: the later kept
};

struct SenseResult {
  records::SensorLog log;      // the merged rows (columns: the log's, with the sensed rangers)
  records::LogMetadata meta;   // the log's metadata with the sensed rangers and the room
  std::array<std::optional<SenseCounts>, math::kIrSensorCount> counts{};  // sensed rangers only
};

/// Merges the sensed rangers into `log` (required, with rows: its IMU drives every filter; a
/// ranger's column is replaced whole) and `log_meta` (may be null: then a metadata of the room and
/// the rangers alone). Throws std::invalid_argument for a bad config (validate's messages, an
/// empty mask) and io::InputError when the reference has no row with a whole pose.
SenseResult sense_along(const records::ReferenceLog& reference, const SenseConfig& config,
                        const records::SensorLog* log, const records::LogMetadata* log_meta);

}  // namespace quadnav::sensors
