#include "quadnav/sensors/random.hpp"

#include <cmath>

#include "quadnav/math/statistics.hpp"

namespace quadnav::sensors {

Generator make_generator(std::uint64_t seed, std::uint64_t index) {
  return Generator(stream_seed(seed, index));
}

double uniform01(Generator& gen) { return math::uniform01(gen); }

double standard_normal(Generator& gen) {
  for (;;) {
    const double x = 2.0 * uniform01(gen) - 1.0;
    const double y = 2.0 * uniform01(gen) - 1.0;
    const double s = x * x + y * y;
    if (s > 0.0 && s < 1.0) return x * std::sqrt(-2.0 * std::log(s) / s);
  }
}

}  // namespace quadnav::sensors
