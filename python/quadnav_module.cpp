// _quadnav: the C++ side of `import quadnav` (python/quadnav/__init__.py is the user's API; docs/python.md).
// A thin layer over the library's entry points, as the command line is one: sim::fly_in_memory
// (simulate), replay::resolve_setup + run_estimate (estimate), replay::start_run + the runner's
// step (Filter), sim::sample_flight or sim::trajectory_points + estimation::full_observability_along
// (observability). Nothing here
// computes a filter, a score or a schema of its own.
//
// Arrays: a table goes out as (column names, 2-D float64 array) whose buffer is the std::vector
// the rows were written into, handed to numpy with a capsule that frees it (no copy); a table
// comes in as a 2-D float64 array read in place through its strides into io::table_from_values,
// the table read_csv would give, so the readers check it as they check a file (same messages).
// Errors: io::InputError becomes quadnav.InputError (a ValueError) with the CLI's message,
// io::InternalError quadnav.InternalError (a RuntimeError).

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "quadnav/estimation/log_setup.hpp"
#include "quadnav/estimation/observability.hpp"
#include "quadnav/io/config.hpp"
#include "quadnav/io/error.hpp"
#include "quadnav/io/table.hpp"
#include "quadnav/math/time.hpp"
#include "quadnav/records/metadata.hpp"
#include "quadnav/records/tables.hpp"
#include "quadnav/replay/estimate.hpp"
#include "quadnav/replay/setup.hpp"
#include "quadnav/replay/start.hpp"
#include "quadnav/sim/flight_log.hpp"
#include "quadnav/sim/flight_points.hpp"
#include "quadnav/sim/scenario.hpp"

namespace py = pybind11;
using namespace quadnav;

namespace {

// A row-major table whose buffer numpy takes over (the capsule deletes the vector with the array).
py::tuple table_out(std::vector<std::string> columns, std::vector<double>&& cells) {
  const auto width = static_cast<py::ssize_t>(columns.size());
  const py::ssize_t rows = width == 0 ? 0 : static_cast<py::ssize_t>(cells.size()) / width;
  auto* owned = new std::vector<double>(std::move(cells));
  py::capsule free_when_done(owned, [](void* p) { delete static_cast<std::vector<double>*>(p); });
  py::array_t<double> array({rows, width}, {width * static_cast<py::ssize_t>(sizeof(double)), static_cast<py::ssize_t>(sizeof(double))},
                            owned->data(), free_when_done);
  return py::make_tuple(py::cast(columns), array);
}

// A 1-D array over the vector's buffer (no copy).
py::array_t<double> vector_out(std::vector<double>&& values) {
  auto* owned = new std::vector<double>(std::move(values));
  py::capsule free_when_done(owned, [](void* p) { delete static_cast<std::vector<double>*>(p); });
  return py::array_t<double>(static_cast<py::ssize_t>(owned->size()), owned->data(), free_when_done);
}

// The rows of a run (one vector a row, replay::EstimateRun): gathered once into the array's buffer.
py::tuple rows_out(std::vector<std::string> columns, const std::vector<std::vector<double>>& rows) {
  std::vector<double> cells;
  cells.reserve(rows.size() * columns.size());
  for (const auto& r : rows) cells.insert(cells.end(), r.begin(), r.end());
  return table_out(std::move(columns), std::move(cells));
}

// A 2-D float64 array (any strides: read in place) as the table read_csv would give for `name`.
io::CsvTable table_in(const std::string& name, const std::vector<std::string>& columns, const py::array_t<double>& a) {
  if (a.ndim() != 2 || a.shape(1) != static_cast<py::ssize_t>(columns.size())) {
    throw io::InputError(name, 0, "", "the array must have one column per name (" + std::to_string(columns.size()) +
                                          "), has shape " + (a.ndim() == 2 ? std::to_string(a.shape(0)) + " x " + std::to_string(a.shape(1))
                                                                            : std::to_string(a.ndim()) + "-D"));
  }
  constexpr auto kDouble = static_cast<py::ssize_t>(sizeof(double));
  return io::table_from_values(name, columns, a.data(), static_cast<std::size_t>(a.shape(0)), a.strides(0) / kDouble,
                               a.strides(1) / kDouble);
}

py::list skipped_out(const std::vector<io::SkippedRow>& skipped) {
  py::list l;
  for (const auto& s : skipped) l.append(py::make_tuple(s.line, s.reason));
  return l;
}

// A log given as a file (path) or as a table (name, columns, array): the sensors.
records::SensorLog sensor_log(const std::optional<std::string>& path, const std::string& name,
                              const std::vector<std::string>& columns, const std::optional<py::array_t<double>>& a) {
  if (path) return records::read_sensor_log(*path);
  return records::parse_sensor_log(table_in(name, columns, *a));
}

std::optional<records::ReferenceLog> reference_log(const std::optional<std::string>& path, const std::string& name,
                                                   const std::vector<std::string>& columns,
                                                   const std::optional<py::array_t<double>>& a) {
  if (path) return records::read_reference_log(*path);
  if (a) return records::parse_reference_log(table_in(name, columns, *a));
  return std::nullopt;
}

// How a run is set up: what `quadnav estimate`'s options say (--filter, --profile, --config, --ir,
// --meta, --override-metadata), in the order the command applies them.
struct RunOptions {
  std::string filter{"full"};
  std::string profile;  // "" = the config's (robust by default)
  std::string config;   // "" = none
  std::string ir;       // "" = every IR sensor the log has
  std::optional<std::string> meta_yaml;  // the metadata's text, named meta_name
  std::string meta_name;
  std::optional<std::string> meta_path;  // a metadata file
  bool override_metadata{false};
};

// The log's metadata: given (its text or a file), else, for a log read from a file (`log_path`), the
// file's beside it (as the CLI: meta.yaml beside sensors.csv), if any.
std::optional<records::LogMetadata> metadata(const RunOptions& o, const std::optional<std::string>& log_path) {
  if (o.meta_yaml) return records::parse_metadata(*o.meta_yaml, o.meta_name);
  if (o.meta_path) return records::read_metadata(*o.meta_path);
  if (log_path) return records::find_metadata(*log_path);
  return std::nullopt;
}

struct ResolvedRun {
  replay::EstimateConfig config;
  replay::SetupReport setup;
};

ResolvedRun resolve(const RunOptions& o, const records::SensorLog& log, const std::optional<std::string>& sensors_path) {
  ResolvedRun r;
  // An unknown profile is reported before an unknown filter.
  if (!o.profile.empty()) (void)estimation::parse_profile(o.profile);
  if (o.filter != "ahrs" && o.filter != "full") throw io::InputError("", 0, "filter", "'" + o.filter + "': ahrs or full");
  r.config = replay::base_estimate_config(o.filter == "ahrs" ? replay::FilterKind::kAhrs : replay::FilterKind::kFull, o.profile,
                                          o.config);
  const replay::IrRequest ir = replay::ir_request(o.ir, "ir");
  const std::optional<records::LogMetadata> meta = metadata(o, sensors_path);
  r.setup = replay::resolve_setup(r.config, meta ? &*meta : nullptr, &log, ir, o.override_metadata);
  return r;
}

py::dict simulate(const std::optional<std::string>& scenario_path, const std::optional<std::string>& scenario_yaml,
                  const std::optional<std::uint64_t>& seed, const std::optional<double>& duration_s) {
  sim::Scenario s = scenario_path   ? sim::load_scenario(*scenario_path)
                    : scenario_yaml ? sim::load_scenario_string(*scenario_yaml, "<scenario text>")
                                    : sim::default_scenario();
  if (seed) s.seed = *seed;
  if (duration_s) s.duration_s = *duration_s;
  if (s.fly_on != sim::FlyOn::kTruth) {
    throw io::InputError(s.source, 0, "fly_on", "quadnav.simulate flies on the truth; `quadnav simulate` flies on the estimate");
  }
  try {
    sim::validate(s);  // again: seed and duration_s may have changed
  } catch (const std::invalid_argument& e) {
    throw io::InputError(s.source, 0, "", e.what());
  }
  std::vector<double> commands;
  sim::FlightLog log;
  {
    py::gil_scoped_release release;  // the flight is C++ alone
    log = sim::fly_in_memory(s, [&commands](const sim::CommandRecord& r) { sim::append_command_cells(r, commands); });
  }
  std::vector<double> sensors, truth;
  const std::vector<std::string> sensor_names = log.sensors.columns.names();
  sensors.reserve(log.sensors.rows.size() * sensor_names.size());
  for (const auto& r : log.sensors.rows) records::append_cells(r, log.sensors.columns, sensors);
  const records::ReferenceColumns truth_columns;  // truth.csv's, as `quadnav simulate` writes it
  const std::vector<std::string> truth_names = truth_columns.names();
  truth.reserve(log.truth.rows.size() * truth_names.size());
  for (const auto& r : log.truth.rows) records::append_cells(r, truth_columns, truth);
  py::dict d;
  d["name"] = s.name;
  d["source"] = s.source;
  d["seed"] = s.seed;
  d["sensors"] = table_out(sensor_names, std::move(sensors));
  d["truth"] = table_out(truth_names, std::move(truth));
  d["commands"] = table_out(sim::commands_csv_columns(), std::move(commands));
  d["metadata"] = records::format_metadata(log.metadata);
  py::dict summary;
  const sim::FlightSummary& f = log.summary;
  summary["duration_s"] = f.duration_s;
  summary["truth_rows"] = f.truth_rows;
  summary["sensor_rows"] = f.sensor_rows;
  summary["controller_ticks"] = f.controller_ticks;
  summary["saturated_ticks"] = f.saturated_ticks;
  summary["tracking_rms_m"] = f.tracking_rms_m;
  summary["tracking_max_m"] = f.tracking_max_m;
  summary["final_error_m"] = f.final_error_m;
  summary["final_yaw_error_rad"] = f.final_yaw_error_rad;
  d["summary"] = summary;
  return d;
}

py::dict estimate(const std::optional<std::string>& sensors_path, const std::string& sensors_name,
                  const std::vector<std::string>& sensors_columns, const std::optional<py::array_t<double>>& sensors,
                  const std::optional<std::string>& reference_path, const std::string& reference_name,
                  const std::vector<std::string>& reference_columns, const std::optional<py::array_t<double>>& reference,
                  const RunOptions& options) {
  const records::SensorLog log = sensor_log(sensors_path, sensors_name, sensors_columns, sensors);
  ResolvedRun run = resolve(options, log, sensors_path);
  const std::optional<records::ReferenceLog> ref = reference_log(reference_path, reference_name, reference_columns, reference);
  replay::EstimateRun result;
  {
    py::gil_scoped_release release;
    result = replay::run_estimate(log, run.config, ref ? &*ref : nullptr);
  }
  result.summary.setup = run.setup.json(run.config);
  // As `quadnav estimate`: the input files by absolute path (an array: the name it was given).
  result.summary.sensors_file =
      sensors_path ? std::filesystem::absolute(*sensors_path).lexically_normal().string() : sensors_name;
  if (ref) result.summary.reference_file = reference_path ? std::filesystem::absolute(*reference_path).lexically_normal().string() : reference_name;
  py::dict d;
  d["estimate"] = rows_out(result.schema.columns(), result.rows);
  if (ref) d["errors"] = rows_out(result.error_schema.columns(), result.error_rows);
  else d["errors"] = py::none();
  d["summary_json"] = result.summary.json().str();
  d["verdict"] = result.summary.verdict.line();
  d["overrides"] = run.setup.overrides;
  d["notes"] = run.setup.notes;
  d["skipped_sensors"] = skipped_out(log.skipped);
  d["skipped_reference"] = ref ? skipped_out(ref->skipped) : py::list();
  return d;
}

// A filter started on a log's init window as `quadnav estimate` starts it, then stepped by the caller.
class Filter {
 public:
  Filter(const std::optional<std::string>& sensors_path, const std::string& sensors_name,
         const std::vector<std::string>& sensors_columns, const std::optional<py::array_t<double>>& sensors,
         const RunOptions& options) {
    const records::SensorLog log = sensor_log(sensors_path, sensors_name, sensors_columns, sensors);
    const ResolvedRun run = resolve(options, log, sensors_path);
    started_ = replay::start_run(log, run.config);
    row_.emplace(started_->runner->schema());
  }

  std::size_t next_row() const { return started_->next_row; }
  std::vector<std::string> columns() const { return started_->runner->schema().columns(); }

  // One sample (NaN where a sensor did not sample); false when it is older than the filter.
  bool step(double t_s, const std::optional<py::array_t<double>>& gyro, const std::optional<py::array_t<double>>& acc,
            const std::optional<py::array_t<double>>& mag, const std::optional<py::array_t<double>>& ir) {
    if (!std::isfinite(t_s) || t_s < 0.0 || t_s > math::kMaxTime_s) {
      throw io::InputError("", 0, "t_s", "must be finite, >= 0 and <= " + std::to_string(math::kMaxTime_s) + " s");
    }
    records::SensorSample s;
    s.time_us = math::to_microseconds(t_s);
    s.gyro_rad_s = vector3("gyro", gyro, records::SensorValueLimits::kGyro_rad_s);
    s.acc_m_s2 = vector3("acc", acc, records::SensorValueLimits::kAcc_m_s2);
    s.mag = vector3("mag", mag, records::SensorValueLimits::kMag);
    if (ir) {
      if (ir->ndim() != 1 || ir->shape(0) != static_cast<py::ssize_t>(records::kIrCount)) {
        throw io::InputError("", 0, "ir", "must hold 6 ranges (X1, X2, Y1, Y2, Z1, Z2; NaN: no reading)");
      }
      for (std::size_t i = 0; i < records::kIrCount; ++i) {
        const double v = ir->at(static_cast<py::ssize_t>(i));
        if (std::isnan(v)) continue;
        if (!(std::abs(v) <= records::SensorValueLimits::kIr_m)) {
          throw io::InputError("", 0, "ir", "range " + std::to_string(v) + " beyond the limit +-" +
                                                std::to_string(records::SensorValueLimits::kIr_m) + " m");
        }
        s.ir_m[i] = v;
      }
    }
    return started_->runner->step(s, *row_);
  }

  py::array_t<double> row() const { return copy(row_->cells()); }
  py::array_t<double> state() const { return copy(started_->runner->state()); }
  py::array_t<double> covariance() const {
    const Eigen::MatrixXd P = started_->runner->covariance();  // column-major: numpy reads it transposed, P is symmetric
    py::array_t<double> a({P.rows(), P.cols()});
    for (Eigen::Index i = 0; i < P.rows(); ++i) {
      for (Eigen::Index j = 0; j < P.cols(); ++j) a.mutable_at(i, j) = P(i, j);
    }
    return a;
  }
  py::array_t<double> attitude() const {
    const Eigen::Quaterniond q = started_->runner->attitude();
    return copy(Eigen::Vector4d(q.w(), q.x(), q.y(), q.z()));
  }
  py::dict validity() const {
    const estimation::Validity v = started_->runner->validity();
    py::dict d;
    d["position"] = v.position;
    d["velocity"] = v.velocity;
    d["attitude"] = v.attitude;
    return d;
  }
  std::vector<std::string> states() const { return started_->runner->schema().states; }

 private:
  template <typename V>
  static py::array_t<double> copy(const V& v) {
    py::array_t<double> a(static_cast<py::ssize_t>(v.size()));
    for (py::ssize_t i = 0; i < a.shape(0); ++i) a.mutable_at(i) = v[static_cast<std::size_t>(i)];
    return a;
  }
  // A sensor's three values: all NaN (or none given) = it did not sample; else three finite values
  // within the reader's limit (records::SensorValueLimits).
  static std::optional<Eigen::Vector3d> vector3(const char* name, const std::optional<py::array_t<double>>& a, double limit) {
    if (!a) return std::nullopt;
    if (a->ndim() != 1 || a->shape(0) != 3) throw io::InputError("", 0, name, "must hold 3 values (x, y, z)");
    const Eigen::Vector3d v(a->at(0), a->at(1), a->at(2));
    if (v.array().isNaN().all()) return std::nullopt;
    for (int i = 0; i < 3; ++i) {
      if (!(std::abs(v(i)) <= limit)) {
        throw io::InputError("", 0, name, std::to_string(v(i)) + " is not a reading: NaN in some but not all axes, "
                                              "infinite or beyond the limit +-" + std::to_string(limit));
      }
    }
    return v;
  }

  std::unique_ptr<replay::StartedRun> started_;
  std::optional<records::EstimateRow> row_;
};

py::dict observability(const std::optional<std::string>& scenario_path, const std::optional<std::uint64_t>& seed,
                       const std::string& ir, double every_s, const std::optional<std::string>& trajectory_path,
                       const std::string& trajectory_name, const std::vector<std::string>& trajectory_columns,
                       const std::optional<py::array_t<double>>& trajectory, const RunOptions& options,
                       std::size_t every_n) {
  sim::Scenario s = scenario_path ? sim::load_scenario(*scenario_path) : sim::default_scenario();
  if (seed) s.seed = *seed;
  if (!(every_s >= io::limits::kMinSpacing_s && every_s <= io::limits::kMaxMagnitude)) {
    throw io::InputError("", 0, "every_s", "must be in [" + std::to_string(io::limits::kMinSpacing_s) + ", " +
                                                std::to_string(io::limits::kMaxMagnitude) + "]");
  }
  // As `quadnav observe`: the world of a logged trajectory's metadata, else what the scenario's logs would carry.
  const std::optional<records::ReferenceLog> truth =
      reference_log(trajectory_path, trajectory_name, trajectory_columns, trajectory);
  std::optional<records::LogMetadata> meta;
  if (truth) meta = metadata(options, trajectory_path);
  if (!meta) meta = sim::log_metadata(s);
  estimation::FullSetup setup;
  estimation::apply_metadata(*meta, setup);
  const std::string flight = truth ? "the log " + meta->file : "the flight '" + s.name + "'";
  const estimation::IrMask mask = replay::requested_ir(replay::ir_request(ir, "ir"), meta->ir_mask(), flight);
  std::vector<double> t, rank, condition;
  int states = 0;
  {
    py::gil_scoped_release release;
    std::vector<estimation::NavModel::StateVector> xs;
    std::vector<estimation::NavModel::InputVector> us;
    if (truth) {
      for (const sim::TimedLinearisation& p : sim::trajectory_points(*truth, every_n, setup.gravity_m_s2)) {
        t.push_back(p.t_s);
        xs.push_back(p.l.x);
        us.push_back(p.l.u);
      }
    } else {
      for (const sim::FlightPoint& p : sim::sample_flight(s, every_s)) {
        const sim::NavLinearisation l = sim::nav_linearisation(p);
        t.push_back(p.t_s);
        xs.push_back(l.x);
        us.push_back(l.u);
      }
    }
    for (const estimation::ObservabilityReport& r : estimation::full_observability_along(setup, xs, us, mask)) {
      rank.push_back(r.rank);
      condition.push_back(r.condition);
      states = r.states;
    }
  }
  py::dict d;
  d["ir"] = estimation::ir_mask_name(mask);
  d["states"] = states;
  d["every_n"] = truth ? every_n : 0;
  d["t_s"] = vector_out(std::move(t));
  d["rank"] = vector_out(std::move(rank));
  d["condition"] = vector_out(std::move(condition));
  return d;
}

}  // namespace

PYBIND11_MODULE(_quadnav, m) {
  m.doc() = "quadnav's C++ library (use the package `quadnav`, docs/python.md)";
  const py::object input_error = py::register_exception<io::InputError>(m, "InputError", PyExc_ValueError);
  py::register_exception<io::InternalError>(m, "InternalError", PyExc_RuntimeError);
  (void)input_error;
  m.attr("version") = records::quadnav_version();

  py::class_<RunOptions>(m, "RunOptions")
      .def(py::init<>())
      .def_readwrite("filter", &RunOptions::filter)
      .def_readwrite("profile", &RunOptions::profile)
      .def_readwrite("config", &RunOptions::config)
      .def_readwrite("ir", &RunOptions::ir)
      .def_readwrite("meta_yaml", &RunOptions::meta_yaml)
      .def_readwrite("meta_name", &RunOptions::meta_name)
      .def_readwrite("meta_path", &RunOptions::meta_path)
      .def_readwrite("override_metadata", &RunOptions::override_metadata);

  m.def("simulate", &simulate, py::arg("scenario_path"), py::arg("scenario_yaml"), py::arg("seed"), py::arg("duration_s"));
  m.def("estimate", &estimate, py::arg("sensors_path"), py::arg("sensors_name"), py::arg("sensors_columns"),
        py::arg("sensors"), py::arg("reference_path"), py::arg("reference_name"), py::arg("reference_columns"),
        py::arg("reference"), py::arg("options"));
  m.def("observability", &observability, py::arg("scenario_path"), py::arg("seed"), py::arg("ir"), py::arg("every_s"),
        py::arg("trajectory_path"), py::arg("trajectory_name"), py::arg("trajectory_columns"), py::arg("trajectory"),
        py::arg("options"), py::arg("every_n"));

  py::class_<Filter>(m, "Filter")
      .def(py::init<const std::optional<std::string>&, const std::string&, const std::vector<std::string>&,
                    const std::optional<py::array_t<double>>&, const RunOptions&>(),
           py::arg("sensors_path"), py::arg("sensors_name"), py::arg("sensors_columns"), py::arg("sensors"),
           py::arg("options"))
      .def("step", &Filter::step, py::arg("t_s"), py::arg("gyro"), py::arg("acc"), py::arg("mag"), py::arg("ir"))
      .def_property_readonly("next_row", &Filter::next_row)
      .def_property_readonly("columns", &Filter::columns)
      .def_property_readonly("states", &Filter::states)
      .def_property_readonly("row", &Filter::row)
      .def_property_readonly("state", &Filter::state)
      .def_property_readonly("covariance", &Filter::covariance)
      .def_property_readonly("attitude", &Filter::attitude)
      .def_property_readonly("validity", &Filter::validity);
}
