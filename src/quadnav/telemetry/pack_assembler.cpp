#include "quadnav/telemetry/pack_assembler.hpp"

#include <bit>
#include <cassert>
#include <cmath>
#include <stdexcept>

namespace quadnav::telemetry {

int PackRecord::present_count() const { return std::popcount(present_mask); }

PackAssembler::PackAssembler(PackConfig config) : config_(config) {
  if (!(config_.downlink_rate_hz >= kMinDownlinkRate_hz && config_.downlink_rate_hz <= kMaxDownlinkRate_hz)) {
    throw std::invalid_argument("telemetry: downlink_rate_hz must lie in [1, 10000] Hz");
  }
}

double PackAssembler::pack_time_s(std::uint64_t k) const {
  return static_cast<double>(k) / config_.downlink_rate_hz;
}

std::int64_t pack_time_us(double downlink_rate_hz, std::uint64_t k) {
  return std::llround(static_cast<double>(k) * 1e6 / downlink_rate_hz);
}

std::int64_t PackAssembler::pack_time_us(std::uint64_t k) const { return telemetry::pack_time_us(config_.downlink_rate_hz, k); }

std::int64_t PackAssembler::slip_bytes(const Placed& from, const Placed& to) const {
  const std::int64_t d = static_cast<std::int64_t>(to.offset - from.offset);
  const std::int64_t da = static_cast<std::int64_t>(to.address) - static_cast<std::int64_t>(from.address);
  return d - static_cast<std::int64_t>(frame_bytes(config_.check)) * da;
}

bool PackAssembler::fits(const Placed& from, const Placed& to, std::uint64_t* boundaries) const {
  if (!config_.use_byte_positions) {
    *boundaries = to.address <= from.address ? 1 : 0;
    return true;
  }
  assert(to.offset > from.offset);
  // d - F da = P n for a frame in its own slot, n packs later (F = 3, P = 60 on the thesis format).
  const std::int64_t pack = pack_bytes(config_.check);
  const std::int64_t slip = slip_bytes(from, to);
  if (slip < 0 || slip % pack != 0) return false;
  *boundaries = static_cast<std::uint64_t>(slip / pack);
  return true;
}

std::uint64_t PackAssembler::boundaries_after_shift(const Placed& from, const Placed& to) const {
  const std::uint64_t by_sequence = to.address <= from.address ? 1 : 0;
  if (!config_.use_byte_positions) return by_sequence;
  // Nearest whole number of packs: tolerates up to P/2 - 1 bytes (29, or 39 with the check)
  // dropped or inserted in the gap.
  const std::int64_t pack = pack_bytes(config_.check);
  const std::int64_t slip = slip_bytes(from, to);
  const std::uint64_t by_bytes = slip <= 0 ? 0 : static_cast<std::uint64_t>((slip + pack / 2) / pack);
  return by_bytes > by_sequence ? by_bytes : by_sequence;
}

void PackAssembler::emit(std::vector<PackRecord>& out) {
  if (!current_open_) return;
  ++counters_.records;
  if (current_.complete()) {
    ++counters_.complete;
  } else {
    ++counters_.partial;
    for (std::uint8_t a = 0; a < kAddressCount; ++a) {
      if (!current_.has(a)) ++counters_.missing[a];
    }
  }
  out.push_back(current_);
  current_open_ = false;
}

void PackAssembler::accept(const Placed& p, std::uint64_t boundaries, std::vector<PackRecord>& out) {
  std::uint64_t k = 0;
  if (anchored_) {
    k = current_.pack_index;
    if (boundaries > 0) {
      emit(out);
      counters_.lost += boundaries - 1;
      k += boundaries;
    }
  }
  if (!anchored_ || boundaries > 0) {
    current_ = PackRecord{};
    current_.pack_index = k;
    current_.time_us = pack_time_us(k);
    current_.t_s = pack_time_s(k);
  }
  anchored_ = true;
  // Within a pack accepted addresses strictly rise (both fits() and the shift rule start a new
  // pack at an address <= the last one), so a slot is never written twice.
  assert(!current_.has(p.address));
  current_.values[p.address] = p.value;
  current_.present_mask |= 1U << p.address;
  current_open_ = true;
  last_ = p;
  ++counters_.frames_accepted;
  if (current_.complete()) emit(out);
}

void PackAssembler::push(const DecodeResult& frame, std::vector<PackRecord>& out) {
  if (!frame.ok()) return;
  ++counters_.frames_in;
  const Placed p{frame.address, frame.value, frame.offset};
  std::uint64_t n = 0;
  if (!config_.use_byte_positions) {
    if (anchored_) fits(last_, p, &n);
    accept(p, n, out);
    return;
  }
  if (held_) {
    const Placed h = *held_;
    held_.reset();
    if (fits(h, p, &n)) {
      // p confirms h: the stream shifted (or h is the first frame of the stream). p cannot also
      // fit last_: h would then fit last_ too and would not have been held.
      if (anchored_) {
        ++counters_.realignments;
        accept(h, boundaries_after_shift(last_, h), out);
      } else {
        accept(h, 0, out);
      }
      accept(p, n, out);
      return;
    }
    // Nothing after h agrees with it: a header corrupted into another valid address.
    ++counters_.frames_out_of_place;
  }
  if (anchored_ && fits(last_, p, &n)) {
    accept(p, n, out);
    return;
  }
  held_ = p;
}

void PackAssembler::finish(std::vector<PackRecord>& out) {
  if (held_) {
    // Nothing after it can confirm it; without an accepted frame nothing contradicts it either.
    if (anchored_) {
      ++counters_.frames_out_of_place;
    } else {
      accept(*held_, 0, out);
    }
    held_.reset();
  }
  emit(out);
}

}  // namespace quadnav::telemetry
