#include "quadnav/io/error.hpp"

#include <sstream>

namespace quadnav::io {
namespace {

std::string compose(const std::string& file, std::size_t line, const std::string& key,
                    const std::string& what) {
  std::ostringstream s;  // (not operator+: GCC 12 warns falsely about it, PR 105329)
  if (!file.empty()) {
    s << file;
    if (line > 0) s << ':' << line;
    s << ": ";
  }
  if (!key.empty()) s << '\'' << key << "': ";
  s << what;
  return s.str();
}

std::string compose_internal(const char* source_file, int source_line, const char* condition, const std::string& what) {
  std::ostringstream s;
  s << what << " (" << source_file << ':' << source_line << ": " << condition << " failed)";
  return s.str();
}

}  // namespace

InputError::InputError(std::string file, std::size_t line, std::string key, const std::string& what)
    : std::runtime_error(compose(file, line, key, what)),
      file_(std::move(file)),
      line_(line),
      key_(std::move(key)) {}

InternalError::InternalError(const char* source_file, int source_line, const char* condition, const std::string& what)
    : std::logic_error(compose_internal(source_file, source_line, condition, what)) {}

}  // namespace quadnav::io
