// libFuzzer target: arbitrary bytes -> ulog::parse (from memory, no disk) -> ulog::import_px4 ->
// the metadata's YAML read back. ulog::FormatError (an io::InputError) is the expected answer to
// bad bytes and io::InputError to a log the import cannot use; anything else (another exception,
// a crash, a sanitizer report, a broken invariant) is a finding:
//  - the index: every data message lies inside the file and holds its layout's logged size; every
//    field of a layout lies inside it, no padding field is a field; sizes fit a message; data
//    counts add up; narrow (wrapping) timestamps never go back once unrolled; truncations lie in
//    the file, in order; each field of each topic's first and last message reads;
//  - the import: sensor and reference rows strictly rising in time from 0, every value finite
//    and within records::SensorValueLimits / kMaxReferenceValue, unit quaternions, the counts of
//    every stream adding up to its messages (one outcome each), the columns matching the rows, and the
//    metadata it writes reading back (records::parse_metadata) with the same source and units.

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <string>

#include "fuzz_check.hpp"
#include "quadnav/io/error.hpp"
#include "quadnav/records/metadata.hpp"
#include "quadnav/ulog/px4_import.hpp"
#include "quadnav/ulog/reader.hpp"

namespace {

using namespace quadnav;

void check_log(const ulog::Log& log) {
  const std::uint64_t size = log.bytes.size();
  std::uint64_t data = 0;
  for (const ulog::Subscription& s : log.subscriptions) {
    const ulog::Layout& l = s.layout;
    QUADNAV_FUZZ_CHECK(l.logged_size <= l.size && l.size <= 65535u);
    for (const ulog::Field& f : l.fields) {
      QUADNAV_FUZZ_CHECK(f.count >= 1 && f.offset + f.count * ulog::base_size(f.type) <= l.size);
      QUADNAV_FUZZ_CHECK(!f.name.starts_with("_padding") && f.name.find("._padding") == std::string::npos);
    }
    QUADNAV_FUZZ_CHECK(s.time_us.size() == s.data_offset.size());
    data += s.size();
    const ulog::Field* ts = l.find("timestamp");
    QUADNAV_FUZZ_CHECK(ts != nullptr);
    for (std::size_t i = 0; i < s.size(); ++i) {
      QUADNAV_FUZZ_CHECK(s.data_offset[i] + l.logged_size <= size);
      if (i > 0 && ts->type != ulog::BaseType::kUint64) QUADNAV_FUZZ_CHECK(s.time_us[i] >= s.time_us[i - 1]);
    }
    for (const std::size_t i : {std::size_t{0}, s.size() - 1}) {
      if (i >= s.size()) continue;
      const auto d = log.data(s, i);
      for (const ulog::Field& f : l.fields) {
        if (f.offset + f.count * ulog::base_size(f.type) > l.logged_size) continue;  // in the unlogged padding's place
        for (std::uint32_t k = 0; k < f.count; ++k) (void)ulog::read_number(d, f, k);
        if (f.type == ulog::BaseType::kChar) QUADNAV_FUZZ_CHECK(ulog::read_text(d, f).size() <= f.count);
      }
    }
  }
  QUADNAV_FUZZ_CHECK(data == log.data_messages);
  QUADNAV_FUZZ_CHECK(log.data_messages <= log.messages);
  std::uint64_t last = 0;
  for (const ulog::Truncation& t : log.truncations) {
    QUADNAV_FUZZ_CHECK(t.offset >= 16 && t.offset >= last && t.offset + t.bytes <= size);
    if (t.resumed_at) QUADNAV_FUZZ_CHECK(*t.resumed_at >= t.offset + t.bytes);
    last = t.offset + t.bytes;
  }
}

void check_import(const ulog::Import& imp) {
  using Limits = records::SensorValueLimits;
  QUADNAV_FUZZ_CHECK(!imp.sensors.empty());  // a gyro sample at least, else an InputError
  for (std::size_t i = 0; i < imp.sensors.size(); ++i) {
    const records::SensorSample& r = imp.sensors[i];
    if (i > 0) QUADNAV_FUZZ_CHECK(r.time_us > imp.sensors[i - 1].time_us);
    QUADNAV_FUZZ_CHECK(r.any());
    if (r.gyro_rad_s) QUADNAV_FUZZ_CHECK(r.gyro_rad_s->allFinite() && r.gyro_rad_s->cwiseAbs().maxCoeff() <= Limits::kGyro_rad_s);
    if (r.acc_m_s2) QUADNAV_FUZZ_CHECK(r.acc_m_s2->allFinite() && r.acc_m_s2->cwiseAbs().maxCoeff() <= Limits::kAcc_m_s2);
    if (r.mag) QUADNAV_FUZZ_CHECK(!imp.sensor_columns.mag_unit.empty() && r.mag->allFinite() &&
                                  r.mag->cwiseAbs().maxCoeff() <= Limits::kMag);
    for (std::size_t c = 0; c < r.ir_m.size(); ++c) {
      if (r.ir_m[c]) QUADNAV_FUZZ_CHECK(imp.sensor_columns.ir[c] && std::isfinite(*r.ir_m[c]) && *r.ir_m[c] <= Limits::kIr_m);
    }
  }
  for (std::size_t i = 0; i < imp.reference.size(); ++i) {
    const records::ReferenceRow& r = imp.reference[i];
    if (i > 0) QUADNAV_FUZZ_CHECK(r.time_us > imp.reference[i - 1].time_us);
    if (r.q_ned_body) QUADNAV_FUZZ_CHECK(std::abs(r.q_ned_body->norm() - 1.0) < 1e-9 && imp.reference_columns.quaternion);
    if (r.position_ned_m) {
      QUADNAV_FUZZ_CHECK(r.position_ned_m->allFinite() && r.position_ned_m->cwiseAbs().maxCoeff() <= records::kMaxReferenceValue);
    }
    if (r.velocity_ned_m_s) QUADNAV_FUZZ_CHECK(r.velocity_ned_m_s->allFinite() && imp.reference_columns.velocity_ned);
  }
  // t = 0 is the earliest sample.
  QUADNAV_FUZZ_CHECK(imp.sensors.front().time_us == 0 || (!imp.reference.empty() && imp.reference.front().time_us == 0));
  for (const ulog::StreamCount& c : imp.streams) {
    QUADNAV_FUZZ_CHECK(c.written + c.repeated + c.rejected() == c.messages);  // one outcome a message
  }
  // The metadata as written reads back: what the log's text put in it cannot break the YAML.
  const std::string yaml = records::format_metadata(imp.meta);
  const records::LogMetadata back = records::parse_metadata(yaml, "meta.yaml");
  QUADNAV_FUZZ_CHECK(back.source.system == imp.meta.source.system && back.source.software == imp.meta.source.software &&
                     back.source.hardware == imp.meta.source.hardware);
  QUADNAV_FUZZ_CHECK(back.source.time_origin_us == imp.time_origin_us);
  QUADNAV_FUZZ_CHECK(back.magnetometer.has_value() == imp.meta.magnetometer.has_value());
  QUADNAV_FUZZ_CHECK(back.ir_mask() == imp.meta.ir_mask());
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  ulog::Log log;
  try {
    log = ulog::parse(std::string(reinterpret_cast<const char*>(data), size), "fuzz.ulg");
  } catch (const ulog::FormatError& e) {
    QUADNAV_FUZZ_CHECK(e.offset() <= size);
    return 0;
  } catch (const std::exception& e) {
    quadnav::fuzz::unexpected_exception("std::exception (ulog::parse)", e.what());
  }
  check_log(log);
  ulog::Import imported;
  try {
    imported = ulog::import_px4(log);
  } catch (const io::InputError&) {
    return 0;
  } catch (const std::exception& e) {
    quadnav::fuzz::unexpected_exception("std::exception (ulog::import_px4)", e.what());
  }
  try {
    check_import(imported);
  } catch (const std::exception& e) {  // an InputError here: the import wrote metadata quadnav cannot read
    quadnav::fuzz::unexpected_exception("std::exception (the import's metadata read back)", e.what());
  }
  return 0;
}
