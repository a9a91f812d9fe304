#pragma once
// Seeded random streams of the sensor models: one generator per stream, seeded from the suite's
// seed. The samplers drawn from them (math::uniform01, math::standard_normal) are math's
// (statistics.hpp), specified bit for bit.

#include <cstdint>
#include <random>

#include "quadnav/math/statistics.hpp"

namespace quadnav::sensors {

using Generator = std::mt19937_64;

/// splitmix64 (Steele, Lea, Flood 2014): one step of the mixing function, used to derive
/// well-separated seeds from one suite seed.
constexpr std::uint64_t splitmix64(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

/// Seed of stream `index` of a suite seeded with `seed`: splitmix64(splitmix64(seed) + index).
/// The inner hash matters: with splitmix64(seed + index), stream 1 of seed s would equal stream 0
/// of seed s + 1, and Monte Carlo runs seeded 0, 1, 2, ... would share noise.
constexpr std::uint64_t stream_seed(std::uint64_t seed, std::uint64_t index) {
  return splitmix64(splitmix64(seed) + index);
}

/// The generator of stream `index`: mt19937_64(stream_seed(seed, index)).
Generator make_generator(std::uint64_t seed, std::uint64_t index);

}  // namespace quadnav::sensors
