// Downlink decoder throughput (bytes/s): the decoder alone, decoder + pack assembly, and the
// encoder, in the thesis format and the CRC-7 checked one (..._Crc7). The real link carries
// 60 bytes x 100.8065 Hz = 6.05 kB/s (8.06 kB/s checked).

#include <cstdint>
#include <random>
#include <vector>

#include <benchmark/benchmark.h>

#include "quadnav/telemetry/decoder.hpp"
#include "quadnav/telemetry/downlink_encoder.hpp"
#include "quadnav/telemetry/pack_assembler.hpp"

namespace {

using namespace quadnav::telemetry;

std::vector<std::uint8_t> make_stream(std::size_t packs, double corruption,
                                      DownlinkCheck check = DownlinkCheck::kNone) {
  std::mt19937_64 rng(1);
  std::vector<std::uint8_t> bytes(packs * pack_bytes(check));
  for (std::size_t k = 0; k < packs; ++k) {
    std::int32_t v[kAddressCount];
    for (std::uint8_t a = 0; a < kAddressCount; ++a) {
      const DataFormat f = address_format(a);
      v[a] = std::uniform_int_distribution<std::int32_t>(format_min(f), format_max(f))(rng);
    }
    encode_pack(v, check, bytes.data() + k * pack_bytes(check));
  }
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (auto& b : bytes) {
    if (u(rng) < corruption) b = static_cast<std::uint8_t>(rng());
  }
  return bytes;
}

void BM_Decoder(benchmark::State& state) {
  const auto bytes = make_stream(10000, static_cast<double>(state.range(0)) / 1000.0);
  for (auto _ : state) {
    Decoder d;
    std::uint64_t ok = 0;
    for (const std::uint8_t b : bytes) ok += d.push(b).ok() ? 1 : 0;
    benchmark::DoNotOptimize(ok);
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations()) * static_cast<std::int64_t>(bytes.size()));
}
BENCHMARK(BM_Decoder)->Arg(0)->Arg(10);  // clean, 1 % corrupted

void BM_Decoder_Crc7(benchmark::State& state) {
  const auto bytes = make_stream(10000, static_cast<double>(state.range(0)) / 1000.0, DownlinkCheck::kCrc7);
  for (auto _ : state) {
    Decoder d(DownlinkCheck::kCrc7);
    std::uint64_t ok = 0;
    for (const std::uint8_t b : bytes) ok += d.push(b).ok() ? 1 : 0;
    benchmark::DoNotOptimize(ok);
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations()) * static_cast<std::int64_t>(bytes.size()));
}
BENCHMARK(BM_Decoder_Crc7)->Arg(0)->Arg(10);

void BM_DecoderAndPacks(benchmark::State& state) {
  const auto bytes = make_stream(10000, static_cast<double>(state.range(0)) / 1000.0);
  std::vector<PackRecord> out;
  out.reserve(10002);
  for (auto _ : state) {
    Decoder d;
    PackAssembler p;
    out.clear();
    for (const std::uint8_t b : bytes) p.push(d.push(b), out);
    p.finish(out);
    benchmark::DoNotOptimize(out.data());
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations()) * static_cast<std::int64_t>(bytes.size()));
}
BENCHMARK(BM_DecoderAndPacks)->Arg(0)->Arg(10);

void BM_EncodePack(benchmark::State& state) {
  std::int32_t v[kAddressCount] = {};
  std::uint8_t out[kPackBytes];
  for (auto _ : state) {
    v[0] = (v[0] + 1) & 1023;
    benchmark::DoNotOptimize(encode_pack(v, out));
    benchmark::ClobberMemory();
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations()) * kPackBytes);
}
BENCHMARK(BM_EncodePack);

void BM_EncodePack_Crc7(benchmark::State& state) {
  std::int32_t v[kAddressCount] = {};
  std::uint8_t out[kMaxPackBytes];
  for (auto _ : state) {
    v[0] = (v[0] + 1) & 1023;
    benchmark::DoNotOptimize(encode_pack(v, DownlinkCheck::kCrc7, out));
    benchmark::ClobberMemory();
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations()) * kMaxPackBytes);
}
BENCHMARK(BM_EncodePack_Crc7);

}  // namespace

BENCHMARK_MAIN();
