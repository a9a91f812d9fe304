#pragma once
// Errors in what a user gave us (files, keys, values). The command-line program turns an
// InputError into a message on stderr and exit code 2; internal invariants use assert.

#include <cstddef>
#include <stdexcept>
#include <string>

namespace quadnav::io {

class InputError : public std::runtime_error {
 public:
  /// file may be empty (e.g. a command-line value); line is 1-based, 0 when unknown.
  InputError(std::string file, std::size_t line, std::string key, const std::string& what);

  const std::string& file() const { return file_; }
  std::size_t line() const { return line_; }
  const std::string& key() const { return key_; }

 private:
  std::string file_;
  std::size_t line_;
  std::string key_;
};

}  // namespace quadnav::io
