// The bad-input corpus (issue 14 items 5 and 7, docs/reliability.md "Input errors"): every kind of
// input quadnav was never meant to get, run through the real `quadnav` binary, with the exit code
// and a fragment of the message it must give. An input error is exit code 2 naming the file, the
// line and the key, and leaves nothing behind; faulty rows of a log are skipped, counted and named,
// and the run goes on (exit code 0). After every case no temporary (".part-") is left anywhere.
//
// One table, one test per row (BadInput/Corpus.<name>). A row's `prepare` writes its inputs into
// the case's directory, which starts as a copy of a short simulated flight (sensors.csv,
// truth.csv, meta.yaml, raw.bin, summary.json) and of its decoded raw.csv. In `args`, {dir} is
// that directory and {out} its output directory `{dir}/out`.

#include <cstdio>
#include <filesystem>
#include <functional>
#include <ostream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "cli_helpers.hpp"

namespace quadnav::testing {
namespace {

namespace fs = std::filesystem;

// ---------------------------------------------------------------------------------------------
// The flight every case starts from: 4 s, with the downlink stream, decoded once.

constexpr const char* kFlight = R"(name: bad-input-base
duration_s: 4.0
telemetry: {raw_bin: true}
trajectory:
  waypoints:
    - {t_s: 0.0, x_m: 2.0, y_m: 2.0, z_m: -1.0}
)";

const fs::path& base_dir() {
  static const fs::path dir = [] {
    const fs::path d = fresh_dir("bad_input_base");
    write_file(d / "flight.yaml", kFlight);
    const CliResult sim = run_quadnav("-q simulate " + (d / "flight.yaml").string() + " --out " + (d / "sim").string());
    EXPECT_EQ(sim.exit_code, 0) << sim.output;
    const CliResult dec = run_quadnav("-q decode " + (d / "sim" / "raw.bin").string() + " --out " + (d / "raw").string());
    EXPECT_EQ(dec.exit_code, 0) << dec.output;
    return d;
  }();
  return dir;
}

// ---------------------------------------------------------------------------------------------
// Editing the copied log.

std::vector<std::string> lines_of(const fs::path& p) {
  std::vector<std::string> out;
  std::istringstream in(read_file(p));
  for (std::string line; std::getline(in, line);) out.push_back(line);
  return out;
}

void write_lines(const fs::path& p, const std::vector<std::string>& lines) {
  std::string text;
  for (const auto& l : lines) text += l + "\n";
  write_file(p, text);
}

std::vector<std::string> cells_of(const std::string& line) {
  std::vector<std::string> c;
  std::string cell;
  std::istringstream in(line);
  while (std::getline(in, cell, ',')) c.push_back(cell);
  if (!line.empty() && line.back() == ',') c.emplace_back();
  return c;
}

std::string join(const std::vector<std::string>& cells) {
  std::string s;
  for (std::size_t i = 0; i < cells.size(); ++i) s += (i ? "," : "") + cells[i];
  return s;
}

std::size_t column_index(const std::vector<std::string>& header, const std::string& name) {
  for (std::size_t i = 0; i < header.size(); ++i) {
    if (header[i] == name) return i;
  }
  ADD_FAILURE() << "no column " << name;
  return 0;
}

// Sets `column` of CSV line `line` (1-based; line 1 is the header) to `value`.
void set_cell(const fs::path& csv, std::size_t line, const std::string& column, const std::string& value) {
  auto lines = lines_of(csv);
  ASSERT_LT(line - 1, lines.size());
  const std::size_t col = column_index(cells_of(lines[0]), column);
  auto cells = cells_of(lines[line - 1]);
  ASSERT_LT(col, cells.size()) << lines[line - 1];
  ASSERT_FALSE(cells[col].empty()) << "line " << line << " has no " << column << " sample";
  cells[col] = value;
  lines[line - 1] = join(cells);
  write_lines(csv, lines);
}

// Sets `column` to `value` on every line of [first, last] that has a sample in it.
void set_samples(const fs::path& csv, std::size_t first, std::size_t last, const std::string& column,
                 const std::string& value) {
  auto lines = lines_of(csv);
  const std::size_t col = column_index(cells_of(lines[0]), column);
  for (std::size_t i = first - 1; i < last && i < lines.size(); ++i) {
    auto cells = cells_of(lines[i]);
    if (col < cells.size() && !cells[col].empty()) cells[col] = value;
    lines[i] = join(cells);
  }
  write_lines(csv, lines);
}

// Adds `dt_s` to t_s of every line from `from_line` on.
void shift_time(const fs::path& csv, std::size_t from_line, double dt_s) {
  auto lines = lines_of(csv);
  for (std::size_t i = from_line - 1; i < lines.size(); ++i) {
    auto cells = cells_of(lines[i]);
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.6f", std::stod(cells[0]) + dt_s);
    cells[0] = buf;
    lines[i] = join(cells);
  }
  write_lines(csv, lines);
}

// A long enough log line that has a gyro sample (the first lines are all IMU rows).
constexpr std::size_t kGyroLine = 50;

// ---------------------------------------------------------------------------------------------
// The table.

struct Case {
  const char* name;
  std::function<void(const fs::path& dir)> prepare;  // writes the case's inputs into dir
  std::string args;                                   // {dir}, {out} replaced
  int exit_code;
  std::vector<std::string> fragments;  // each must appear in the output (stdout + stderr)
  // Extra checks on the case's directory after the run (beyond the common ones).
  std::function<void(const fs::path& dir, const CliResult& r)> check{};
};

void nothing(const fs::path&) {}

std::function<void(const fs::path&)> file(const std::string& name, const std::string& text) {
  return [name, text](const fs::path& dir) { write_file(dir / name, text); };
}

const std::string kEstimate = "estimate {dir}/sim/sensors.csv --out {out}";
const std::string kWithConfig = "estimate {dir}/sim/sensors.csv --config {dir}/cfg.yaml --out {out}";
// A config key that contradicts the log's meta.yaml is an error of its own without this.
const std::string kOverridingConfig =
    "estimate {dir}/sim/sensors.csv --config {dir}/cfg.yaml --override-metadata --out {out}";
const std::string kEstimateRef = "estimate {dir}/sim/sensors.csv --reference {dir}/sim/truth.csv --out {out}";
const std::string kOneWaypoint = "trajectory:\n  waypoints:\n    - {t_s: 0.0, x_m: 2.0, y_m: 2.0, z_m: -1.0}\n";
const std::string kCalibrate = "calibrate {dir}/raw/raw.csv --calib {dir}/calib.yaml --out {out}";
const std::string kNoSegment = "static_segment: {mode: none}\n";  // the 4 s flight never rests

// estimate.csv must exist and the summary must say how many input rows were skipped.
void estimated(const fs::path& dir, const CliResult& r, int skipped) {
  EXPECT_TRUE(fs::exists(dir / "out" / "estimate.csv")) << r.output;
  EXPECT_NE(read_file(dir / "out" / "summary.json").find("\"skipped_input_rows\": " + std::to_string(skipped)),
            std::string::npos);
}

std::vector<Case> cases() {
  return {
      // --- sensors.csv: faulty rows are skipped, counted, named; the run goes on ---------------
      {"GyroCell1e308IsARejectedRowNotAnInternalError",  // was: exit 1 "internal error ... non-finite"
       [](const fs::path& d) { set_cell(d / "sim/sensors.csv", kGyroLine, "gyro_x_rad_s", "1e308"); }, kEstimate, 0,
       {"skipped", "sensors.csv:50: column 'gyro_x_rad_s': 1e+308 beyond the limit +-1000"},
       [](const fs::path& d, const CliResult& r) { estimated(d, r, 1); }},
      {"AccCellBeyondItsLimitIsARejectedRow",
       [](const fs::path& d) { set_cell(d / "sim/sensors.csv", kGyroLine, "acc_z_m_s2", "-2e4"); }, kEstimate, 0,
       {"sensors.csv:50: column 'acc_z_m_s2': -20000 beyond the limit +-10000"},
       [](const fs::path& d, const CliResult& r) { estimated(d, r, 1); }},
      {"AbsurdTimeIsSkippedNotWrapped",  // fuzz finding 1
       [](const fs::path& d) { set_cell(d / "sim/sensors.csv", 300, "t_s", "1e300"); }, kEstimate, 0,
       {"sensors.csv:300: t_s too large"}, [](const fs::path& d, const CliResult& r) { estimated(d, r, 1); }},
      {"TimeGoingBackIsSkipped", [](const fs::path& d) { set_cell(d / "sim/sensors.csv", 300, "t_s", "0.5"); },
       kEstimate, 0, {"sensors.csv:300: t_s not increasing"},
       [](const fs::path& d, const CliResult& r) { estimated(d, r, 1); }},
      {"NegativeTimeIsSkipped", [](const fs::path& d) { set_cell(d / "sim/sensors.csv", 2, "t_s", "-1"); }, kEstimate,
       0, {"sensors.csv:2: t_s negative"}, [](const fs::path& d, const CliResult& r) { estimated(d, r, 1); }},
      {"ForwardTimeJumpEndsDeadReckoningAndIsReported",
       [](const fs::path& d) { shift_time(d / "sim/sensors.csv", 300, 100.0); }, kEstimate, 0, {"verdict: degraded"},
       [](const fs::path& d, const CliResult& r) {
         estimated(d, r, 0);
         // Not integrated across (the robust profile): re-initialised from the measurements after it.
         EXPECT_NE(read_file(d / "out" / "summary.json").find("\"dead_reckoning_ends\": 1,"), std::string::npos);
       }},
      {"TextInACellIsSkipped", [](const fs::path& d) { set_cell(d / "sim/sensors.csv", 60, "gyro_y_rad_s", "fast"); },
       kEstimate, 0, {"sensors.csv:60: column 'gyro_y_rad_s': not a number: 'fast'"}},
      {"NanInACellIsSkipped", [](const fs::path& d) { set_cell(d / "sim/sensors.csv", 60, "gyro_y_rad_s", "nan"); },
       kEstimate, 0, {"sensors.csv:60: column 'gyro_y_rad_s': non-finite value 'nan'"}},
      {"ReferenceRowBeyondItsLimitIsSkipped",
       [](const fs::path& d) { set_cell(d / "sim/truth.csv", 20, "x_m", "1e308"); }, kEstimateRef, 0,
       {"truth.csv:20: column 'x_m': 1e+308 beyond the limit +-1e+06"}},
      {"NoUsableRowIsAnInputError",
       [](const fs::path& d) {
         // The header and the first three rows with a gyro sample, each gyro beyond its limit.
         const auto lines = lines_of(d / "sim/sensors.csv");
         std::vector<std::string> kept{lines[0]};
         const std::size_t gyro = column_index(cells_of(lines[0]), "gyro_x_rad_s");
         for (std::size_t i = 1; i < lines.size() && kept.size() < 4; ++i) {
           auto cells = cells_of(lines[i]);
           if (cells[gyro].empty()) continue;
           cells[gyro] = "5000";
           kept.push_back(join(cells));
         }
         write_lines(d / "sim/sensors.csv", kept);
       },
       kEstimate, 2, {"sensors.csv:2: no usable sensor row (3 rows skipped: column 'gyro_x_rad_s': 5000 beyond"}},
      // --- files that are not what they claim -----------------------------------------------------
      {"DevZeroAsSensorsStopsAtOnce", nothing, "estimate /dev/zero --out {out}", 2,
       {"/dev/zero:1: binary data (a NUL byte at byte 0): not a CSV file"}},
      {"DirectoryAsSensors", nothing, "estimate {dir}/sim --out {out}", 2, {"sim: is a directory, not a file"}},
      {"MissingSensors", nothing, "estimate {dir}/none.csv --out {out}", 2, {"none.csv: cannot open the file"}},
      {"EndlessCsvLine", file("long.csv", "t_s,gyro_x_rad_s,gyro_y_rad_s,gyro_z_rad_s\n0," + std::string(70000, '1') + ",0,0\n"),
       "estimate {dir}/long.csv --out {out}", 2, {"long.csv:2: line longer than 64 KiB, the limit for a CSV file"}},
      {"DirectoryAsConfig", nothing, "estimate {dir}/sim/sensors.csv --config {dir}/sim --out {out}", 2,
       {"sim: is a directory, not a file"}},
      {"DirectoryAsCalib", nothing, "calibrate {dir}/raw/raw.csv --calib {dir}/raw --out {out}", 2,
       {"raw: is a directory, not a file"}},
      {"DirectoryAsScenario", nothing, "simulate {dir}/sim --out {out}", 2, {"sim: is a directory, not a file"}},
      {"DirectoryAsRawBin", nothing, "decode {dir}/sim --out {out}", 2, {"sim: is a directory, not a file"}},
      {"YamlLargerThanItsLimit", file("big.yaml", "name: \"" + std::string(1100 * 1024, 'x') + "\"\n"),
       "simulate {dir}/big.yaml --out {out}", 2, {"big.yaml: larger than 1 MiB, the limit for a YAML file"}},
      // --- YAML: one document, each key once, aliases bounded ---------------------------------------
      {"DuplicateKey", file("cfg.yaml", "room:\n  x_room_m: 4\n  x_room_m: 6\n"),
       kWithConfig, 2,
       {"cfg.yaml:3: 'room.x_room_m': duplicate key (first given at line 2)"}},
      {"DuplicateTopLevelKeyInScenario", file("s.yaml", "duration_s: 2\nduration_s: 3\n" + kOneWaypoint),
       "simulate {dir}/s.yaml --out {out}", 2, {"s.yaml:2: 'duration_s': duplicate key (first given at line 1)"}},
      {"SecondYamlDocument", file("cfg.yaml", "room:\n  x_room_m: 4\n---\nroom:\n  x_room_m: 6\n"),
       kWithConfig, 2,
       {"cfg.yaml:4: a second YAML document (after '---')"}},
      {"AliasesExpandingPastTheNodeLimit",
       file("s.yaml",
            "a: &a [1, 1, 1, 1, 1, 1, 1, 1, 1, 1]\nb: &b [*a, *a, *a, *a, *a, *a, *a, *a, *a, *a]\n"
            "c: &c [*b, *b, *b, *b, *b, *b, *b, *b, *b, *b]\nd: &d [*c, *c, *c, *c, *c, *c, *c, *c, *c, *c]\n"
            "e: &e [*d, *d, *d, *d, *d, *d, *d, *d, *d, *d]\nf: &f [*e, *e, *e, *e, *e, *e, *e, *e, *e, *e]\n"),
       "simulate {dir}/s.yaml --out {out}", 2, {"YAML nodes (anchors and aliases expanding?)"}},
      {"YamlSyntaxError", file("s.yaml", "duration_s: [2\n"), "simulate {dir}/s.yaml --out {out}", 2,
       {"s.yaml:", "YAML syntax error"}},
      {"UnknownKey", file("cfg.yaml", "full:\n  ir_var: 0.01\n"),
       kWithConfig, 2, {"cfg.yaml:2: 'full.ir_var': unknown key"}},
      {"NanInYaml", file("cfg.yaml", "full:\n  ir_var_m2: .nan\n"),
       kWithConfig, 2,
       {"cfg.yaml:2: 'full.ir_var_m2': must be finite, got '.nan'"}},
      {"WrongTypeInYaml", file("s.yaml", "duration_s: long\n" + kOneWaypoint), "simulate {dir}/s.yaml --out {out}", 2,
       {"s.yaml:1: 'duration_s': expected a number, got 'long'"}},
      // --- finite but absurd values stop at the edge -------------------------------------------------
      {"Variance1e308InEstimateConfig", file("cfg.yaml", "full:\n  acc_noise_var: [1e308, 1e308, 1e308]\n"),
       kWithConfig, 2,
       {"cfg.yaml:2: 'full.acc_noise_var[0]': value 1e308 outside [0, 1e+06]"}},
      {"MeasurementVariance1e308InEstimateConfig", file("cfg.yaml", "ahrs:\n  mag_var: [1e-5, 1e-5, 1e308]\n"),
       "estimate {dir}/sim/sensors.csv --filter ahrs --config {dir}/cfg.yaml --out {out}", 2,
       {"cfg.yaml:2: 'ahrs.mag_var[2]': value 1e308 outside (0, 1e+06]"}},
      {"Room1e308InEstimateConfig", file("cfg.yaml", "room:\n  x_room_m: 1e308\n"),
       kOverridingConfig, 2,
       {"cfg.yaml:2: 'room.x_room_m': value 1e308 outside [0.01, 10000]"}},
      {"Room1e308InScenario", file("s.yaml", "duration_s: 2\nroom: {x_room_m: 1e308}\n" + kOneWaypoint),
       "simulate {dir}/s.yaml --out {out}", 2, {"s.yaml:2: 'room.x_room_m': value 1e308 outside [0.01, 10000]"}},
      {"AbsurdNumberWithoutItsOwnRange", file("s.yaml", "duration_s: 1e308\n" + kOneWaypoint),
       "simulate {dir}/s.yaml --out {out}", 2, {"s.yaml:1: 'duration_s': value 1e308 outside (0, 1e+09]"}},
      {"Rate1eMinus300HzInScenario", file("s.yaml", "duration_s: 2\nsensors: {gyro: {rate_hz: 1e-300}}\n" + kOneWaypoint),
       "simulate {dir}/s.yaml --out {out}", 2, {"s.yaml:2: 'sensors.gyro.rate_hz': value 1e-300 outside [0.001, 1e+06]"}},
      {"Rate1eMinus300HzInCalibration", file("calib.yaml", kNoSegment + "ir:\n  gp2y0a02yk: {update_rate_hz: 1e-300}\n"),
       kCalibrate, 2, {"calib.yaml:3: 'ir.gp2y0a02yk.update_rate_hz': value 1e-300 outside [0.001, 1e+06]"}},
      {"Scale1e308InCalibration", file("calib.yaml", kNoSegment + "gyro:\n  scale_rad_s_per_count: [1e308, 1e308, 1e308]\n"),
       kCalibrate, 2, {"calib.yaml:3: 'gyro.scale_rad_s_per_count[0]': value 1e308 outside [-1, 1]"}},
      {"CalibrateAtTheLargestScalesWritesOnlyFiniteValues",
       file("calib.yaml", kNoSegment + "gyro:\n  scale_rad_s_per_count: [1, -1, 1]\naccelerometer:\n"
                                       "  scale_m_s2_per_count: [10, 10, -10]\n"),
       kCalibrate, 0, {"calibrated"},
       [](const fs::path& d, const CliResult& r) {
         const std::string csv = read_file(d / "out" / "sensors.csv");
         ASSERT_GT(csv.size(), 1000u) << r.output;
         EXPECT_EQ(csv.find("inf"), std::string::npos);
         EXPECT_EQ(csv.find("nan"), std::string::npos);
         EXPECT_EQ(read_file(d / "out" / "meta.yaml").find("inf"), std::string::npos);
         // ... and what it wrote, estimate reads.
         const CliResult e = run_quadnav("estimate " + (d / "out" / "sensors.csv").string() +
                                         " --filter ahrs --out " + (d / "est").string());
         EXPECT_EQ(e.exit_code, 0) << e.output;
         EXPECT_EQ(e.output.find("beyond the limit"), std::string::npos) << e.output;
       }},
      {"Rate1eMinus300HzInLogMetadata",
       [](const fs::path& d) {
         auto lines = lines_of(d / "sim/meta.yaml");
         for (auto& l : lines) {
           if (l.rfind("  X1:", 0) == 0) {
             const auto at = l.find("rate_hz: ");
             ASSERT_NE(at, std::string::npos) << l;
             l = l.substr(0, at) + "rate_hz: 1e-300" + l.substr(l.find(',', at));
           }
         }
         write_lines(d / "sim/meta.yaml", lines);
       },
       kEstimate, 2, {"meta.yaml:", "'ir.X1.rate_hz': value 1e-300 outside [0.001, 1e+06]"}},
      {"ObservabilitySpacing1eMinus300InSweep",
       file("sweep.yaml", "runs: 1\nir_sets: [X1-Y1-Z1]\nobservability_every_s: 1e-300\n"),
       "sweep {dir}/sweep.yaml --no-plot --out {out}", 2,
       {"sweep.yaml:3: 'observability_every_s': value 1e-300 outside [0.001, 1e+09]"}},
      // --- combinations the filters' argument checks once named without a place (exit 2, no line) ----
      {"VehicleThatCannotHover", file("s.yaml", "duration_s: 1\nvehicle: {mass_kg: 1e6}\n" + kOneWaypoint),
       "simulate {dir}/s.yaml --out {out}", 2,
       {"s.yaml: the vehicle with its controller, as flown: controller: 4 b Omega_max^2 must exceed m g"}},
      {"VerticalFieldGivesNoHeading", file("cfg.yaml", "magnetometer:\n  reference_ned: [0, 0, 1]\n"),
       kOverridingConfig, 2,
       {"cfg.yaml:2: 'magnetometer.reference_ned': has no horizontal component"}},
      {"InclinationOf90DegGivesNoHeading", file("cfg.yaml", "magnetometer:\n  inclination_deg: 90\n"),
       kOverridingConfig, 2,
       {"cfg.yaml:2: 'magnetometer.inclination_deg': value 90 outside [-89.9, 89.9]"}},
      {"InclinationOf90DegInALoopFlownOnTheEstimate",
       file("s.yaml", "duration_s: 2\nsensors: {magnetometer: {inclination_deg: 90}}\n" + kOneWaypoint),
       "simulate {dir}/s.yaml --fly-on estimate --out {out}", 2,
       {"s.yaml: '--fly-on': sensors.magnetometer.inclination_deg: 90 deg leaves no horizontal field"}},
      {"AhrsNormCheckWithoutANorm", file("cfg.yaml", "ahrs:\n  mag_disturbance:\n    norm_tolerance: 0.1\n"),
       "estimate {dir}/sim/sensors.csv --filter ahrs --config {dir}/cfg.yaml --out {out}", 2,
       {"cfg.yaml:3: 'ahrs.mag_disturbance.norm_tolerance': needs the undisturbed field's norm"}},
      {"ZeroAccelerometerOverTheInitWindow",
       [](const fs::path& d) {
         for (const char* c : {"acc_x_m_s2", "acc_y_m_s2", "acc_z_m_s2"}) set_samples(d / "sim/sensors.csv", 2, 40, c, "0");
       },
       kEstimate, 2, {"sensors.csv:2: 'acc_x_m_s2': the accelerometer reads zero over the init window"}},
      // --- command-line values: the range form of every option ---------------------------------------
      {"DecodeRate1eMinus300Hz", nothing, "decode {dir}/sim/raw.bin --rate-hz 1e-300 --out {out}", 2,
       {"--rate-hz: Value 1e-300 not in range 1"}},
      {"DecodeRateZeroHz", nothing, "decode {dir}/sim/raw.bin --rate-hz 0 --out {out}", 2,
       {"--rate-hz: Value 0 not in range 1"},
       [](const fs::path&, const CliResult& r) { EXPECT_LT(r.output.size(), 300u) << r.output; }},  // not 309 digits
      {"DecodeAtTheLowestRateWritesValidTimes", nothing, "decode {dir}/sim/raw.bin --rate-hz 1 --out {out}", 0, {},
       [](const fs::path& d, const CliResult& r) {
         const std::string raw = read_file(d / "out" / "raw.csv");
         ASSERT_GT(raw.size(), 100u) << r.output;
         EXPECT_EQ(raw.find('&'), std::string::npos);
         EXPECT_EQ(raw.find("\n-"), std::string::npos);
         // 404 packs of the 4-s flight, one a second: the last at 403 s (at 1e-300 Hz: "-&.775808").
         EXPECT_NE(read_file(d / "out" / "errors.json").find("\"last_t_s\": 403.000000"), std::string::npos);
       }},
      {"ObserveSpacing1eMinus300", nothing, "observe --every 1e-300", 2, {"--every: Value 1e-300 not in range 0.001"}},
      // --- outputs: never over another command's --------------------------------------------------------
      {"EstimateIntoASimulateDirectoryRefuses", nothing, "estimate {dir}/sim/sensors.csv --out {dir}/sim", 2,
       {"sim/summary.json: '--out': written by `quadnav simulate`; `quadnav estimate` would overwrite it"},
       [](const fs::path& d, const CliResult&) {
         EXPECT_EQ(read_file(d / "sim" / "summary.json"), read_file(base_dir() / "sim" / "summary.json"));
         EXPECT_FALSE(fs::exists(d / "sim" / "estimate.csv"));
       }},
      {"SimulateIntoAnEstimateDirectoryRefuses",
       [](const fs::path& d) {
         const CliResult e = run_quadnav("-q estimate " + (d / "sim" / "sensors.csv").string() + " --out " +
                                         (d / "est").string());
         ASSERT_EQ(e.exit_code, 0) << e.output;
         write_file(d / "s.yaml", "duration_s: 1\n" + kOneWaypoint);
       },
       "simulate {dir}/s.yaml --out {dir}/est", 2, {"est/summary.json: '--out': written by `quadnav estimate`"},
       [](const fs::path& d, const CliResult&) { EXPECT_FALSE(fs::exists(d / "est" / "truth.csv")); }},
      {"EstimateMayRerunIntoItsOwnDirectory",
       [](const fs::path& d) {
         const CliResult e = run_quadnav("-q estimate " + (d / "sim" / "sensors.csv").string() + " --out " +
                                         (d / "out").string());
         ASSERT_EQ(e.exit_code, 0) << e.output;
       },
       kEstimate, 0, {}, [](const fs::path& d, const CliResult& r) { estimated(d, r, 0); }},
  };
}

std::string expand(std::string s, const fs::path& dir) {
  for (const auto& [key, value] : {std::pair<std::string, std::string>{"{out}", (dir / "out").string()},
                                   std::pair<std::string, std::string>{"{dir}", dir.string()}}) {
    for (std::size_t at = s.find(key); at != std::string::npos; at = s.find(key, at + value.size())) {
      s.replace(at, key.size(), value);
    }
  }
  return s;
}

bool has_temporary(const fs::path& dir) {
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (e.path().filename().string().find(".part") != std::string::npos) return true;
  }
  return false;
}

// The case's name in gtest's and ctest's listings (instead of the struct's bytes).
void PrintTo(const Case& c, std::ostream* os) { *os << c.name; }

class Corpus : public ::testing::TestWithParam<Case> {};

TEST_P(Corpus, ExitCodeMessageAndNothingHalfWritten) {
  const Case& c = GetParam();
  const fs::path dir = fresh_dir(std::string("bad_") + c.name);
  fs::copy(base_dir() / "sim", dir / "sim");
  fs::copy(base_dir() / "raw", dir / "raw");
  c.prepare(dir);
  if (::testing::Test::HasFatalFailure()) return;
  const CliResult r = run_quadnav(expand(c.args, dir));
  EXPECT_EQ(r.exit_code, c.exit_code) << r.output;
  for (const auto& f : c.fragments) EXPECT_NE(r.output.find(f), std::string::npos) << "'" << f << "' not in:\n" << r.output;
  if (c.exit_code == 2) {
    // An input error is named as one and writes nothing.
    EXPECT_EQ(r.output.find("internal error"), std::string::npos) << r.output;
    EXPECT_FALSE(fs::exists(dir / "out")) << r.output;
  }
  EXPECT_FALSE(has_temporary(dir)) << r.output;
  if (c.check) c.check(dir, r);
}

INSTANTIATE_TEST_SUITE_P(BadInput, Corpus, ::testing::ValuesIn(cases()),
                         [](const ::testing::TestParamInfo<Case>& param_info) { return std::string(param_info.param.name); });

}  // namespace
}  // namespace quadnav::testing
