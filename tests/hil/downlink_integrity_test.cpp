// What the downlink check buys (issue 14 item 6; docs/telemetry.md, "Measured: integrity"), for
// the thesis format and the CRC-7 checked one:
//  - false frames accepted from 1 MiB of seeded random bytes (by the decoder, and those the pack
//    assembler then files into records);
//  - at 1 % byte damage of the default simulated flight (the raw.bin of `quadnav simulate` with
//    telemetry.byte_error_rate: 0.01), the share of corrupted fields that pass undetected, i.e.
//    reach raw.csv with a wrong value, and what is lost;
//  - the same over 100 more damage draws of the flight's clean stream, for the rare misses.
// The tests print the table rows ("[ figure ]"): run
//   build/tests/hil/hil_test --gtest_filter='DownlinkIntegrity.*'

#include <cstdint>
#include <cstdio>
#include <random>
#include <span>
#include <vector>

#include <gtest/gtest.h>

#include "quadnav/hil/raw_stream.hpp"
#include "quadnav/sim/scenario.hpp"
#include "quadnav/sim/simulator.hpp"
#include "quadnav/telemetry/raw_log.hpp"

namespace quadnav::hil {
namespace {

namespace tl = telemetry;
using tl::DownlinkCheck;

const char* name(DownlinkCheck c) { return c == DownlinkCheck::kCrc7 ? "crc7" : "none (thesis)"; }

struct Flight {
  std::vector<std::uint8_t> bytes;
  std::vector<RawPack> packs;  // what was sent: counts and which bytes were damaged
};

// The default flight (configs/scenario.yaml, 60 s, seed 1) with its downlink in `check`.
Flight fly(DownlinkCheck check, double byte_error_rate) {
  sim::Scenario s = sim::default_scenario();
  s.telemetry.raw_bin = true;
  s.telemetry.byte_error_rate = byte_error_rate;
  s.telemetry.downlink_check = tl::downlink_check_name(check);
  Flight f;
  sim::Simulator simulator(s);
  RawStream raw(
      raw_stream_config(s), s.sensors, s.seed,
      [&f](std::span<const std::uint8_t> b) { f.bytes.insert(f.bytes.end(), b.begin(), b.end()); },
      [&f](const RawPack& p) { f.packs.push_back(p); });
  sim::SimObservers obs;
  obs.sensors = [&](const sensors::SimulatedSample& m) {
    raw.on_sensors(m.measured, simulator.truth().position_ned_m, simulator.truth().q_ned_body);
  };
  obs.command = [&](const sim::CommandRecord& r) { raw.on_command(r); };
  simulator.run(obs);
  raw.finish(simulator.time_us());
  return f;
}

struct Tally {
  std::uint64_t frames{0};            // sent
  std::uint64_t corrupted_frames{0};  // with at least one damaged byte
  std::uint64_t wrong_fields{0};      // with a value other than the one sent, in a record at its own time
  std::uint64_t right_fields{0};
  std::uint64_t untouched_recovered{0};
  std::uint64_t check_failed{0};
  std::uint64_t mistimed_records{0};  // at a pack index past the stream, or with most fields wrong
  std::uint64_t mistimed_fields{0};   // the fields of those records
  void add(const Tally& o) {
    frames += o.frames;
    corrupted_frames += o.corrupted_frames;
    wrong_fields += o.wrong_fields;
    right_fields += o.right_fields;
    untouched_recovered += o.untouched_recovered;
    check_failed += o.check_failed;
    mistimed_records += o.mistimed_records;
    mistimed_fields += o.mistimed_fields;
  }
};

// Decodes `bytes` (the packs of `sent`, damaged where `damaged(k, slot)`) and scores every field.
template <typename Damaged>
Tally score(const std::vector<std::uint8_t>& bytes, const std::vector<RawPack>& sent, DownlinkCheck check,
            Damaged damaged) {
  const tl::DecodedLog log = tl::decode_bytes(bytes, tl::PackConfig{100.8065, true, check});
  Tally t;
  t.check_failed = log.stats.decoder.check_failed;
  std::vector<const tl::PackRecord*> by_index(sent.size(), nullptr);
  for (const tl::PackRecord& r : log.records) {
    int wrong = r.present_count();
    if (r.pack_index < sent.size()) {
      wrong = 0;
      for (std::uint8_t a = 0; a < tl::kAddressCount; ++a) wrong += (r.has(a) && r.values[a] != sent[r.pack_index].counts[a]) ? 1 : 0;
    }
    if (2 * wrong > r.present_count()) {  // a pack filed at another pack's time
      ++t.mistimed_records;
      t.mistimed_fields += static_cast<std::uint64_t>(r.present_count());
      continue;
    }
    by_index[r.pack_index] = &r;
  }
  for (std::size_t k = 0; k < sent.size(); ++k) {
    for (std::uint8_t slot = 0; slot < tl::kPackFrames; ++slot) {
      const std::uint8_t a = tl::kDownlinkOrder[slot];
      const bool hit = damaged(k, slot);
      ++t.frames;
      t.corrupted_frames += hit ? 1 : 0;
      const tl::PackRecord* r = by_index[k];
      if (r == nullptr || !r->has(a)) continue;
      const bool right = r->values[a] == sent[k].counts[a];
      t.right_fields += right ? 1 : 0;
      t.wrong_fields += right ? 0 : 1;
      t.untouched_recovered += (!hit && right) ? 1 : 0;
    }
  }
  return t;
}

void print_row(const char* what, DownlinkCheck check, std::size_t pack_bytes, const Tally& t) {
  const std::uint64_t untouched = t.frames - t.corrupted_frames;
  std::printf("[ figure ] | %s | %s | %zu | %llu | %llu | %.3f %% | %llu | %.3f %% | %.2f %% | %llu (%llu fields) |\n",
              what, name(check),
              pack_bytes, static_cast<unsigned long long>(t.corrupted_frames),
              static_cast<unsigned long long>(t.wrong_fields),
              100.0 * static_cast<double>(t.wrong_fields) / static_cast<double>(t.corrupted_frames),
              static_cast<unsigned long long>(t.check_failed),
              100.0 * static_cast<double>(t.untouched_recovered) / static_cast<double>(untouched),
              100.0 * static_cast<double>(t.frames - t.right_fields) / static_cast<double>(t.frames),
              static_cast<unsigned long long>(t.mistimed_records), static_cast<unsigned long long>(t.mistimed_fields));
}

TEST(DownlinkIntegrity, RandomBytesFalseFrames) {
  // 1 MiB of seeded random bytes, e.g. a receiver on the wrong line rate or another device.
  std::mt19937_64 rng(20080601);
  std::vector<std::uint8_t> noise(std::size_t{1} << 20);
  for (auto& b : noise) b = static_cast<std::uint8_t>(rng() >> 56);
  std::printf("[ figure ] | format | frames ok (decoder) | fields in records | records | check failed |\n");
  std::uint64_t thesis_ok = 0;
  for (const DownlinkCheck check : {DownlinkCheck::kNone, DownlinkCheck::kCrc7}) {
    const tl::DecodedLog log = tl::decode_bytes(noise, tl::PackConfig{100.8065, true, check});
    const auto& d = log.stats.decoder;
    std::printf("[ figure ] | %s | %llu | %llu | %zu | %llu |\n", name(check), static_cast<unsigned long long>(d.frames_ok),
                static_cast<unsigned long long>(log.stats.packs.frames_accepted), log.records.size(),
                static_cast<unsigned long long>(d.check_failed));
    if (check == DownlinkCheck::kNone) {
      thesis_ok = d.frames_ok;
      EXPECT_GT(d.frames_ok, 25000u);  // the issue's ~29,600
    } else {
      // A 4-byte frame that passes the structure, the address and the format has a 1/128 chance.
      EXPECT_LT(d.frames_ok, thesis_ok / 100);
      EXPECT_LT(log.stats.packs.frames_accepted, 20u);
    }
  }
}

TEST(DownlinkIntegrity, OnePercentDamageOfTheSimulatedFlight) {
  std::printf("[ figure ] | damage | format | bytes a pack | corrupted frames | wrong fields in records (undetected) | "
              "share of corrupted | failed check | untouched frames recovered | fields lost or wrong | mistimed records |\n");
  for (const DownlinkCheck check : {DownlinkCheck::kNone, DownlinkCheck::kCrc7}) {
    const Flight clean = fly(check, 0.0);
    const Flight damaged = fly(check, 0.01);
    ASSERT_EQ(clean.packs.size(), damaged.packs.size());
    ASSERT_EQ(damaged.bytes.size(), clean.packs.size() * tl::pack_bytes(check));
    for (std::size_t k = 0; k < clean.packs.size(); ++k) ASSERT_EQ(clean.packs[k].counts, damaged.packs[k].counts);

    // The flight's own raw.bin (RawStream's damage, seed 1).
    const Tally own = score(damaged.bytes, damaged.packs, check,
                            [&](std::size_t k, std::uint8_t slot) { return damaged.packs[k].frame_corrupted(slot); });
    print_row("flight, seed 1", check, tl::pack_bytes(check), own);

    // 100 more draws of the same damage model on the clean stream.
    Tally more;
    const std::size_t fb = tl::frame_bytes(check), pb = tl::pack_bytes(check);
    for (std::uint64_t seed = 1; seed <= 100; ++seed) {
      std::mt19937_64 rng(seed);
      std::uniform_real_distribution<double> u(0.0, 1.0);
      std::uniform_int_distribution<int> other(1, 255);
      std::vector<std::uint8_t> bytes = clean.bytes;
      std::vector<bool> hit(bytes.size(), false);
      for (std::size_t i = 0; i < bytes.size(); ++i) {
        if (u(rng) >= 0.01) continue;
        bytes[i] = static_cast<std::uint8_t>(bytes[i] ^ other(rng));
        hit[i] = true;
      }
      more.add(score(bytes, clean.packs, check, [&](std::size_t k, std::uint8_t slot) {
        for (std::size_t i = k * pb + slot * fb; i < k * pb + (slot + 1) * fb; ++i) {
          if (hit[i]) return true;
        }
        return false;
      }));
    }
    print_row("100 draws", check, pb, more);

    // Every untouched frame arrives in either format (the resynchronisation bound).
    EXPECT_GE(static_cast<double>(own.untouched_recovered), 0.99 * static_cast<double>(own.frames - own.corrupted_frames));
    if (check == DownlinkCheck::kNone) {
      // Without a check a fifth or so of the corrupted frames are accepted as wrong values.
      EXPECT_GT(own.wrong_fields, own.corrupted_frames / 10);
      // And the pack timing is not safe either: two corrupted headers in a row that read as
      // consecutive addresses confirm each other as a "realignment", and the realignment back
      // rounds to the wrong pack: every later pack one period late (draw 92 of the 100; the
      // limit is in docs/telemetry.md, "Pack assembly").
      EXPECT_GT(more.mistimed_records, 1000u);
    } else {
      // With it, a frame is accepted wrong only when two or more of its bytes are damaged, each
      // stays on its side of the MSB and the check still matches: about 71 x 1/4 x 1/127 = 0.14
      // a flight, fewer after the address, format and position rules (measured: 3 in 100).
      EXPECT_LE(own.wrong_fields, 3u);
      EXPECT_LE(more.wrong_fields, 40u);
      EXPECT_LT(static_cast<double>(more.wrong_fields), 0.001 * static_cast<double>(more.corrupted_frames));
      EXPECT_GT(own.check_failed, own.corrupted_frames / 3);  // the others: truncated or bad header
      EXPECT_EQ(own.mistimed_records + more.mistimed_records, 0u);
    }
  }
}

}  // namespace
}  // namespace quadnav::hil
