// An int64 shadow of int32_t for the onboard overflow tests: the onboard templates are
// instantiated with it, every intermediate result is computed in 64 bits and checked against
// the int32 range. A result outside it is counted (overflow_count()), never wrapped.
#pragma once

#include <cstdint>
#include <limits>

namespace quadnav::onboard::test {

inline std::int64_t& overflow_counter() {
  static std::int64_t count = 0;
  return count;
}
inline std::int64_t overflow_count() { return overflow_counter(); }
inline void reset_overflow_count() { overflow_counter() = 0; }

class CheckedInt32 {
 public:
  CheckedInt32() = default;
  explicit CheckedInt32(std::int32_t v) : v_(v) {}

  static CheckedInt32 from64(std::int64_t v) {
    if (v < std::numeric_limits<std::int32_t>::min() ||
        v > std::numeric_limits<std::int32_t>::max()) {
      ++overflow_counter();
    }
    CheckedInt32 c;
    c.v_ = v;
    return c;
  }
  std::int64_t value() const { return v_; }
  explicit operator std::int32_t() const { return static_cast<std::int32_t>(from64(v_).v_); }

  friend CheckedInt32 operator+(CheckedInt32 a, CheckedInt32 b) { return from64(a.v_ + b.v_); }
  friend CheckedInt32 operator-(CheckedInt32 a, CheckedInt32 b) { return from64(a.v_ - b.v_); }
  friend CheckedInt32 operator*(CheckedInt32 a, CheckedInt32 b) { return from64(a.v_ * b.v_); }
  friend CheckedInt32 operator>>(CheckedInt32 a, int n) { return from64(a.v_ >> n); }
  CheckedInt32 operator-() const { return from64(-v_); }
  friend bool operator<(CheckedInt32 a, CheckedInt32 b) { return a.v_ < b.v_; }

 private:
  std::int64_t v_{0};
};

}  // namespace quadnav::onboard::test
