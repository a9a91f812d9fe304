#include "quadnav/sensors/sense.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "quadnav/io/error.hpp"
#include "quadnav/math/time.hpp"
#include "quadnav/sensors/ir_range.hpp"
#include "quadnav/sensors/random.hpp"

namespace quadnav::sensors {
namespace {

struct TrackPose {
  Eigen::Vector3d position_ned_m;
  Eigen::Matrix3d R_ned_body;
};

// The reference rows with a whole pose, and the pose between them at increasing times.
class PoseTrack {
 public:
  PoseTrack(const records::ReferenceLog& reference, double max_gap_s)
      : max_gap_us_(math::duration_us(max_gap_s)) {
    for (const records::ReferenceRow& r : reference.rows) {
      if (r.position_ned_m && r.q_ned_body) rows_.push_back(&r);
    }
  }
  bool empty() const { return rows_.empty(); }
  std::uint64_t first_us() const { return rows_.front()->time_us; }
  std::uint64_t last_us() const { return rows_.back()->time_us; }

  /// The pose at time_us (not decreasing from call to call), if the rows around it give one.
  std::optional<TrackPose> at(std::uint64_t time_us) {
    while (next_ + 1 < rows_.size() && rows_[next_ + 1]->time_us <= time_us) ++next_;
    const records::ReferenceRow& a = *rows_[next_];
    if (a.time_us == time_us) return TrackPose{*a.position_ned_m, a.q_ned_body->normalized().toRotationMatrix()};
    if (a.time_us > time_us || next_ + 1 >= rows_.size()) return std::nullopt;
    const records::ReferenceRow& b = *rows_[next_ + 1];
    if (b.time_us - a.time_us > max_gap_us_) return std::nullopt;
    const double f = static_cast<double>(time_us - a.time_us) / static_cast<double>(b.time_us - a.time_us);
    const Eigen::Quaterniond q = a.q_ned_body->normalized().slerp(f, b.q_ned_body->normalized());
    return TrackPose{(1.0 - f) * *a.position_ned_m + f * *b.position_ned_m, q.toRotationMatrix()};
  }

 private:
  std::vector<const records::ReferenceRow*> rows_;
  std::uint64_t max_gap_us_;
  std::size_t next_{0};
};

}  // namespace

SenseResult sense_along(const records::ReferenceLog& reference, const SenseConfig& config,
                        const records::SensorLog* log, const records::LogMetadata* log_meta) {
  validate(config.sensors);
  if ((config.ir_mask & 0x3F) == 0) throw std::invalid_argument("sense: no IR sensor to sense (an empty set)");
  if (!(config.max_pose_gap_s > 0.0)) throw std::invalid_argument("sense: max_pose_gap_s must be > 0");
  if (log == nullptr || log->rows.empty()) throw std::invalid_argument("sense: a log with rows to merge into is needed");
  PoseTrack track(reference, config.max_pose_gap_s);
  if (track.empty()) {
    throw io::InputError(reference.file, 0, "x_m", "no row with both a position (x_m, y_m, z_m) and an attitude to sense along");
  }

  SenseResult out;
  out.log = *log;
  out.meta = log_meta != nullptr ? *log_meta : records::LogMetadata{};
  out.meta.room = config.sensors.room;
  records::LogMetadata described;
  describe(config.sensors, described);

  std::vector<records::SensorSample>& rows = out.log.rows;
  // Ticks between the first and the last time that both the reference and the log cover.
  const std::uint64_t begin_us = std::max(track.first_us(), rows.front().time_us);
  const std::uint64_t end_us = std::min(track.last_us(), rows.back().time_us);
  for (int s = 0; s < math::kIrSensorCount; ++s) {
    const auto k = static_cast<std::size_t>(s);
    const IrConfig& ir = config.sensors.ir[k];
    if (!ir.enabled || (config.ir_mask & (1u << s)) == 0) continue;
    SenseCounts counts;
    // The ranger's column is the sensed one from here on: what the log held is replaced.
    for (records::SensorSample& r : rows) {
      if (r.ir_m[k]) {
        ++counts.replaced;
        r.ir_m[k].reset();
      }
    }
    out.log.columns.ir[k] = true;
    out.meta.ir[k] = described.ir[k];

    const auto sensor = static_cast<math::IrSensor>(s);
    IrRangeModel model(sensor, ir, config.sensors.room);
    // The same streams as SensorSuite's rangers.
    Generator gen = make_generator(config.seed, static_cast<std::uint64_t>(static_cast<int>(Stream::kIrX1) + s));
    Generator near_gen = make_generator(config.seed, static_cast<std::uint64_t>(static_cast<int>(Stream::kIrNearX1) + s));
    PoseTrack poses = track;
    std::size_t row = 0;
    std::uint64_t placed_on = ~std::uint64_t{0};  // the log row the last reading landed on
    for (std::uint64_t t = model.next_due_us(); t <= end_us; t = model.next_due_us()) {
      if (t < begin_us) {  // before the flight both cover: drawn, not counted
        model.skip(t, gen, near_gen);
        continue;
      }
      ++counts.ticks;
      const std::optional<TrackPose> pose = poses.at(t);
      if (!pose) {
        model.skip(t, gen, near_gen);
        ++counts.no_pose;
        continue;
      }
      const std::optional<IrRangeModel::Reading> reading = model.sample(t, pose->position_ned_m, pose->R_ned_body, gen, near_gen);
      if (!reading) {
        ++counts.no_reading;
        continue;
      }
      while (rows[row].time_us < t) ++row;  // t <= end_us <= the last row's time
      if (placed_on == row) ++counts.superseded; else ++counts.readings;
      rows[row].ir_m[k] = reading->range_m;
      placed_on = row;
    }
    out.counts[k] = counts;
  }
  return out;
}

}  // namespace quadnav::sensors
