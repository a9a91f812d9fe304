#pragma once
// The two kinds of error (docs/reliability.md, "Input errors"), as Drake separates
// DRAKE_THROW_UNLESS (the caller's input) from DRAKE_DEMAND (the library's own invariant):
//
//   io::InputError     what a user gave us (a file, a key, a value, a command-line option) is
//                      wrong. It names the file, the line and the key; the command-line program
//                      prints it and exits with code 2. Thrown at the edge, before any output.
//   QUADNAV_DEMAND     an internal invariant: if it fails, quadnav has a bug, not its input. It
//                      throws io::InternalError naming the source line and the condition; the
//                      program exits with code 1. Always on (Release too): a broken invariant
//                      must never write a silently wrong output.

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

/// A failed QUADNAV_DEMAND: a bug in quadnav (exit code 1), never a user's mistake.
class InternalError : public std::logic_error {
 public:
  InternalError(const char* source_file, int source_line, const char* condition, const std::string& what);
};

}  // namespace quadnav::io

/// Throws io::InternalError when `condition` is false; `what` says what broke (a std::string or
/// a C string). Use for invariants the code guarantees, never for checking input: a bad input
/// must be an io::InputError at the edge (with file, line and key).
#define QUADNAV_DEMAND(condition, what)                                        \
  do {                                                                         \
    if (!(condition)) {                                                        \
      throw ::quadnav::io::InternalError(__FILE__, __LINE__, #condition, what); \
    }                                                                          \
  } while (false)
