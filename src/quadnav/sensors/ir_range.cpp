#include "quadnav/sensors/ir_range.hpp"

#include <algorithm>

namespace quadnav::sensors {

IrConfig default_ir_config(math::IrSensor sensor) {
  IrConfig config;
  config.offset_body_m = math::ir_default_offset_body_m(sensor);
  if (sensor == math::IrSensor::kZ1) config.fused_pair = true;
  return config;
}

std::optional<math::RayHit<double>> ir_true_hit(const math::Room& room, math::IrSensor sensor,
                                                const Eigen::Vector3d& offset_body_m,
                                                const Eigen::Vector3d& position_ned_m,
                                                const Eigen::Matrix3d& R_ned_body) {
  const Eigen::Vector3d origin = math::ir_origin_ned(position_ned_m, R_ned_body, offset_body_m);
  if (!math::contains(room, origin)) return std::nullopt;
  const Eigen::Vector3d dir = R_ned_body * math::ir_axis_body<double>(sensor);
  return math::first_hit(room, origin, dir);
}

IrRangeModel::IrRangeModel(math::IrSensor sensor, const IrConfig& config, const math::Room& room)
    : sensor_(sensor),
      config_(config),
      room_(room),
      schedule_(config.channel.rate_hz, config.channel.phase_us),
      near_schedule_(config.near_channel.rate_hz, config.near_channel.phase_us) {}

std::optional<IrRangeModel::Reading> IrRangeModel::sample(std::uint64_t time_us,
                                                          const Eigen::Vector3d& position_ned_m,
                                                          const Eigen::Matrix3d& R_ned_body,
                                                          Generator& gen, Generator& near_gen) {
  const bool far_due = schedule_.poll(time_us);
  const bool near_due = config_.fused_pair && near_schedule_.poll(time_us);
  if (!far_due && !near_due) return std::nullopt;
  // One draw per due tick, before any gating.
  const double far_noise = far_due ? math::standard_normal(gen) : 0.0;
  const double near_noise = near_due ? math::standard_normal(near_gen) : 0.0;

  const auto hit = ir_true_hit(room_, sensor_, config_.offset_body_m, position_ned_m, R_ned_body);
  if (!hit) return std::nullopt;
  const double d = hit->distance_m;
  const bool use_near = config_.fused_pair && d < config_.switch_distance_m;
  const IrChannel& channel = use_near ? config_.near_channel : config_.channel;
  if (!(use_near ? near_due : far_due)) return std::nullopt;
  if (d < channel.min_range_m || d > channel.max_range_m) return std::nullopt;  // 5-4-2: no sample
  return Reading{d + channel.noise_sigma_m * (use_near ? near_noise : far_noise), hit->wall};  // (5-11)
}

void IrRangeModel::skip(std::uint64_t time_us, Generator& gen, Generator& near_gen) {
  if (schedule_.poll(time_us)) (void)math::standard_normal(gen);
  if (config_.fused_pair && near_schedule_.poll(time_us)) (void)math::standard_normal(near_gen);
}

std::uint64_t IrRangeModel::next_due_us() const {
  return config_.fused_pair ? std::min(schedule_.next_due_us(), near_schedule_.next_due_us())
                            : schedule_.next_due_us();
}

}  // namespace quadnav::sensors
