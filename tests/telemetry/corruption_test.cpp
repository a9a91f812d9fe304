// 1 % random byte corruption (seeded): >= 99 % of the untouched frames recovered, every error counted
// and explained by a corrupted byte nearby, and the counts add up.

#include <cstdint>
#include <cstdio>
#include <map>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "quadnav/telemetry/raw_log.hpp"
#include "stream_helpers.hpp"

namespace quadnav::telemetry {
namespace {

constexpr std::size_t kPacks = 3000;  // 30 s of downlink, 180 kB
constexpr double kCorruptionRate = 0.01;

struct Corrupted {
  test::Stream clean;
  std::vector<std::uint8_t> bytes;
  std::vector<bool> hit;  // per byte
};

// Replaces each byte with probability p by a different, uniformly drawn byte.
Corrupted corrupt(std::uint64_t seed) {
  Corrupted c{test::make_stream(kPacks, seed), {}, {}};
  c.bytes = c.clean.bytes;
  c.hit.assign(c.bytes.size(), false);
  std::mt19937_64 rng(seed ^ 0x9E3779B97F4A7C15ULL);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::uniform_int_distribution<int> other(1, 255);
  for (std::size_t i = 0; i < c.bytes.size(); ++i) {
    if (u(rng) < kCorruptionRate) {
      c.bytes[i] = static_cast<std::uint8_t>(c.bytes[i] ^ other(rng));
      c.hit[i] = true;
    }
  }
  return c;
}

bool any_hit(const Corrupted& c, std::uint64_t from, std::uint64_t to_inclusive) {
  for (std::uint64_t i = from; i <= to_inclusive && i < c.hit.size(); ++i) {
    if (c.hit[i]) return true;
  }
  return false;
}

bool untouched(const Corrupted& c, const test::TruthFrame& f) { return !any_hit(c, f.offset, f.offset + 2); }

TEST(TelemetryCorruption, OnePercentByteErrorsDecoder) {
  const Corrupted c = corrupt(2008);
  Decoder d;
  const std::vector<DecodeResult> results = test::decode_all(c.bytes, &d);
  std::map<std::uint64_t, DecodeResult> ok;
  for (const DecodeResult& r : results) {
    if (r.ok()) ok[r.offset] = r;
  }
  std::size_t n_untouched = 0, recovered = 0, touched_decoded = 0;
  for (const test::TruthFrame& f : c.clean.frames) {
    const auto it = ok.find(f.offset);
    const bool good = it != ok.end() && it->second.address == f.address && it->second.value == f.value;
    if (untouched(c, f)) {
      ++n_untouched;
      if (good) ++recovered;
    } else if (it != ok.end()) {
      ++touched_decoded;
    }
  }
  const double fraction = static_cast<double>(recovered) / static_cast<double>(n_untouched);
  std::printf("[ figure ] decoder: %zu of %zu untouched frames recovered (%.4f %%); %zu corrupted frames "
              "decoded anyway (undetectable without a checksum)\n",
              recovered, n_untouched, 100.0 * fraction, touched_decoded);
  EXPECT_GE(fraction, 0.99);  // the bar
  // The decoder alone does better: a header always restarts it, so an untouched frame is never lost.
  EXPECT_EQ(recovered, n_untouched);
  EXPECT_GT(n_untouched, kPacks * kPackFrames * 95 / 100);  // about 0.99^3 of the frames

  // Every decoded frame is an untouched frame in its place, a corrupted frame in its place, or one
  // made up off the 3-byte grid, and then out of corrupted bytes.
  std::size_t ok_off_grid = 0;
  for (const auto& [offset, r] : ok) {
    if (offset % kFrameBytes != 0) {
      ++ok_off_grid;
      EXPECT_TRUE(any_hit(c, offset, offset + 2)) << offset;
    }
  }
  EXPECT_EQ(d.counters().frames_ok, ok.size());
  EXPECT_EQ(ok.size(), recovered + touched_decoded + ok_off_grid);

  // Every error result is explained by a corrupted byte at or near it.
  std::array<std::uint64_t, 7> tally{};
  for (const DecodeResult& r : results) {
    ++tally[static_cast<std::size_t>(r.status)];
    switch (r.status) {
      case DecodeStatus::kBadHeader:  // the byte itself, or the header of the frame it belonged to
        EXPECT_TRUE(any_hit(c, r.offset >= 2 ? r.offset - 2 : 0, r.offset)) << r.offset;
        break;
      case DecodeStatus::kTruncated:  // a byte of the cut frame became, or was made from, a header
        EXPECT_TRUE(any_hit(c, r.offset, r.offset + 2)) << r.offset;
        break;
      case DecodeStatus::kUnknownAddress:
      case DecodeStatus::kValueOutOfFormat:
        EXPECT_TRUE(any_hit(c, r.offset, r.offset + 2)) << r.offset;
        break;
      default:
        break;
    }
  }
  // The counts add up: per-byte results equal the counters, and every byte is accounted for once.
  const DecoderCounters& k = d.counters();
  EXPECT_EQ(tally[static_cast<std::size_t>(DecodeStatus::kFrameOk)], k.frames_ok);
  EXPECT_EQ(tally[static_cast<std::size_t>(DecodeStatus::kBadHeader)], k.bad_header_bytes);
  EXPECT_EQ(tally[static_cast<std::size_t>(DecodeStatus::kTruncated)], k.truncated_frames);
  EXPECT_EQ(tally[static_cast<std::size_t>(DecodeStatus::kUnknownAddress)], k.unknown_address);
  EXPECT_EQ(tally[static_cast<std::size_t>(DecodeStatus::kValueOutOfFormat)], k.value_out_of_format);
  EXPECT_EQ(k.bytes, c.bytes.size());
  EXPECT_EQ(k.bytes, kFrameBytes * k.frames_complete() + k.truncated_bytes + k.bad_header_bytes);
  // Frames that are not untouched and recovered were all either errors or decoded (wrongly or not).
  const std::uint64_t frames_total = c.clean.frames.size();
  EXPECT_LE(frames_total - recovered, k.errors() + touched_decoded);
  // At 1 % every kind occurs.
  EXPECT_GT(k.bad_header_bytes, 0u);
  EXPECT_GT(k.truncated_frames, 0u);
  EXPECT_GT(k.unknown_address, 0u);
  EXPECT_GT(k.value_out_of_format, 0u);
  std::printf("[ figure ] errors: bad_header_bytes %llu, truncated %llu, unknown_address %llu, "
              "value_out_of_format %llu, frames decoded off the 3-byte grid %zu\n",
              static_cast<unsigned long long>(k.bad_header_bytes), static_cast<unsigned long long>(k.truncated_frames),
              static_cast<unsigned long long>(k.unknown_address),
              static_cast<unsigned long long>(k.value_out_of_format), ok_off_grid);
}

TEST(TelemetryCorruption, OnePercentByteErrorsPacks) {
  const Corrupted c = corrupt(2009);
  const DecodedLog log = decode_bytes(c.bytes);
  const PackCounters& p = log.stats.packs;

  // Records: strictly rising pack index; the stream's byte positions survive replacement, so every
  // pack must keep its true index (its time).
  std::map<std::uint64_t, const PackRecord*> by_index;
  std::uint64_t prev = 0;
  std::uint64_t present = 0;
  for (std::size_t i = 0; i < log.records.size(); ++i) {
    const PackRecord& r = log.records[i];
    if (i > 0) {
      EXPECT_GT(r.pack_index, prev);
    }
    prev = r.pack_index;
    by_index[r.pack_index] = &r;
    present += static_cast<std::uint64_t>(r.present_count());
    EXPECT_DOUBLE_EQ(r.t_s, static_cast<double>(r.pack_index) / 100.8065);
  }
  std::size_t n_untouched = 0, placed = 0, wrong_fields = 0, fields = 0;
  for (const test::TruthFrame& f : c.clean.frames) {
    const auto it = by_index.find(f.pack);
    const bool has = it != by_index.end() && it->second->has(f.address);
    if (has) {
      ++fields;
      if (it->second->values[f.address] != f.value) ++wrong_fields;
    }
    if (untouched(c, f)) {
      ++n_untouched;
      if (has && it->second->values[f.address] == f.value) ++placed;
    }
  }
  const double fraction = static_cast<double>(placed) / static_cast<double>(n_untouched);
  std::printf("[ figure ] packs: %zu of %zu untouched frames in the right field of the right pack (%.4f %%); "
              "%zu of %zu fields hold a wrong value; records %llu (complete %llu, partial %llu), lost %llu, "
              "out of place %llu, realignments %llu\n",
              placed, n_untouched, 100.0 * fraction, wrong_fields, fields,
              static_cast<unsigned long long>(p.records), static_cast<unsigned long long>(p.complete),
              static_cast<unsigned long long>(p.partial), static_cast<unsigned long long>(p.lost),
              static_cast<unsigned long long>(p.frames_out_of_place),
              static_cast<unsigned long long>(p.realignments));
  EXPECT_GE(fraction, 0.99);
  // A wrong value can only come from a corrupted data byte (or header dd bits): rare.
  EXPECT_LT(static_cast<double>(wrong_fields), 0.01 * static_cast<double>(fields));

  // The counts add up.
  EXPECT_EQ(p.frames_in, log.stats.decoder.frames_ok);
  EXPECT_EQ(p.frames_in, p.frames_accepted + p.frames_out_of_place);
  EXPECT_EQ(p.frames_accepted, present);
  EXPECT_EQ(p.records, log.records.size());
  EXPECT_EQ(p.records, p.complete + p.partial);
  EXPECT_EQ(p.records + p.lost, log.records.back().pack_index + 1);
  std::uint64_t missing = 0;
  for (const std::uint64_t m : p.missing) missing += m;
  EXPECT_EQ(missing, p.records * kAddressCount - present);
  EXPECT_EQ(p.realignments, 0u);  // replacement never shifts the stream
  EXPECT_GT(p.frames_out_of_place, 0u);
  EXPECT_EQ(log.records.back().pack_index, kPacks - 1);
}

TEST(TelemetryCorruption, SameInputSameOutput) {
  const Corrupted c1 = corrupt(77);
  const Corrupted c2 = corrupt(77);
  ASSERT_EQ(c1.bytes, c2.bytes);  // the seeded corruption itself is reproducible
  const DecodedLog a = decode_bytes(c1.bytes);
  const DecodedLog b = decode_bytes(c2.bytes);
  EXPECT_EQ(a.records, b.records);
  EXPECT_EQ(a.stats.decoder, b.stats.decoder);
  EXPECT_EQ(a.stats.packs, b.stats.packs);
  // Chunking does not matter: feeding odd-sized pieces gives the same records and counters.
  StreamDecoder sd;
  std::vector<PackRecord> records;
  std::mt19937_64 rng(5);
  std::size_t i = 0;
  while (i < c1.bytes.size()) {
    const std::size_t n = std::min<std::size_t>(1 + rng() % 97, c1.bytes.size() - i);
    sd.push(std::span<const std::uint8_t>(c1.bytes.data() + i, n), records);
    i += n;
  }
  sd.finish(records);
  EXPECT_EQ(records, a.records);
  EXPECT_EQ(sd.stats().decoder, a.stats.decoder);
  EXPECT_EQ(sd.stats().packs, a.stats.packs);
}

}  // namespace
}  // namespace quadnav::telemetry
