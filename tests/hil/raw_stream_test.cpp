// The simulator's downlink byte stream (issue 5, item 2): every pack carries the latest sensor
// values as App. C counts, decodes back to exactly those counts, and the injected byte damage is
// seeded, at the requested rate, and confined to the bytes it reports.

#include "quadnav/hil/raw_stream.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "quadnav/calibration/adc.hpp"
#include "quadnav/io/error.hpp"
#include "quadnav/sim/flight.hpp"
#include "quadnav/sim/scenario.hpp"
#include "quadnav/sim/simulator.hpp"
#include "quadnav/telemetry/raw_log.hpp"

namespace quadnav::hil {
namespace {

namespace tl = telemetry;
using sim::CommandRecord;
using sim::default_scenario;
using sim::FlightSummary;
using sim::load_scenario_string;
using sim::Scenario;
using sim::SimObservers;
using sim::Simulator;

struct Recorded {
  RawStreamConfig config;
  std::vector<std::uint8_t> bytes;
  std::vector<RawPack> packs;
  std::vector<records::SensorSample> samples;
  std::vector<CommandRecord> commands;
  std::vector<double> true_z1_m;  // true downward distance at each sample (NaN if no wall)
  RawStreamCounters counters;
};

/// Flies `s` with a RawStream wired as RawBinRecorder wires it into sim::fly(), recording everything.
Recorded fly_raw(const Scenario& s) {
  Recorded rec;
  rec.config = raw_stream_config(s);
  Simulator sim(s);
  RawStream raw(
      rec.config, s.sensors, s.seed,
      [&rec](std::span<const std::uint8_t> b) { rec.bytes.insert(rec.bytes.end(), b.begin(), b.end()); },
      [&rec](const RawPack& p) { rec.packs.push_back(p); });
  SimObservers obs;
  obs.sensors = [&](const sensors::SimulatedSample& simulated) {
    const records::SensorSample& sample = simulated.measured;
    rec.samples.push_back(sample);
    const auto hit = sensors::ir_true_hit(s.sensors.room, math::IrSensor::kZ1, s.sensors.ir[4].offset_body_m,
                                          sim.truth().position_ned_m, sim.truth().q_ned_body.toRotationMatrix());
    rec.true_z1_m.push_back(hit ? hit->distance_m : std::nan(""));
    raw.on_sensors(sample, sim.truth().position_ned_m, sim.truth().q_ned_body);
  };
  obs.command = [&](const CommandRecord& r) {
    rec.commands.push_back(r);
    raw.on_command(r);
  };
  sim.run(obs);
  raw.finish(sim.time_us());
  rec.counters = raw.counters();
  return rec;
}

Scenario short_flight(double duration_s, double byte_error_rate = 0.0, std::uint64_t seed = 1) {
  Scenario s = default_scenario();
  s.duration_s = duration_s;
  s.seed = seed;
  s.telemetry.raw_bin = true;
  s.telemetry.byte_error_rate = byte_error_rate;
  return s;
}

std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// Index of the latest element with time_us <= t (the values a pack at t carries), or -1.
template <typename T, typename Time>
long latest_before(const std::vector<T>& v, std::int64_t t, Time time_of) {
  long best = -1;
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (static_cast<std::int64_t>(time_of(v[i])) <= t) best = static_cast<long>(i);
  }
  return best;
}

TEST(RawStream, PacksAreSentAtTheDownlinkRateForTheWholeFlight) {
  const Recorded r = fly_raw(short_flight(10.0));
  // Pack k at round(k 1e6 / 100.8065) us, every pack before the end of the flight.
  const auto expected = static_cast<std::size_t>(std::floor(10.0 * 100.8065)) + 1;  // k = 0 .. 1008
  ASSERT_EQ(r.packs.size(), expected);
  for (std::size_t k = 0; k < r.packs.size(); ++k) {
    EXPECT_EQ(r.packs[k].index, k);
    EXPECT_EQ(r.packs[k].time_us, std::llround(static_cast<double>(k) * 1e6 / 100.8065));
  }
  EXPECT_EQ(r.bytes.size(), 60 * expected);
  EXPECT_EQ(r.counters.packs, expected);
  EXPECT_EQ(r.counters.corrupted_bytes, 0u);
}

TEST(RawStream, DecodingGivesBackExactlyTheEncodedCounts) {
  const Recorded r = fly_raw(short_flight(20.0));
  const tl::DecodedLog log = tl::decode_bytes(r.bytes);
  EXPECT_EQ(log.stats.decoder.errors(), 0u);
  EXPECT_EQ(log.stats.packs.lost, 0u);
  ASSERT_EQ(log.records.size(), r.packs.size());
  for (std::size_t k = 0; k < r.packs.size(); ++k) {
    const tl::PackRecord& rec = log.records[k];
    ASSERT_TRUE(rec.complete()) << k;
    EXPECT_EQ(rec.pack_index, r.packs[k].index);
    EXPECT_EQ(rec.time_us, r.packs[k].time_us);
    for (std::uint8_t a = 0; a < tl::kAddressCount; ++a) {
      EXPECT_EQ(rec.values[a], r.packs[k].counts[a]) << "pack " << k << " address " << int(a);
    }
  }
}

TEST(RawStream, EachPackCarriesTheLatestImuAndThrottleAsAppCCounts) {
  const Recorded r = fly_raw(short_flight(10.0));
  const calibration::CalibrationConfig& cal = r.config.calibration;
  std::size_t checked = 0;
  for (const RawPack& p : r.packs) {
    // The latest sample with the IMU (gyro, accelerometer and magnetometer share their 100 Hz schedule).
    long i = -1;
    for (std::size_t j = 0; j < r.samples.size() && static_cast<std::int64_t>(r.samples[j].time_us) <= p.time_us; ++j) {
      if (r.samples[j].gyro_rad_s) i = static_cast<long>(j);
    }
    ASSERT_GE(i, 0);
    const records::SensorSample& s = r.samples[static_cast<std::size_t>(i)];
    ASSERT_TRUE(s.acc_m_s2 && s.mag);
    const long c = latest_before(r.commands, p.time_us, [](const CommandRecord& x) { return x.time_us; });
    ASSERT_GE(c, 0);
    const CommandRecord& cmd = r.commands[static_cast<std::size_t>(c)];
    const double u = std::clamp(cmd.motor_voltage_V.mean() / 12.0, 0.0, 1.0);
    for (int k = 0; k < 3; ++k) {
      EXPECT_EQ(p.counts[tl::kGyroX + k], calibration::gyro_to_counts(cal.gyro, k, (*s.gyro_rad_s)(k)).value);
      EXPECT_EQ(p.counts[tl::kAccX + k], calibration::accel_to_counts(cal.accelerometer, k, (*s.acc_m_s2)(k)).value);
    }
    EXPECT_EQ(p.counts[tl::kRcThrottle], static_cast<std::int32_t>(std::nearbyint(2000.0 + 2000.0 * u)));
    // The magnetometer: F m + delta(u) of the throttle commanded before the sample (App. C).
    const long cm = latest_before(r.commands, static_cast<std::int64_t>(s.time_us) - 1,
                                  [](const CommandRecord& x) { return x.time_us; });
    const double um = cm < 0 ? 0.0 : std::clamp(r.commands[static_cast<std::size_t>(cm)].motor_voltage_V.mean() / 12.0, 0.0, 1.0);
    const Eigen::Vector3d delta = calibration::throttle_effect_counts(cal.magnetometer, um);
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(p.counts[tl::kMagX + k], 2000.0 * (*s.mag)(k) + delta(k), 0.5 + 1e-9);
    }
    ++checked;
  }
  EXPECT_EQ(checked, r.packs.size());
  // The commanded throttle moves during the take-off: the channel is not a constant.
  EXPECT_NE(r.packs.front().counts[tl::kRcThrottle], r.packs[500].counts[tl::kRcThrottle]);
}

TEST(RawStream, IrCountsAreTheInverseCurveOfTheLatestReadingWithInterference) {
  const Recorded r = fly_raw(short_flight(30.0));
  const calibration::IrCurve curve = r.config.calibration.ir.types[1].curve;  // GP2Y0A700K0F, every channel
  ASSERT_EQ(r.config.calibration.ir.channel_type[0], calibration::IrType::kGp2y0a700k0f);
  std::size_t clean = 0, interfered = 0, lower = 0;
  double sum_dev = 0.0, sum_dev2 = 0.0;
  for (const RawPack& p : r.packs) {
    // X1: the latest sample with an X1 reading.
    long best = -1;
    for (std::size_t i = 0; i < r.samples.size() && static_cast<std::int64_t>(r.samples[i].time_us) <= p.time_us; ++i) {
      if (r.samples[i].ir_m[0]) best = static_cast<long>(i);
    }
    if (best < 0) continue;
    const double expected = curve.a_count_m / (*r.samples[static_cast<std::size_t>(best)].ir_m[0] - curve.b_m);
    const double got = p.counts[tl::kIrX1];
    if ((p.ir_interfered_mask & 1U) != 0) {
      ++interfered;
      if (got < 0.85 * expected) ++lower;  // factor U(0.2, 0.8), plus ADC noise
    } else {
      ++clean;
      sum_dev += got - expected;
      sum_dev2 += (got - expected) * (got - expected);
    }
  }
  ASSERT_GT(clean, 2000u);
  const double mean = sum_dev / static_cast<double>(clean);
  const double rms = std::sqrt(sum_dev2 / static_cast<double>(clean));
  RecordProperty("x1_adc_dev_rms_counts", std::to_string(rms));
  EXPECT_LT(std::abs(mean), 0.1);          // rounding + N(0, 0.5) ADC noise: unbiased
  EXPECT_GT(rms, 0.4);                     // the ADC noise is there ...
  EXPECT_LT(rms, 0.7);                     // ... and is 0.5 count (+ rounding)
  // About 10 % of the updates interfered, each a lower count (a longer range, 5-4-1).
  const double share = static_cast<double>(interfered) / static_cast<double>(interfered + clean);
  RecordProperty("x1_interfered_share", std::to_string(share));
  EXPECT_GT(share, 0.06);
  EXPECT_LT(share, 0.14);
  EXPECT_EQ(lower, interfered);
  const double upd = static_cast<double>(r.counters.ir_updates[0]);
  EXPECT_NEAR(static_cast<double>(r.counters.ir_interfered[0]) / upd, 0.1, 0.03);
}

TEST(RawStream, DownwardSensorBelowItsRangeSendsCountsTheGroundDrops) {
  // Z1 is the fused pair; its address carries the GP2Y0A700K0F curve (1.0 - 5.5 m). During the
  // take-off from 0.3 m every Z1 count not hit by interference must lie above the 1.0 m count: the
  // range gate drops it.
  const Recorded r = fly_raw(short_flight(3.0));
  const calibration::IrCurve far = r.config.calibration.ir.types[1].curve;
  const double count_at_1m = far.a_count_m / (1.0 - far.b_m);
  std::size_t low = 0;
  for (const RawPack& p : r.packs) {
    const long i = latest_before(r.samples, p.time_us, [](const records::SensorSample& s) { return s.time_us; });
    if (i < 0 || !(r.true_z1_m[static_cast<std::size_t>(i)] < 0.8)) continue;
    if ((p.ir_interfered_mask & (1U << 4)) != 0) continue;  // another beam: a lower count, for the max filter
    ++low;
    EXPECT_GT(p.counts[tl::kIrZ1], count_at_1m + 10.0) << "pack " << p.index;
  }
  EXPECT_GT(low, 100u);
  EXPECT_GT(r.counters.ir_no_target[4], 0u);  // far-channel ticks without a reading
}

TEST(RawStream, ByteDamageIsSeededAtItsRateAndOnlyWhereReported) {
  const Recorded clean = fly_raw(short_flight(30.0, 0.0));
  const Recorded a = fly_raw(short_flight(30.0, 0.01));
  const Recorded b = fly_raw(short_flight(30.0, 0.01));
  ASSERT_EQ(a.bytes, b.bytes);  // same seed, same stream, bit for bit
  ASSERT_EQ(a.bytes.size(), clean.bytes.size());
  ASSERT_EQ(a.packs.size(), clean.packs.size());
  std::uint64_t differing = 0, reported = 0;
  for (std::size_t k = 0; k < a.packs.size(); ++k) {
    // The damage has its own random stream: the counts are those of the undamaged flight.
    EXPECT_EQ(a.packs[k].counts, clean.packs[k].counts) << k;
    for (std::size_t i = 0; i < tl::kPackBytes; ++i) {
      const bool marked = a.packs[k].corrupted[i];
      const bool differs = a.bytes[k * tl::kPackBytes + i] != clean.bytes[k * tl::kPackBytes + i];
      EXPECT_EQ(marked, differs) << "pack " << k << " byte " << i;  // a replacement always changes the byte
      differing += differs ? 1 : 0;
      reported += marked ? 1 : 0;
    }
  }
  EXPECT_EQ(reported, a.counters.corrupted_bytes);
  // Binomial(181500, 0.01): mean 1815, sd 42.
  const double n = static_cast<double>(a.bytes.size());
  EXPECT_NEAR(static_cast<double>(differing), 0.01 * n, 5.0 * std::sqrt(n * 0.01 * 0.99));
  // Another seed damages other bytes.
  const Recorded c = fly_raw(short_flight(30.0, 0.01, 2));
  EXPECT_NE(c.bytes, a.bytes);
  // What the decoder makes of it: every frame untouched by the damage arrives in its pack.
  const tl::DecodedLog log = tl::decode_bytes(a.bytes);
  EXPECT_GT(log.stats.decoder.errors(), 0u);
  std::size_t untouched = 0, recovered = 0;
  for (const tl::PackRecord& rec : log.records) {
    ASSERT_LT(rec.pack_index, a.packs.size());
    const RawPack& p = a.packs[rec.pack_index];
    for (std::uint8_t slot = 0; slot < tl::kPackFrames; ++slot) {
      if (p.frame_corrupted(slot)) continue;
      const std::uint8_t addr = tl::kDownlinkOrder[slot];
      if (rec.has(addr) && rec.values[addr] == p.counts[addr]) ++recovered;
    }
  }
  for (const RawPack& p : a.packs) {
    for (std::uint8_t slot = 0; slot < tl::kPackFrames; ++slot) untouched += p.frame_corrupted(slot) ? 0 : 1;
  }
  RecordProperty("untouched_frames_recovered", std::to_string(static_cast<double>(recovered) / static_cast<double>(untouched)));
  EXPECT_GE(static_cast<double>(recovered), 0.99 * static_cast<double>(untouched));
}

TEST(RawStream, FlyWritesRawBinOnlyWhenAskedAndAtomically) {
  const auto dir = std::filesystem::temp_directory_path() / "quadnav_raw_stream_fly";
  std::filesystem::remove_all(dir);
  for (const char* d : {"on", "off", "none"}) std::filesystem::create_directories(dir / d);
  Scenario s = short_flight(5.0, 0.01);
  const std::unique_ptr<sim::FlightRecorder> on = raw_bin_recorder(s, (dir / "on").string());
  ASSERT_NE(on, nullptr);
  EXPECT_EQ(raw_bin_recorder(s, ""), nullptr);  // no output directory: nothing to write
  (void)sim::fly(s, (dir / "on").string(), {on.get()});
  // sim alone writes no raw.bin: the stream is the recorder's.
  (void)sim::fly(s, (dir / "none").string());
  EXPECT_FALSE(std::filesystem::exists(dir / "none" / "raw.bin"));
  s.telemetry.raw_bin = false;
  EXPECT_EQ(raw_bin_recorder(s, (dir / "off").string()), nullptr);
  (void)sim::fly(s, (dir / "off").string());
  EXPECT_FALSE(std::filesystem::exists(dir / "off" / "raw.bin"));

  const RawStreamCounters& c = dynamic_cast<const RawBinRecorder&>(*on).stream().counters();
  ASSERT_TRUE(std::filesystem::exists(dir / "on" / "raw.bin"));
  EXPECT_EQ(std::filesystem::file_size(dir / "on" / "raw.bin"), c.bytes);
  EXPECT_EQ(c.bytes, 60 * c.packs);
  EXPECT_EQ(c.packs, static_cast<std::uint64_t>(std::floor(5.0 * 100.8065)) + 1);
  EXPECT_GT(c.corrupted_bytes, 0u);
  // The file is the stream a RawStream gives for the same scenario.
  const Recorded r = fly_raw(short_flight(5.0, 0.01));
  const std::string file = slurp(dir / "on" / "raw.bin");
  EXPECT_EQ(std::vector<std::uint8_t>(file.begin(), file.end()), r.bytes);
  // The other outputs do not depend on the option; summary.json gains the telemetry section.
  for (const char* f : {"truth.csv", "commands.csv", "sensors.csv", "meta.yaml"}) {
    EXPECT_EQ(slurp(dir / "on" / f), slurp(dir / "off" / f)) << f;
  }
  const std::string summary_on = slurp(dir / "on" / "summary.json");
  EXPECT_NE(summary_on.find("\"telemetry\""), std::string::npos);
  EXPECT_NE(summary_on.find("\"packs\": " + std::to_string(c.packs)), std::string::npos) << summary_on;
  EXPECT_LT(summary_on.find("\"telemetry\""), summary_on.find("\"performance\""));
  EXPECT_EQ(summary_on.find("downlink_check"), std::string::npos);  // the thesis format: the summary as before
  EXPECT_EQ(slurp(dir / "off" / "summary.json").find("\"telemetry\""), std::string::npos);
  for (const auto& e : std::filesystem::directory_iterator(dir / "on")) {
    EXPECT_EQ(e.path().string().find(".part-"), std::string::npos) << e.path();
  }
  std::filesystem::remove_all(dir);
}

TEST(RawStream, AFailedFlightLeavesNoRawBin) {
  // The recorder's file is discarded with it when the flight never finishes.
  const auto dir = std::filesystem::temp_directory_path() / "quadnav_raw_stream_discard";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  {
    const std::unique_ptr<sim::FlightRecorder> rec = raw_bin_recorder(short_flight(1.0), dir.string());
    ASSERT_NE(rec, nullptr);
    rec->on_command(CommandRecord{});
  }
  EXPECT_TRUE(std::filesystem::is_empty(dir));
  std::filesystem::remove_all(dir);
}

TEST(RawStream, ScenarioKeysAreReadAndChecked) {
  const std::string base =
      "duration_s: 1.0\ntrajectory:\n  waypoints:\n    - {t_s: 0.0, x_m: 1.5, y_m: 1.5, z_m: -0.3}\n";
  const Scenario s = load_scenario_string(
      base + "telemetry: {raw_bin: true, byte_error_rate: 0.02, ir_interference_p: 0.0}\n", "t.yaml");
  EXPECT_TRUE(s.telemetry.raw_bin);
  EXPECT_EQ(s.telemetry.byte_error_rate, 0.02);
  EXPECT_EQ(s.telemetry.ir_interference_p, 0.0);
  const RawStreamConfig c = raw_stream_config(s);
  EXPECT_EQ(c.byte_error_rate, 0.02);
  EXPECT_EQ(c.interference.p_start, 0.0);
  EXPECT_EQ(c.interference.p_continue, 0.0);
  EXPECT_FALSE(c.calibration.ir.downward_pair);
  EXPECT_THROW(load_scenario_string(base + "telemetry: {byte_error_rate: 1.5}\n", "t.yaml"), io::InputError);
  EXPECT_THROW(load_scenario_string(base + "telemetry: {raw_bin: 3}\n", "t.yaml"), io::InputError);
  EXPECT_THROW(load_scenario_string(base + "telemetry: {raw: true}\n", "t.yaml"), io::InputError);
  EXPECT_FALSE(default_scenario().telemetry.raw_bin);
  // The frame format: the thesis's unless the scenario asks for the check.
  EXPECT_EQ(c.downlink_check, tl::DownlinkCheck::kNone);
  EXPECT_EQ(raw_stream_config(load_scenario_string(base + "telemetry: {downlink_check: crc7}\n", "t.yaml")).downlink_check,
            tl::DownlinkCheck::kCrc7);
  try {
    (void)load_scenario_string(base + "telemetry:\n  downlink_check: crc8\n", "t.yaml");
    ADD_FAILURE() << "crc8 accepted";
  } catch (const io::InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("t.yaml:6"), std::string::npos) << what;
    EXPECT_NE(what.find("telemetry.downlink_check"), std::string::npos) << what;
    EXPECT_NE(what.find("none, crc7"), std::string::npos) << what;
  }
}

TEST(RawStream, TheCheckedFormatCarriesTheSameCountsInEightyBytesAPack) {
  Scenario s = short_flight(10.0);
  const Recorded thesis = fly_raw(s);
  s.telemetry.downlink_check = "crc7";
  const Recorded checked = fly_raw(s);
  ASSERT_EQ(checked.packs.size(), thesis.packs.size());
  EXPECT_EQ(checked.bytes.size(), 80 * checked.packs.size());
  for (std::size_t k = 0; k < checked.packs.size(); ++k) {
    // The format changes no value: the counts are the thesis stream's, the bytes its frames and checks.
    ASSERT_EQ(checked.packs[k].counts, thesis.packs[k].counts) << k;
    for (std::size_t f = 0; f < tl::kPackFrames; ++f) {
      const std::uint8_t* t = thesis.bytes.data() + 60 * k + 3 * f;
      const std::uint8_t* c = checked.bytes.data() + 80 * k + 4 * f;
      ASSERT_TRUE(std::equal(t, t + 3, c)) << k << " " << f;
      ASSERT_EQ(c[3], tl::frame_check(t[0], t[1], t[2])) << k << " " << f;
    }
  }
  const tl::DecodedLog log = tl::decode_bytes(checked.bytes, tl::PackConfig{100.8065, true, tl::DownlinkCheck::kCrc7});
  ASSERT_EQ(log.records.size(), checked.packs.size());
  for (const tl::PackRecord& r : log.records) {
    ASSERT_TRUE(r.complete());
    EXPECT_EQ(r.values, checked.packs[r.pack_index].counts);
  }
  EXPECT_EQ(log.stats.decoder.errors(), 0u);
}

TEST(RawStream, IrTypeFollowsTheSimulatedChannelsRange) {
  EXPECT_EQ(ir_type_of(sensors::kGp2y0a02yk), calibration::IrType::kGp2y0a02yk);
  EXPECT_EQ(ir_type_of(sensors::kGp2y0a700k0f), calibration::IrType::kGp2y0a700k0f);
  Scenario s = default_scenario();
  s.sensors.ir[2].channel = sensors::kGp2y0a02yk;
  const RawStreamConfig c = raw_stream_config(s);
  EXPECT_EQ(c.calibration.ir.channel_type[2], calibration::IrType::kGp2y0a02yk);
  EXPECT_EQ(c.calibration.ir.channel_type[4], calibration::IrType::kGp2y0a700k0f);  // the fused pair's far channel
}

TEST(RawStream, DisabledSensorsSendARailTheGroundRejects) {
  Scenario s = short_flight(1.0);
  s.sensors.ir[1].enabled = false;
  s.sensors.gyro.enabled = false;
  const Recorded r = fly_raw(s);
  for (const RawPack& p : r.packs) {
    EXPECT_EQ(p.counts[tl::kIrX2], 0);
    EXPECT_EQ(p.counts[tl::kGyroX], 0);
  }
  EXPECT_GE(r.counters.clipped_values, 4 * r.packs.size());  // gyro x, y, z and IR X2, every pack
}

}  // namespace
}  // namespace quadnav::hil
