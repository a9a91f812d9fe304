#pragma once
// A broken invariant in a fuzz target: print it and abort, so libFuzzer saves the input as a crash.

#include <cstdio>
#include <cstdlib>

#define QUADNAV_FUZZ_CHECK(cond)                                                         \
  do {                                                                                   \
    if (!(cond)) {                                                                       \
      std::fprintf(stderr, "%s:%d: invariant failed: %s\n", __FILE__, __LINE__, #cond);  \
      std::abort();                                                                      \
    }                                                                                    \
  } while (false)

namespace quadnav::fuzz {

/// An exception a target did not expect: report its type and message, then abort.
[[noreturn]] inline void unexpected_exception(const char* type, const char* what) {
  std::fprintf(stderr, "unexpected exception %s: %s\n", type, what);
  std::abort();
}

}  // namespace quadnav::fuzz
