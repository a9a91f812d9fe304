#include "quadnav/sensors/random.hpp"

namespace quadnav::sensors {

Generator make_generator(std::uint64_t seed, std::uint64_t index) {
  return Generator(stream_seed(seed, index));
}

}  // namespace quadnav::sensors
