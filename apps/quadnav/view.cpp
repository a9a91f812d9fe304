// quadnav view DIR [--out FILE.html] [--reference REF.csv] [--sensors SENSORS.csv] [--meta META.yaml]
//                  [--frame-rate HZ]
// One self-contained HTML page that replays a run directory in 3-D (docs/view.md): the room of the
// log's metadata, the truth and estimate tracks, the vehicle drawn by the estimate with a ghost of
// the truth, the position sigma ellipsoid, the IR rays, and the error plots with their +-3 sigma.
// Everything the page needs is inlined: the run's data as JSON, the viewer's script, and three.js
// (pinned in view/package-lock.json, installed from the npm registry into the build tree's web/
// directory; found in QUADNAV_WEB_DIR at run time if set, else installed beside the program in
// PREFIX/share/quadnav/web, else in the build tree: data_files.hpp). The page opens without any network.
//
// The data is computed here, through the records' own readers and math's room geometry (where an
// IR ranger's axis meets the room); the page's script only draws it. Long logs are thinned to
// frames (--frame-rate, at most kMaxFrames), which the page states.

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <optional>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Geometry>
#include <fmt/core.h>

#include "commands.hpp"
#include "data_files.hpp"
#include "quadnav/io/csv.hpp"
#include "quadnav/io/error.hpp"
#include "quadnav/io/output.hpp"
#include "quadnav/math/room.hpp"
#include "quadnav/math/rotation.hpp"
#include "quadnav/math/time.hpp"
#include "quadnav/records/metadata.hpp"
#include "quadnav/records/reference.hpp"
#include "quadnav/records/sensors_csv.hpp"
#include "quadnav/vehicle/params.hpp"

namespace quadnav::app {
namespace {

namespace fs = std::filesystem;

constexpr double kDefaultFrameRateHz = 25.0;
// A 60-s run at 25 Hz has 1500 frames (0.41 MB of data); a longer log gets fewer frames per second
// instead of a bigger page: 6000 frames are 1.7 MB, with three.js 2.4 MB in all (docs/view.md).
constexpr std::size_t kMaxFrames = 6000;
// Truth rows further apart than this give no pose between them (a gap in a reference).
constexpr std::uint64_t kMaxPoseGapUs = 100'000;
// An IR reading is drawn while it is the ranger's latest, up to this many of its sample periods.
constexpr double kIrHoldPeriods = 1.5;
constexpr double kDefaultIrRateHz = 70.0;  // App. A-2, for a log without metadata

// ---------------------------------------------------------------------------------------------
// JSON text for the page: numbers rounded to what a drawing needs, NaN as null.

std::string json_number(double v, int decimals) {
  if (!std::isfinite(v)) return "null";
  std::string s = fmt::format("{:.{}f}", v, decimals);
  if (s.find('.') != std::string::npos) {
    while (s.back() == '0') s.pop_back();
    if (s.back() == '.') s.pop_back();
  }
  if (s == "-0") s = "0";
  return s;
}

std::string json_array(const std::vector<double>& values, int decimals) {
  std::string s = "[";
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (i > 0) s += ',';
    s += json_number(values[i], decimals);
  }
  return s + "]";
}

// A string inside a <script> element: "<" escaped, so that no value can end the element.
std::string json_string(const std::string& text) {
  std::string s;
  for (const char c : io::json_escape(text)) {
    if (c == '<') {
      s += "\\u003c";
    } else {
      s += c;
    }
  }
  return s;
}

std::string json_strings(const std::vector<std::string>& values) {
  std::string s = "[";
  for (std::size_t i = 0; i < values.size(); ++i) s += (i > 0 ? "," : "") + json_string(values[i]);
  return s + "]";
}

std::string html_escape(const std::string& text) {
  std::string s;
  for (const char c : text) {
    switch (c) {
      case '<': s += "&lt;"; break;
      case '>': s += "&gt;"; break;
      case '&': s += "&amp;"; break;
      case '"': s += "&quot;"; break;
      default: s += c;
    }
  }
  return s;
}

// Seconds of an integer microsecond time, exactly (the test finds the estimate row by it).
std::string exact_seconds(std::uint64_t time_us) {
  return fmt::format("{}.{:06d}", time_us / 1'000'000, time_us % 1'000'000);
}

// ---------------------------------------------------------------------------------------------
// What the directory holds, found by the rules of `quadnav report` (docs/report.md).

struct Inputs {
  std::string dir;
  std::string estimate;   // "" if none
  std::string reference;  // truth.csv or reference.csv, "" if none
  std::string reference_how;
  std::string sensors;    // "" if none
  std::optional<records::LogMetadata> meta;
};

std::string existing(const fs::path& p) { return fs::is_regular_file(p) ? p.string() : std::string(); }

// DIR/name, else DIR/../name (the demo's layout: out/default/{truth,sensors}.csv beside full/).
std::string near(const fs::path& dir, const std::string& name, std::string* how) {
  if (std::string p = existing(dir / name); !p.empty()) {
    if (how != nullptr) *how = "in DIR";
    return p;
  }
  fs::path self = fs::absolute(dir).lexically_normal();
  if (!self.has_filename()) self = self.parent_path();  // "out/full/" names out/full, not out/full/.
  std::string p = existing(self.parent_path() / name);
  if (!p.empty() && how != nullptr) *how = "in DIR/..";
  return p;
}

template <class Options>
Inputs find_inputs(const Options& opt) {
  Inputs in;
  in.dir = opt.dir;
  const fs::path dir(opt.dir);
  if (!fs::is_directory(dir)) throw io::InputError(opt.dir, 0, "dir", "not a directory");
  const std::string summary = (dir / "summary.json").string();
  in.estimate = existing(dir / "estimate.csv");
  const auto from_summary = [&](const char* key) -> std::string {
    const std::optional<std::string> p = in.estimate.empty() ? std::nullopt : path_in_summary(summary, key);
    return p ? existing(*p) : std::string();
  };

  if (!opt.reference.empty()) {
    if (!fs::is_regular_file(opt.reference)) throw io::InputError(opt.reference, 0, "--reference", "file not found");
    in.reference = opt.reference;
    in.reference_how = "--reference";
  } else if (in.estimate.empty()) {
    in.reference = existing(dir / "truth.csv");
    in.reference_how = "in DIR";
  } else if (std::string p = from_summary("reference"); !p.empty()) {
    in.reference = p;
    in.reference_how = "the estimate's summary.json";
  } else {
    for (const char* name : {"truth.csv", "reference.csv"}) {
      in.reference = near(dir, name, &in.reference_how);
      if (!in.reference.empty()) break;
    }
  }
  if (in.estimate.empty() && in.reference.empty()) {
    throw io::InputError(opt.dir, 0, "dir", "nothing to view: no estimate.csv or truth.csv (a directory of `quadnav "
                                             "simulate` or `quadnav estimate`)");
  }

  if (!opt.sensors.empty()) {
    if (!fs::is_regular_file(opt.sensors)) throw io::InputError(opt.sensors, 0, "--sensors", "file not found");
    in.sensors = opt.sensors;
  } else if (std::string p = from_summary("sensors"); !p.empty()) {
    in.sensors = p;
  } else {
    in.sensors = in.estimate.empty() ? existing(dir / "sensors.csv") : near(dir, "sensors.csv", nullptr);
  }

  if (!opt.meta.empty()) {
    in.meta = records::read_metadata(opt.meta);
  } else if (fs::exists(dir / "meta.yaml")) {
    in.meta = records::read_metadata((dir / "meta.yaml").string());
  } else if (!in.sensors.empty()) {
    in.meta = records::find_metadata(in.sensors);
  }
  if (!in.meta && !in.reference.empty()) in.meta = records::find_metadata(in.reference);
  return in;
}

// ---------------------------------------------------------------------------------------------
// The data of the frames.

struct Pose {
  std::optional<Eigen::Vector3d> p;  // NED room frame [m]
  Eigen::Quaterniond q;              // of R_ned_body
};

// A reference log's pose at increasing times: position linear and attitude by slerp between the
// rows around the time (a row without an attitude is no pose).
class PoseCursor {
 public:
  explicit PoseCursor(const records::ReferenceLog& log) {
    for (const records::ReferenceRow& r : log.rows) {
      if (r.q_ned_body) rows_.push_back(&r);
    }
  }
  bool empty() const { return rows_.empty(); }

  std::optional<Pose> at(std::uint64_t time_us) {
    if (rows_.empty() || time_us < rows_.front()->time_us || time_us > rows_.back()->time_us) return std::nullopt;
    while (next_ + 1 < rows_.size() && rows_[next_ + 1]->time_us <= time_us) ++next_;
    const records::ReferenceRow& a = *rows_[next_];
    if (a.time_us == time_us) return Pose{a.position_ned_m, a.q_ned_body->normalized()};
    const records::ReferenceRow& b = *rows_[next_ + 1];
    if (b.time_us - a.time_us > kMaxPoseGapUs) return std::nullopt;
    const double f = static_cast<double>(time_us - a.time_us) / static_cast<double>(b.time_us - a.time_us);
    Pose pose{std::nullopt, a.q_ned_body->normalized().slerp(f, b.q_ned_body->normalized())};
    if (a.position_ned_m && b.position_ned_m) pose.p = (1.0 - f) * *a.position_ned_m + f * *b.position_ned_m;
    return pose;
  }

 private:
  std::vector<const records::ReferenceRow*> rows_;
  std::size_t next_{0};
};

// Flat per-frame arrays (components after one another, NaN = none).
struct Series {
  std::vector<double> values;
  void push(const Eigen::Vector3d& v) { values.insert(values.end(), {v.x(), v.y(), v.z()}); }
  void push(const Eigen::Quaterniond& q) { values.insert(values.end(), {q.w(), q.x(), q.y(), q.z()}); }
  void push_none(std::size_t n) { values.insert(values.end(), n, std::nan("")); }
  void push(const std::optional<Eigen::Vector3d>& v) {
    if (v) {
      push(*v);
    } else {
      push_none(3);
    }
  }
};

struct IrTrack {
  std::size_t sensor{0};
  Eigen::Vector3d offset_body_m;
  double hold_us{0};
  std::vector<double> range_m;  // the latest reading, per frame
  std::vector<double> wall_m;   // distance along the axis to the room's surface, per frame
};

// The columns of an estimate.csv beyond the pose (sigma, validity), by the reader's row lines.
class EstimateExtras {
 public:
  explicit EstimateExtras(const std::string& path) : table_(io::read_csv(path)) {}
  bool has(const std::string& column) const { return table_.column(column).has_value(); }
  /// The cells of `columns` on the file's line `line` (NaN where the column or the row is absent).
  Eigen::Vector3d at(std::size_t line, const std::array<const char*, 3>& columns) {
    while (next_ < table_.row_lines.size() && table_.row_lines[next_] < line) ++next_;
    Eigen::Vector3d v = Eigen::Vector3d::Constant(std::nan(""));
    if (next_ >= table_.row_lines.size() || table_.row_lines[next_] != line) return v;
    for (int i = 0; i < 3; ++i) {
      if (const auto c = table_.column(columns[static_cast<std::size_t>(i)])) v(i) = table_.rows[next_][*c];
    }
    return v;
  }

 private:
  io::CsvTable table_;
  std::size_t next_{0};
};

constexpr std::array<const char*, 3> kSigmaPosition = {"sigma_x_m", "sigma_y_m", "sigma_z_m"};
constexpr std::array<const char*, 3> kSigmaAttitude = {"sigma_phi_rad", "sigma_theta_rad", "sigma_psi_rad"};
// position_valid, attitude_valid and a column that never exists (a Vector3d carries them).
constexpr std::array<const char*, 3> kValidity = {"position_valid", "attitude_valid", ""};

struct ViewData {
  std::string title;
  std::string json;
  std::size_t frames{0};
  std::size_t source_rows{0};
  double frame_dt_s{0};
};

double rate_of(const records::LogMetadata* meta, std::size_t s) {
  if (meta != nullptr && meta->ir[s]) return meta->ir[s]->rate_hz;
  return kDefaultIrRateHz;
}

ViewData build_view_data(const Inputs& in, double frame_rate_hz) {
  std::vector<std::string> notes;
  const std::optional<records::ReferenceLog> est =
      in.estimate.empty() ? std::nullopt : std::optional(records::read_reference_log(in.estimate));
  const std::optional<records::ReferenceLog> ref =
      in.reference.empty() ? std::nullopt : std::optional(records::read_reference_log(in.reference));
  const std::optional<records::SensorLog> sensors =
      in.sensors.empty() ? std::nullopt : std::optional(records::read_sensor_log(in.sensors));
  const records::LogMetadata* meta = in.meta ? &*in.meta : nullptr;

  // The frames: rows of the estimate (else of the truth), about 1/frame_rate apart.
  const records::ReferenceLog& base = est ? *est : *ref;
  std::vector<const records::ReferenceRow*> rows;
  for (const records::ReferenceRow& r : base.rows) {
    if (r.q_ned_body && (est || r.position_ned_m)) rows.push_back(&r);
  }
  if (rows.empty()) {
    throw io::InputError(base.file, 0, est ? "phi_rad" : "x_m",
                         est ? "no row with an attitude (phi_rad, theta_rad, psi_rad)" : "no row with a position and an attitude");
  }
  const double duration_s = math::to_seconds(rows.back()->time_us - rows.front()->time_us);
  const double dt_s = std::max(1.0 / frame_rate_hz, duration_s / static_cast<double>(kMaxFrames - 1));
  const std::uint64_t dt_us = math::to_microseconds(dt_s);
  std::vector<const records::ReferenceRow*> frames;
  for (const records::ReferenceRow* r : rows) {
    if (frames.empty() || r->time_us >= frames.back()->time_us + dt_us) frames.push_back(r);
  }
  if (frames.back() != rows.back() && frames.size() < kMaxFrames) frames.push_back(rows.back());

  const bool est_has_position = est && std::any_of(rows.begin(), rows.end(), [](const records::ReferenceRow* r) {
                                  return r->position_ned_m.has_value();
                                });
  std::optional<EstimateExtras> extras;
  if (est) extras.emplace(in.estimate);
  std::optional<PoseCursor> truth;
  if (est && ref) truth.emplace(*ref);
  const math::Room room = meta != nullptr && meta->room ? *meta->room : math::Room{};
  const Eigen::Vector3d room_centre(room.x_room_m / 2, room.y_room_m / 2, -room.z_room_m / 2);

  // IR rangers: those of the metadata, else the sensors.csv's columns.
  std::vector<IrTrack> ir;
  if (sensors) {
    for (std::size_t s = 0; s < records::kIrCount; ++s) {
      const bool on = meta != nullptr ? meta->ir[s].has_value() : sensors->columns.ir[s];
      if (!on || !sensors->columns.ir[s]) continue;
      IrTrack t;
      t.sensor = s;
      t.offset_body_m = meta != nullptr && meta->ir[s] ? meta->ir[s]->offset_body_m
                                                       : math::ir_default_offset_body_m(static_cast<math::IrSensor>(s));
      t.hold_us = kIrHoldPeriods / rate_of(meta, s) * math::kMicrosecondsPerSecond;
      ir.push_back(t);
    }
  }
  std::array<std::optional<std::pair<std::uint64_t, double>>, records::kIrCount> last_ir{};
  std::size_t next_sample = 0;

  Series vehicle_p, vehicle_q, ghost_p, ghost_q, sigma_p, sigma_att_deg, err_p, err_att_deg, valid;
  std::vector<std::string> times;
  bool any_ghost = false, any_error_p = false, any_error_att = false, any_sigma_p = false, any_valid = false;
  bool vehicle_at_truth = false, vehicle_at_centre = false;
  for (const records::ReferenceRow* row : frames) {
    times.push_back(exact_seconds(row->time_us));
    const Eigen::Quaterniond q = row->q_ned_body->normalized();
    std::optional<Pose> ghost = truth ? truth->at(row->time_us) : std::nullopt;
    // The drawn vehicle: the estimate; an attitude-only estimate at the truth's position.
    Eigen::Vector3d p = room_centre;
    if (row->position_ned_m) {
      p = *row->position_ned_m;
    } else if (ghost && ghost->p) {
      p = *ghost->p;
      vehicle_at_truth = true;
    } else {
      vehicle_at_centre = true;
    }
    vehicle_p.push(p);
    vehicle_q.push(q);
    if (ghost) {
      any_ghost = true;
      ghost_p.push(ghost->p);
      ghost_q.push(ghost->q);
    } else {
      ghost_p.push_none(3);
      ghost_q.push_none(4);
    }
    if (extras) {
      const Eigen::Vector3d sp = extras->at(row->line, kSigmaPosition);
      any_sigma_p = any_sigma_p || sp.allFinite();
      sigma_p.push(sp);
      sigma_att_deg.push(Eigen::Vector3d(extras->at(row->line, kSigmaAttitude) * (180.0 / std::numbers::pi)));
      const Eigen::Vector3d v = extras->at(row->line, kValidity);
      any_valid = any_valid || std::isfinite(v(0)) || std::isfinite(v(1));
      valid.values.insert(valid.values.end(), {v(0), v(1)});
    }
    if (est) {
      if (ghost && ghost->p && row->position_ned_m) {
        err_p.push(Eigen::Vector3d(*row->position_ned_m - *ghost->p));
        any_error_p = true;
      } else {
        err_p.push_none(3);
      }
      if (ghost && row->euler_rad) {
        const Eigen::Vector3d e_true = math::euler_from_quat(ghost->q);
        Eigen::Vector3d e;
        for (int i = 0; i < 3; ++i) e(i) = math::rad_to_deg(math::wrap_pi((*row->euler_rad)(i) - e_true(i)));
        err_att_deg.push(e);
        any_error_att = true;
      } else {
        err_att_deg.push_none(3);
      }
    }
    // The rangers' latest readings, and where each axis meets the room from the drawn pose.
    if (sensors) {
      while (next_sample < sensors->rows.size() && sensors->rows[next_sample].time_us <= row->time_us) {
        const records::SensorSample& sample = sensors->rows[next_sample++];
        for (std::size_t s = 0; s < records::kIrCount; ++s) {
          if (sample.ir_m[s]) last_ir[s] = std::pair(sample.time_us, *sample.ir_m[s]);
        }
      }
      const Eigen::Matrix3d R = q.toRotationMatrix();
      for (IrTrack& t : ir) {
        const auto& last = last_ir[t.sensor];
        const bool fresh = last && static_cast<double>(row->time_us - last->first) <= t.hold_us;
        t.range_m.push_back(fresh ? last->second : std::nan(""));
        const auto sensor = static_cast<math::IrSensor>(t.sensor);
        const Eigen::Vector3d origin = math::ir_origin_ned(p, R, t.offset_body_m);
        const Eigen::Vector3d axis = R * math::ir_axis_body<double>(sensor);
        t.wall_m.push_back(math::contains(room, origin) ? math::first_hit(room, origin, axis).distance_m : std::nan(""));
      }
    }
  }

  // Notes the page states (what is drawn, and what is not there).
  const std::size_t n = frames.size();
  notes.push_back(fmt::format(
      "The replay and the plots show {} frames, one {} row about every {:.3g} s ({} rows in the log{}); the rows "
      "between frames are not drawn.",
      n, est ? "estimate" : "truth", dt_s, base.rows.size(),
      dt_s > 1.0 / frame_rate_hz + 1e-9 ? fmt::format("; a long log: at most {} frames", kMaxFrames) : ""));
  if (est && !est_has_position) {
    notes.push_back(vehicle_at_truth ? "The estimate holds attitude only (AHRS): the vehicle is drawn at the truth's position."
                                     : "The estimate holds attitude only (AHRS) and there is no truth: the vehicle is drawn at the room's centre.");
  }
  if (any_sigma_p) {
    notes.push_back("The sigma ellipsoid is axis-aligned in the room frame, its semi-axes k sigma_x, k sigma_y, k sigma_z: "
                    "estimate.csv holds the standard deviations of the position, not the covariance's off-diagonal terms.");
  }
  if (est && !ref) notes.push_back("No truth or reference found: no ghost of the truth and no error plots.");
  if (any_error_att) {
    notes.push_back("Attitude error: the estimate's Euler angles (3-2-1) minus the truth's, wrapped to +-180 deg; the truth "
                    "is interpolated to each estimate row's time (position linearly, attitude by slerp).");
  }
  if (!ir.empty()) {
    notes.push_back(fmt::format(
        "IR rays: from each ranger's mounting point on the drawn vehicle along its axis, as long as its latest reading "
        "(held for {} sample periods); the grey dot is where that axis meets the room. A ranger without a reading "
        "(out of range) is drawn dashed to the wall.",
        kIrHoldPeriods));
  } else {
    notes.push_back(in.sensors.empty() ? "No sensors.csv found: no IR rays." : "The log has no IR ranger: no IR rays.");
  }
  if (vehicle_at_centre) notes.push_back("Rows without a position are drawn at the room's centre.");
  std::string room_from;
  if (meta != nullptr && meta->room) {
    room_from = "the log's metadata " + meta->file;
  } else {
    room_from = meta != nullptr ? "the log's metadata " + meta->file + " has no room: the App. A-2 default"
                                : "no log metadata found: the App. A-2 default";
    notes.push_back("No room in the log's metadata: the 4 x 4 x 4 m room of App. A-2 and App. C's IR mountings are assumed.");
  }

  const std::string title = meta != nullptr && !meta->source.description.empty() ? meta->source.description : in.dir;
  std::string j = "{\"format\":1";
  j += ",\"title\":" + json_string(title);
  j += ",\"dir\":" + json_string(in.dir);
  j += ",\"files\":{\"estimate\":" + (in.estimate.empty() ? "null" : json_string(in.estimate));
  j += ",\"truth\":" + (in.reference.empty() ? "null" : json_string(in.reference + " (" + in.reference_how + ")"));
  j += ",\"sensors\":" + (in.sensors.empty() ? "null" : json_string(in.sensors));
  j += ",\"meta\":" + (meta != nullptr ? json_string(meta->file) : "null") + "}";
  j += fmt::format(",\"room\":{{\"x\":{},\"y\":{},\"z\":{},\"from\":{}}}", json_number(room.x_room_m, 4),
                   json_number(room.y_room_m, 4), json_number(room.z_room_m, 4), json_string(room_from));
  j += ",\"arm_length_m\":" + json_number(vehicle::VehicleParams{}.arm_length_m, 4);
  j += ",\"vehicle\":" + json_string(est ? (est_has_position ? "estimate" : "estimate (attitude only)") : "truth");
  std::string t_list;
  for (const std::string& t : times) t_list += (t_list.empty() ? "" : ",") + t;
  j += fmt::format(",\"frame_dt_s\":{},\"n\":{},\"t\":[{}]", json_number(dt_s, 6), n, t_list);
  j += ",\"p\":" + json_array(vehicle_p.values, 4) + ",\"q\":" + json_array(vehicle_q.values, 5);
  j += ",\"ghost\":" + (any_ghost ? "{\"p\":" + json_array(ghost_p.values, 4) + ",\"q\":" + json_array(ghost_q.values, 5) + "}"
                                  : std::string("null"));
  j += ",\"sigma_p\":" + (any_sigma_p ? json_array(sigma_p.values, 5) : std::string("null"));
  j += ",\"errors\":";
  if (any_error_p || any_error_att) {
    j += "{\"p\":" + (any_error_p ? json_array(err_p.values, 5) : std::string("null"));
    j += ",\"att_deg\":" + (any_error_att ? json_array(err_att_deg.values, 4) : std::string("null"));
    j += ",\"sigma_att_deg\":" + (any_error_att ? json_array(sigma_att_deg.values, 4) : std::string("null")) + "}";
  } else {
    j += "null";
  }
  j += ",\"valid\":" + (any_valid ? json_array(valid.values, 0) : std::string("null"));
  j += ",\"ir\":[";
  for (std::size_t k = 0; k < ir.size(); ++k) {
    const IrTrack& t = ir[k];
    const auto sensor = static_cast<math::IrSensor>(t.sensor);
    const Eigen::Vector3d axis = math::ir_axis_body<double>(sensor);
    j += fmt::format("{}{{\"name\":{},\"axis\":[{},{},{}],\"offset\":[{},{},{}],\"range\":{},\"wall\":{}}}", k > 0 ? "," : "",
                     json_string(std::string(math::ir_sensor_name(sensor))), axis.x(), axis.y(), axis.z(),
                     json_number(t.offset_body_m.x(), 4), json_number(t.offset_body_m.y(), 4),
                     json_number(t.offset_body_m.z(), 4), json_array(t.range_m, 3), json_array(t.wall_m, 3));
  }
  j += "],\"notes\":" + json_strings(notes) + "}";
  return ViewData{title, j, n, base.rows.size(), dt_s};
}

// ---------------------------------------------------------------------------------------------
// The page: the template with the data, the viewer's script and three.js inlined.

std::string read_whole(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::ostringstream s;
  s << f.rdbuf();
  return s.str();
}

// Text put inside a <script> element must not end it (nor open an HTML comment in it).
void demand_script_safe(const std::string& text, const fs::path& from) {
  std::string lower(text.size(), '\0');
  std::transform(text.begin(), text.end(), lower.begin(), [](char c) { return static_cast<char>(std::tolower(c)); });
  QUADNAV_DEMAND(lower.find("</script") == std::string::npos && lower.find("<!--") == std::string::npos,
                 from.string() + " cannot be inlined in a <script> element");
}

void replace_once(std::string& page, std::string_view marker, const std::string& text, const fs::path& from) {
  const std::size_t at = page.find(marker);
  QUADNAV_DEMAND(at != std::string::npos && page.find(marker, at + 1) == std::string::npos,
                 fmt::format("{}: the marker {} must appear exactly once", from.string(), marker));
  page.replace(at, marker.size(), text);
}

struct WebAssets {
  fs::path dir;
  std::string page, viewer, three;
};

WebAssets read_assets() {
  const DataDir web = find_web_dir({"viewer.html", "viewer.js"});
  WebAssets a;
  a.dir = web.demand("the viewer's files viewer.html and viewer.js");
  const fs::path three = a.dir / "three.module.min.js";
  if (!fs::is_regular_file(three)) {
    throw io::InputError(three.string(), 0, web.from_env ? "QUADNAV_WEB_DIR" : "three.js",
                         "not installed: run scripts/setup (npm) and rebuild (and install again), which installs "
                         "three.js from the npm registry into the build tree");
  }
  a.page = read_whole(a.dir / "viewer.html");
  a.viewer = read_whole(a.dir / "viewer.js");
  a.three = read_whole(three);
  demand_script_safe(a.viewer, a.dir / "viewer.js");
  demand_script_safe(a.three, three);
  return a;
}

std::string render_page(const WebAssets& assets, const ViewData& data) {
  std::string page = assets.page;
  const fs::path from = assets.dir / "viewer.html";
  replace_once(page, "@QUADNAV_VIEW_TITLE@", html_escape(data.title), from);
  replace_once(page, "@QUADNAV_VIEW_DATA@", data.json, from);
  replace_once(page, "@QUADNAV_VIEW_THREE@", assets.three, from);
  replace_once(page, "@QUADNAV_VIEW_SCRIPT@", assets.viewer, from);
  return page;
}

}  // namespace

void add_view(CLI::App& app, const GlobalOptions& global, Command& run) {
  struct Options {
    std::string dir, out, reference, sensors, meta;
    double frame_rate_hz{kDefaultFrameRateHz};
  };
  auto opt = std::make_shared<Options>();
  CLI::App* sub = app.add_subcommand(
      "view", "One self-contained HTML page replaying a simulate or estimate directory in 3-D, with its error plots");
  sub->add_option("dir", opt->dir, "Run directory (of `simulate` or `estimate`)")->required();
  sub->add_option("--out", opt->out, "The HTML file (default: DIR/view.html)");
  sub->add_option("--reference", opt->reference,
                  "truth.csv or reference.csv drawn as the ghost and compared with (default: the estimate's "
                  "summary.json, DIR/truth.csv, DIR/reference.csv, DIR/../truth.csv)");
  sub->add_option("--sensors", opt->sensors,
                  "sensors.csv of the IR rays (default: the estimate's summary.json, DIR/sensors.csv, DIR/../sensors.csv)");
  sub->add_option("--meta", opt->meta, "The log's metadata (default: DIR/meta.yaml, or beside the sensors or the truth)");
  sub->add_option("--frame-rate", opt->frame_rate_hz,
                  fmt::format("Frames per second of log time (default {}; a log longer than {} frames gets fewer)",
                              kDefaultFrameRateHz, kMaxFrames))
      ->check(CLI::Range(0.1, 1000.0));
  sub->callback([opt, &global, &run] {
    run = [opt, &global] {
      const Inputs in = find_inputs(*opt);
      const WebAssets assets = read_assets();
      const ViewData data = build_view_data(in, opt->frame_rate_hz);
      const std::string out = opt->out.empty() ? (fs::path(opt->dir) / "view.html").string() : opt->out;
      if (const fs::path parent = fs::path(out).parent_path(); !parent.empty()) make_output_dir(parent.string());
      const std::string page = render_page(assets, data);
      io::AtomicFile file(out);
      file.write(page);
      file.commit();
      if (!global.quiet) {
        fmt::print("view: {} ({} frames of {} rows, one every {:.3g} s; {:.0f} kB)\n", out, data.frames, data.source_rows,
                   data.frame_dt_s, static_cast<double>(page.size()) / 1024.0);
      }
      return 0;
    };
  });
}

}  // namespace quadnav::app
