#pragma once
// Test streams: random pack values in each address's format, encoded in downlink order, with the
// ground truth of where every frame sits.

#include <array>
#include <cstdint>
#include <random>
#include <stdexcept>
#include <vector>

#include "quadnav/telemetry/decoder.hpp"
#include "quadnav/telemetry/downlink_encoder.hpp"

namespace quadnav::telemetry::test {

using PackValues = std::array<std::int32_t, kAddressCount>;

inline PackValues random_pack(std::mt19937_64& rng) {
  PackValues v{};
  for (std::uint8_t a = 0; a < kAddressCount; ++a) {
    const DataFormat f = address_format(a);
    std::uniform_int_distribution<std::int32_t> u(format_min(f), format_max(f));
    v[a] = u(rng);
  }
  return v;
}

struct TruthFrame {
  std::uint64_t offset;  // of the header byte in the clean stream
  std::uint64_t pack;
  std::uint8_t address;
  std::int32_t value;
};

struct Stream {
  std::vector<std::uint8_t> bytes;
  std::vector<TruthFrame> frames;
  std::vector<PackValues> packs;
};

inline Stream make_stream(std::size_t n_packs, std::uint64_t seed, DownlinkCheck check = DownlinkCheck::kNone) {
  std::mt19937_64 rng(seed);
  Stream s;
  const std::size_t pack = pack_bytes(check), frame = frame_bytes(check);
  s.bytes.resize(n_packs * pack);
  for (std::size_t k = 0; k < n_packs; ++k) {
    s.packs.push_back(random_pack(rng));
    std::uint8_t* out = s.bytes.data() + k * pack;
    if (encode_pack(s.packs.back().data(), check, out) != EncodeStatus::kOk) throw std::logic_error("encode_pack");
    for (std::uint8_t slot = 0; slot < kPackFrames; ++slot) {
      const std::uint8_t a = kDownlinkOrder[slot];
      s.frames.push_back({k * pack + slot * frame, k, a, s.packs.back()[a]});
    }
  }
  return s;
}

/// Every result of decoding `bytes` (including finish()).
inline std::vector<DecodeResult> decode_all(const std::vector<std::uint8_t>& bytes, Decoder* used = nullptr) {
  Decoder local;
  Decoder& d = used != nullptr ? *used : local;
  std::vector<DecodeResult> out;
  out.reserve(bytes.size() + 1);
  for (const std::uint8_t b : bytes) out.push_back(d.push(b));
  out.push_back(d.finish());
  return out;
}

inline std::vector<DecodeResult> ok_frames(const std::vector<DecodeResult>& results) {
  std::vector<DecodeResult> out;
  for (const DecodeResult& r : results) {
    if (r.ok()) out.push_back(r);
  }
  return out;
}

}  // namespace quadnav::telemetry::test
