#pragma once
// The simulator's downlink byte stream (thesis 8-1, table 8-2, App. C): what the vehicle would send
// to the ground during a simulated flight, so that the ground path (decode -> calibrate ->
// estimate) can be run on a flight whose truth is known.
//
// At every downlink reset (100.8065 Hz) one pack of the 20 addresses in kDownlinkOrder carries the
// LATEST value of each sensor (8-1: the downlink sends the latest ADC values; 9-4: the values of one
// pack were not sampled at one instant):
//
//   gyro, accelerometer   latest simulated sample -> App. C counts, 10-bit, clipped
//   magnetometer          latest normalised sample -> F m + delta(u) (App. C throttle effect of the
//                         commanded throttle u at that sample), int16
//   IR                    each simulated reading is one sensor update: inverse of (9-1),
//                         IR = a / (d - b), with the interference of calibration/ir_signal.hpp
//                         (5-4-1) drawn per update and held; every pack reads the held output
//                         with ADC noise (docs/telemetry.md, "The simulator's stream")
//   battery               constant, the supply voltage
//   RC                    throttle u = mean commanded motor voltage / u_max; roll and pitch sticks
//                         the commanded angles over the tilt limit; yaw stick neutral
//
// then encoded (telemetry::encode_pack, in the thesis format or with a CRC-7 a frame:
// downlink_check) and, optionally, damaged: each byte is replaced by a
// different random byte with probability byte_error_rate. Deterministic: the same seed gives the
// same bytes.
//
// sim::fly() knows nothing of this stream: RawBinRecorder is a sim::FlightRecorder that the
// command line attaches to the flight when the scenario says telemetry.raw_bin
// (raw_bin_recorder()), so that sim does not depend on calibration and telemetry.

#include <array>
#include <bitset>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "quadnav/calibration/calibration_config.hpp"
#include "quadnav/calibration/ir_signal.hpp"
#include "quadnav/sensors/schedule.hpp"
#include "quadnav/io/output.hpp"
#include "quadnav/sensors/suite.hpp"
#include "quadnav/sim/flight.hpp"
#include "quadnav/sim/scenario.hpp"
#include "quadnav/sim/simulator.hpp"
#include "quadnav/telemetry/downlink_encoder.hpp"

namespace quadnav::hil {

struct RawStreamConfig {
  double downlink_rate_hz{100.8065};  // 8-1, table 8-2 caption
  // The frame format: the thesis's (8-1, the default) or a CRC-7 check byte a frame.
  telemetry::DownlinkCheck downlink_check{telemetry::DownlinkCheck::kNone};
  // Probability that a byte is replaced by a different random byte (positions are kept).
  double byte_error_rate{0.0};
  // App. C: zeros, scale factors, IR curves (ir.channel_type: the curve of each IR address),
  // magnetometer field counts and throttle polynomials, RC and battery scaling.
  calibration::CalibrationConfig calibration{};
  // 5-4-1 interference per IR update (p_start, p_continue, factor_min, factor_max) and the ADC
  // noise of each read (adc_noise_sigma_counts). update_rate_hz, phase_us and range_noise_sigma_m
  // are not used: the updates and their range noise are the sensors module's readings.
  calibration::IrInterferenceConfig interference{};
  double battery_v{12.0};                 // supply voltage (the simulator has no battery model)
  double motor_voltage_max_V{12.0};       // throttle u = mean motor voltage / this
  double tilt_limit_rad{math::deg_to_rad(20.0)};  // |roll/pitch stick| = 1 at this commanded angle
};

/// The IR type whose table 7-2 range is nearest to a simulated channel's range.
calibration::IrType ir_type_of(const sensors::IrChannel& channel);

/// The stream of a scenario: App. C calibration with each IR address's curve the type of that
/// sensor's (far) channel, ir.downward_pair false (ir_z2 carries the upward sensor Z2), the
/// telemetry keys of the scenario (downlink_check, byte_error_rate, ir_interference_p), battery and throttle
/// scaling from the vehicle (u_max), sticks from the controller's tilt limit.
RawStreamConfig raw_stream_config(const sim::Scenario& scenario);

/// Throws std::invalid_argument naming the first bad field.
void validate(const RawStreamConfig& config);

/// What one pack carried (for tests and diagnostics).
struct RawPack {
  std::uint64_t index{0};
  std::int64_t time_us{0};  // round(index 1e6 / downlink_rate_hz), the decoder's pack time
  std::array<std::int32_t, telemetry::kAddressCount> counts{};  // encoded values, by address
  std::array<std::uint8_t, telemetry::kMaxPackBytes> bytes{};   // as sent, after any damage: size of them
  std::uint8_t size{telemetry::kPackBytes};                     // pack_bytes(downlink_check): 60 or 80
  std::bitset<telemetry::kMaxPackBytes> corrupted;              // bit i: bytes[i] was replaced
  std::uint8_t ir_interfered_mask{0};  // bit k: IR channel k's held update is an interfered one

  std::span<const std::uint8_t> sent() const { return {bytes.data(), size}; }
  /// Whether any byte of the frame in `slot` (of kDownlinkOrder) was replaced.
  bool frame_corrupted(std::uint8_t slot) const {
    const std::size_t f = size / telemetry::kPackFrames;
    for (std::size_t i = slot * f; i < (slot + 1U) * f; ++i) {
      if (corrupted[i]) return true;
    }
    return false;
  }
};

struct RawStreamCounters {
  std::uint64_t packs{0};
  std::uint64_t bytes{0};
  std::uint64_t corrupted_bytes{0};
  std::uint64_t clipped_values{0};  // values on a rail of their format (SI outside the ADC range)
  std::array<std::uint64_t, math::kIrSensorCount> ir_updates{};
  std::array<std::uint64_t, math::kIrSensorCount> ir_interfered{};
  std::array<std::uint64_t, math::kIrSensorCount> ir_no_target{};  // due, no reading (out of range)
};

class RawStream {
 public:
  using ByteSink = std::function<void(std::span<const std::uint8_t>)>;
  using PackObserver = std::function<void(const RawPack&)>;

  /// `sensors` supplies the room, the IR schedules and mounting points; `seed` the random streams
  /// (sensors::stream_seed(seed, kStreamBase + i)). Throws std::invalid_argument for a bad config.
  RawStream(const RawStreamConfig& config, const sensors::SensorConfig& sensors, std::uint64_t seed,
            ByteSink sink, PackObserver observer = {});

  /// Random stream indices (above the sensor suite's 0..14).
  static constexpr std::uint64_t kStreamBase = 64;  // + IR channel 0..5; + 6: byte damage

  /// A simulator sensor sample, with the true pose at its time (for IR sensors that were due but
  /// gave no reading: the count of the true distance, which the ground's range gate drops).
  /// Packs due before sample.time_us are sent first, with the values before this sample.
  void on_sensors(const records::SensorSample& sample, const Eigen::Vector3d& position_ned_m,
                  const Eigen::Quaterniond& q_ned_body);
  /// A controller tick: the commanded throttle and sticks.
  void on_command(const sim::CommandRecord& record);
  /// Sends every pack due before end_time_us.
  void finish(std::uint64_t end_time_us);

  const RawStreamCounters& counters() const { return counters_; }
  const RawStreamConfig& config() const { return config_; }
  /// Time of pack k [us].
  std::int64_t pack_time_us(std::uint64_t k) const;

 private:
  struct IrHeld {
    bool have{false};
    double counts{0.0};  // unrounded held output, interference applied
    bool interfered{false};
  };
  void advance_to(std::uint64_t time_us);
  void send_pack();
  void ir_update(int channel, double distance_m);

  RawStreamConfig config_;
  sensors::SensorConfig sensors_;
  ByteSink sink_;
  PackObserver observer_;
  std::array<calibration::Generator, math::kIrSensorCount> ir_gen_;
  calibration::Generator damage_gen_;
  std::array<std::optional<sensors::RateScheduler>, math::kIrSensorCount> ir_schedule_;
  std::array<IrHeld, math::kIrSensorCount> ir_{};
  // Held counts of the non-IR addresses; 0 until the first sample (a 10-bit rail: rejected).
  std::array<std::int32_t, telemetry::kAddressCount> held_{};
  double throttle_{0.0};
  std::uint64_t next_pack_{0};
  RawStreamCounters counters_{};
};

/// The stream of a flight written to a file: sim::fly() feeds it (sim::FlightRecorder), it writes
/// the bytes atomically and adds the "telemetry" section to summary.json.
class RawBinRecorder final : public sim::FlightRecorder {
 public:
  RawBinRecorder(const sim::Scenario& scenario, const std::string& path);

  void on_command(const sim::CommandRecord& record) override { stream_.on_command(record); }
  void on_sensors(const sensors::SimulatedSample& sample, const vehicle::VehicleState& truth) override {
    stream_.on_sensors(sample.measured, truth.position_ned_m, truth.q_ned_body);
  }
  /// Sends the packs due before end_time_us and commits the file.
  void finish(std::uint64_t end_time_us) override;
  void add_to_summary(io::JsonObject& summary) const override;

  const RawStream& stream() const { return stream_; }

 private:
  std::unique_ptr<io::AtomicFile> file_;  // before stream_: the sink writes to it
  RawStream stream_;
};

/// The recorder of out_dir/raw.bin when the scenario asks for it (telemetry.raw_bin) and out_dir
/// is not empty; null otherwise.
std::unique_ptr<sim::FlightRecorder> raw_bin_recorder(const sim::Scenario& scenario, const std::string& out_dir);

}  // namespace quadnav::hil
