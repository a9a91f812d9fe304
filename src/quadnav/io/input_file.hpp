#pragma once
// Reading a user's input file whole, with limits (docs/reliability.md, "Input limits"): a
// directory, a file too large for its kind, binary data or an endless line is an InputError
// naming the file (and the line), found before the file is held in memory. `quadnav estimate
// /dev/zero` stops at its first byte instead of reading until memory runs out.

#include <cstddef>
#include <cstdint>
#include <string>

namespace quadnav::io {

struct InputLimits {
  const char* kind;                // "CSV file", "YAML file": named in the message
  std::uint64_t max_bytes;         // larger files are refused before they are read
  std::size_t max_line_bytes;      // a longer line is refused (0: no line limit)
  bool text{true};                 // a NUL byte is refused (binary data)
};

inline constexpr std::uint64_t kMiB = 1024ull * 1024ull;

/// sensors.csv, truth.csv, reference.csv, raw.csv, fit pairs: 1 GiB (about 5 million rows of a
/// sensors.csv, 8 hours at 170 rows/s; the table in memory takes about as much again), lines of
/// at most 64 KiB (a sensors.csv row is < 400 bytes).
inline constexpr InputLimits kCsvLimits{"CSV file", 1024 * kMiB, 64 * 1024, true};
/// Scenario, estimate, calibration, sweep configs and log metadata: 1 MiB (the templates are
/// < 20 KiB), lines of at most 64 KiB.
inline constexpr InputLimits kYamlLimits{"YAML file", kMiB, 64 * 1024, true};
/// A downlink byte stream (raw.bin; decoded as it is read): 1 GiB, about 50 hours at 6 kB/s.
inline constexpr InputLimits kRawBinLimits{"raw byte stream", 1024 * kMiB, 0, false};

/// Throws InputError(path) if `path` does not exist, is a directory, or is a regular file larger
/// than `limits.max_bytes`. Devices and pipes pass (their size is checked while reading).
void check_input_file(const std::string& path, const InputLimits& limits);

/// The whole file, after check_input_file and with the limits applied while reading (so a pipe
/// or a device such as /dev/zero is refused as soon as it breaks one). Throws InputError.
std::string read_input_file(const std::string& path, const InputLimits& limits);

/// "1 GiB", "1 MiB", "64 KiB", or a byte count: for messages.
std::string describe_bytes(std::uint64_t bytes);

}  // namespace quadnav::io
