// libFuzzer target: arbitrary text -> sim::load_scenario_string. io::InputError (naming the
// file, line and key) is the expected answer to a bad file; anything else (a bare
// std::invalid_argument, which the program would report as an internal error, another exception,
// a crash, a sanitizer report, a hang) is a finding. A scenario that loads must pass validate().

#include <cstddef>
#include <cstdint>
#include <exception>
#include <stdexcept>
#include <string>

#include "fuzz_check.hpp"
#include "quadnav/io/error.hpp"
#include "quadnav/sim/scenario.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  quadnav::sim::Scenario s;
  try {
    s = quadnav::sim::load_scenario_string(text, "fuzz.yaml");
  } catch (const quadnav::io::InputError&) {
    return 0;
  } catch (const std::exception& e) {
    quadnav::fuzz::unexpected_exception("std::exception (load_scenario_string)", e.what());
  }
  try {
    quadnav::sim::validate(s);
  } catch (const std::exception& e) {
    quadnav::fuzz::unexpected_exception("loaded scenario fails validate()", e.what());
  }
  QUADNAV_FUZZ_CHECK(s.duration_s > 0.0 && s.source == "fuzz.yaml");
  return 0;
}
