// libFuzzer target: arbitrary text -> calibration::load_calibration_config_string (with and
// without require_every_key, chosen by the input's length). io::InputError (naming the
// file, line and key) is the expected answer to a bad file; anything else (a bare
// std::invalid_argument, which the program would report as an internal error, another exception,
// a crash, a sanitizer report, a hang) is a finding. A config that loads must pass validate().

#include <cstddef>
#include <cstdint>
#include <exception>
#include <stdexcept>
#include <string>

#include "fuzz_check.hpp"
#include "quadnav/calibration/calibration_config.hpp"
#include "quadnav/io/error.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  const bool require_every_key = (size % 7) == 0;
  quadnav::calibration::CalibrationConfig c;
  try {
    c = quadnav::calibration::load_calibration_config_string(text, "fuzz.yaml", require_every_key);
  } catch (const quadnav::io::InputError&) {
    return 0;
  } catch (const std::exception& e) {
    quadnav::fuzz::unexpected_exception("std::exception (load_calibration_config_string)", e.what());
  }
  try {
    quadnav::calibration::validate(c);
  } catch (const std::exception& e) {
    quadnav::fuzz::unexpected_exception("loaded calibration fails validate()", e.what());
  }
  return 0;
}
