#include "quadnav/io/input_file.hpp"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <memory>
#include <system_error>
#include <vector>

#include "quadnav/io/error.hpp"

namespace quadnav::io {
namespace {

namespace fs = std::filesystem;

struct FileCloser {
  void operator()(std::FILE* f) const { std::fclose(f); }
};

std::string too_large(const InputLimits& limits) {
  return "larger than " + describe_bytes(limits.max_bytes) + ", the limit for a " + limits.kind +
         " (docs/reliability.md, \"Input limits\")";
}

}  // namespace

std::string describe_bytes(std::uint64_t bytes) {
  if (bytes >= kMiB * 1024 && bytes % (kMiB * 1024) == 0) return std::to_string(bytes / (kMiB * 1024)) + " GiB";
  if (bytes >= kMiB && bytes % kMiB == 0) return std::to_string(bytes / kMiB) + " MiB";
  if (bytes >= 1024 && bytes % 1024 == 0) return std::to_string(bytes / 1024) + " KiB";
  return std::to_string(bytes) + " bytes";
}

void check_input_file(const std::string& path, const InputLimits& limits) {
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  if (ec || !fs::exists(st)) {
    throw InputError(path, 0, "", "cannot open the file: " + (ec ? ec.message() : std::string("no such file")));
  }
  if (fs::is_directory(st)) throw InputError(path, 0, "", "is a directory, not a file");
  if (fs::is_regular_file(st)) {
    const std::uintmax_t size = fs::file_size(path, ec);
    if (!ec && size > limits.max_bytes) throw InputError(path, 0, "", too_large(limits));
  }
}

std::string read_input_file(const std::string& path, const InputLimits& limits) {
  check_input_file(path, limits);
  const std::unique_ptr<std::FILE, FileCloser> f(std::fopen(path.c_str(), "rb"));
  if (!f) throw InputError(path, 0, "", std::string("cannot open the file: ") + std::strerror(errno));
  std::string text;
  std::vector<char> buf(64 * 1024);
  std::size_t line = 1;
  std::size_t line_bytes = 0;
  for (;;) {
    const std::size_t got = std::fread(buf.data(), 1, buf.size(), f.get());
    if (got == 0) break;
    if (text.size() + got > limits.max_bytes) throw InputError(path, 0, "", too_large(limits));
    for (std::size_t i = 0; i < got; ++i) {
      const char c = buf[i];
      if (c == '\n') {
        ++line;
        line_bytes = 0;
        continue;
      }
      if (limits.text && c == '\0') {
        throw InputError(path, line, "",
                         "binary data (a NUL byte at byte " + std::to_string(text.size() + i) + "): not a " + limits.kind);
      }
      if (limits.max_line_bytes > 0 && ++line_bytes > limits.max_line_bytes) {
        throw InputError(path, line, "",
                         "line longer than " + describe_bytes(limits.max_line_bytes) + ", the limit for a " +
                             limits.kind + " (docs/reliability.md, \"Input limits\")");
      }
    }
    text.append(buf.data(), got);
  }
  if (std::ferror(f.get())) throw InputError(path, 0, "", std::string("read failed: ") + std::strerror(errno));
  return text;
}

}  // namespace quadnav::io
