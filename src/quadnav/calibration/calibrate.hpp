#pragma once
// Raw downlink counts -> SI sensors.csv rows (thesis 9-1, App. C).
//
//   gyro, accelerometer  zero offsets from a static segment (detected or given), App. C scales
//   magnetometer         minus the App. C throttle polynomial, then normalised (9-1-3)
//   IR                   max over n, median over m, (9-1), range gate, fusion of the two
//                        downward sensors, optional lever arm (9-1-4, App. C)
//
// A faulty sample (out of its table 8-2 format, not an integer, absent, or on a rail of its
// format = clipped) is rejected and counted; a triad (gyro, accelerometer, magnetometer) needs
// all three axes. The run goes on. Deterministic: the same log and config give the same rows.
//
// Entry points for `quadnav calibrate RAW.csv --calib CALIB.yaml --out DIR`:
//   read_raw_csv / raw_log_from_records -> calibrate -> write_sensors_csv + write_calibration_summary
// or calibrate_files() for all of it.

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "quadnav/calibration/calibration_config.hpp"
#include "quadnav/calibration/ir_signal.hpp"
#include "quadnav/io/csv.hpp"
#include "quadnav/io/output.hpp"
#include "quadnav/records/metadata.hpp"
#include "quadnav/records/sensors_csv.hpp"
#include "quadnav/telemetry/address_map.hpp"
#include "quadnav/telemetry/pack_assembler.hpp"

namespace quadnav::calibration {

inline constexpr std::size_t kAddressCount = telemetry::kAddressCount;

// ---------------------------------------------------------------------------------------------
// Input: one row per downlink pack.

struct RawSample {
  std::int64_t time_us{0};
  std::array<double, kAddressCount> value{};  // counts as received; NaN = absent
  std::size_t line{0};                        // 1-based raw.csv line (0 for decoded records)
};

struct RawLog {
  std::string source;                          // file name, for messages
  std::vector<RawSample> samples;
  std::vector<io::SkippedRow> unreadable_rows; // raw.csv rows the CSV reader could not trust
  std::vector<std::string> missing_columns;    // address names raw.csv did not have (all absent)
  std::vector<std::string> ignored_columns;    // columns that are no address name
};

/// From decoded packs (telemetry::decode_file / StreamDecoder).
RawLog raw_log_from_records(const std::vector<telemetry::PackRecord>& records, std::string source = "");
/// From a raw.csv table as telemetry::write_raw_csv writes it (t_s, then address names). Throws
/// io::InputError if there is no t_s column.
RawLog raw_log_from_table(const io::CsvTable& table);
/// io::read_csv + raw_log_from_table.
RawLog read_raw_csv(const std::string& path);

enum class SampleFault { kNone, kAbsent, kOutOfFormat, kClipped };
/// The fault of one value of `address` (table 8-2 formats; a rail value is clipped; for the
/// 16-bit unsigned RC channels no value is clipped).
SampleFault classify_sample(std::uint8_t address, double value);

// ---------------------------------------------------------------------------------------------
// Output: sensors.csv rows are records::SensorSample (the magnetometer normalised, unit "norm").

// ---------------------------------------------------------------------------------------------
// Static segment (9-1-1, 9-1-2: "measured at a stationary measurement").

struct StaticSegment {
  std::int64_t start_us{0};
  std::int64_t end_us{0};
  bool detected{false};  // found by detect_static_segment (else given as a range)
  std::size_t gyro_samples{0};
  std::size_t acc_samples{0};
  std::array<double, 3> gyro_mean_counts{};
  std::array<double, 3> gyro_std_counts{};
  std::array<double, 3> acc_mean_counts{};
  std::array<double, 3> acc_std_counts{};
};

/// The first run of windows of cfg.min_duration_s (samples with valid gyro triads, and valid
/// accelerometer triads when cfg.acc_std_max_counts is finite, no gap above max_gap_s) in which
/// every gyro axis's standard deviation is <= cfg.gyro_std_max_counts (and the accelerometer's
/// <= cfg.acc_std_max_counts); the union of consecutive such windows, at most cfg.max_duration_s.
std::optional<StaticSegment> detect_static_segment(const RawLog& log, const StaticSegmentConfig& cfg,
                                                   double max_gap_s = 0.1);
/// Statistics of the valid samples in [start_us, end_us]. Throws io::InputError (key
/// static_segment.t_start_s) if fewer than two gyro triads lie in it.
StaticSegment measure_static_segment(const RawLog& log, std::int64_t start_us, std::int64_t end_us);

/// Gyro zero = mean counts; accelerometer zero = mean - f_static / scale, f_static the specific
/// force at rest (8-1) at the configured roll and pitch. Returns `config` with both replaced.
CalibrationConfig apply_static_segment(const CalibrationConfig& config, const StaticSegment& segment);

// ---------------------------------------------------------------------------------------------
// Counters.

struct AddressCounters {
  std::uint64_t present{0};
  std::uint64_t accepted{0};
  std::uint64_t out_of_format{0};
  std::uint64_t clipped{0};
  friend bool operator==(const AddressCounters&, const AddressCounters&) = default;
};

struct TriadCounters {
  std::uint64_t ok{0};
  std::uint64_t rejected{0};  // some axis present but not all three valid
  friend bool operator==(const TriadCounters&, const TriadCounters&) = default;
};

struct IrChannelCounters {
  std::uint64_t pushed{0};        // valid counts entering the preprocessing
  std::uint64_t warmup{0};        // pushed while the windows were filling
  std::uint64_t out_of_range{0};  // preprocessed distance outside the type's range
  std::uint64_t ok{0};
  std::uint64_t gap_resets{0};
  friend bool operator==(const IrChannelCounters&, const IrChannelCounters&) = default;
};

struct CalibrationCounters {
  std::uint64_t rows_in{0};
  std::uint64_t rows_out{0};
  std::uint64_t rows_empty{0};               // no valid value: not written
  std::uint64_t rows_time_not_increasing{0}; // rejected whole
  std::uint64_t rows_time_negative{0};       // rejected whole (a log's time starts at 0)
  std::uint64_t rows_unreadable{0};          // raw.csv rows the CSV reader skipped
  std::array<AddressCounters, kAddressCount> address{};
  TriadCounters gyro;
  TriadCounters accelerometer;
  TriadCounters magnetometer;
  std::uint64_t mag_no_throttle{0};  // triad valid, but no recent throttle reading
  std::uint64_t mag_zero_norm{0};
  std::array<IrChannelCounters, kIrChannelCount> ir{};
  std::uint64_t fused_near{0};  // downward pair: GP2Y0A02YK used
  std::uint64_t fused_far{0};   // downward pair: GP2Y0A700K0F used
  friend bool operator==(const CalibrationCounters&, const CalibrationCounters&) = default;

  /// Samples rejected as faulty (out of format or clipped), all addresses.
  std::uint64_t faulty_samples() const;
};

// ---------------------------------------------------------------------------------------------
// Streaming calibration with known zeros.

class StreamCalibrator {
 public:
  /// Uses config.gyro.zero_counts and config.accelerometer.zero_counts as they are (see
  /// apply_static_segment). Throws std::invalid_argument if validate(config) fails.
  explicit StreamCalibrator(const CalibrationConfig& config);

  /// One pack -> one sample at the pack's time (groups empty where nothing valid). nullopt if the
  /// time is negative or does not increase (the pack is rejected and counted).
  std::optional<records::SensorSample> push(const RawSample& sample);

  const CalibrationCounters& counters() const { return counters_; }
  const CalibrationConfig& config() const { return config_; }

 private:
  double ir_channel(int k, const RawSample& s, SampleFault fault);
  CalibrationConfig config_;
  CalibrationCounters counters_;
  std::vector<IrPreprocessor> ir_;
  std::array<std::optional<std::int64_t>, kIrChannelCount> ir_last_us_{};
  std::optional<double> throttle_;
  std::int64_t throttle_us_{0};
  std::optional<std::int64_t> last_time_us_;
  int near_channel_{5};  // downward pair: the shorter-range type
  int far_channel_{4};
};

// ---------------------------------------------------------------------------------------------
// Batch.

struct CalibrationResult {
  std::string source;
  std::vector<records::SensorSample> rows;  // samples with at least one value
  records::SensorColumns columns;          // sensors.csv's groups
  std::optional<StaticSegment> segment;    // none in static_segment.mode none
  CalibrationConfig applied;               // the config with the zeros used
  CalibrationCounters counters;
};

/// Static segment (per config.static_segment.mode), zeros, then StreamCalibrator over the log.
/// Throws io::InputError if mode auto finds no static segment or a range holds too few samples.
CalibrationResult calibrate(const RawLog& log, const CalibrationConfig& config);

/// The metadata of the calibrated log (docs/log-format.md): source (the raw file and the
/// calibration file), the magnetometer (normalised), the gyro and accelerometer at the downlink
/// rate with their App. C full scale, and the IR channels with their types and ranges (Z2 absent
/// when ir.downward_pair: it is fused into Z1). The room and the field are not known here.
records::LogMetadata calibration_metadata(const CalibrationResult& result, const std::string& raw_file,
                                          const std::string& calib_file);

/// sensors.csv (atomic: temporary name, renamed when complete); its metadata is written by
/// calibrate_files (meta.yaml beside it).
void write_sensors_csv(const std::string& path, const CalibrationResult& result);
/// The segment, zeros and every counter.
io::JsonObject calibration_summary_json(const CalibrationResult& result);
void write_calibration_summary(const std::string& path, const CalibrationResult& result);

/// DIR/sensors.csv, DIR/meta.yaml (calibration_metadata) and DIR/calibration.json, each atomically.
void write_calibration_outputs(const std::string& dir, const CalibrationResult& result, const std::string& raw_file,
                               const std::string& calib_file);

/// read_raw_csv, load the calibration file (defaults when calib_yaml is empty), calibrate, and
/// write DIR/sensors.csv, DIR/meta.yaml and DIR/calibration.json (DIR must exist). Throws
/// io::InputError.
CalibrationResult calibrate_files(const std::string& raw_csv, const std::string& calib_yaml,
                                  const std::string& out_dir);

/// Samples with start_us <= time_us <= end_us.
std::vector<records::SensorSample> rows_between(const std::vector<records::SensorSample>& rows, std::int64_t start_us,
                                                std::int64_t end_us);

}  // namespace quadnav::calibration
