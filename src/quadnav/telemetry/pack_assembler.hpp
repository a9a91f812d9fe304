#pragma once
// Assembles decoded frames into one record per downlink pack (8-1, table 8-2: addresses 0..19,
// reset at 100.8065 Hz). The downlink has no pack counter, so the time of pack k is k / f_downlink,
// with k counted from the first pack of the stream; keeping k right through losses is this class's
// job.
//
// Where a pack starts: addresses rise within a pack, so an address at or below the previous one
// starts a new pack. In addition (use_byte_positions, the default), a clean stream is exactly
// 60 bytes a pack (80 with the check), so a frame's stream offset fixes its slot: between two
// frames, the byte distance d and address step da satisfy d - F da = P n (F = 3, P = 60; with the
// check F = 4, P = 80), with n the number of pack boundaries crossed. This
// counts packs lost entirely (n > 1) and exposes a header whose address was corrupted into another
// valid one (the protocol has no checksum). A frame that does not fit is held until the next frame
// says whether the stream really shifted (dropped/inserted bytes: the next frame fits the held one,
// which is accepted and counted as a realignment) or not (the held frame was a header corrupted into
// another address: dropped as out of place).

#include <array>
#include <cstdint>
#include <optional>
#include <vector>

#include "quadnav/telemetry/decoder.hpp"
#include "quadnav/telemetry/downlink_encoder.hpp"

namespace quadnav::telemetry {

/// Downlink rates a decoder accepts [Hz] (the thesis: 100.8065): inside them the time of any pack
/// of a stream of up to 2^40 bytes fits an int64 microsecond count and a t_s text. Outside, a
/// value is a mistake (1e-300 Hz once gave pack times of -2^63 us, printed as "-&.775808").
inline constexpr double kMinDownlinkRate_hz = 1.0;
inline constexpr double kMaxDownlinkRate_hz = 1e4;

struct PackConfig {
  double downlink_rate_hz{100.8065};  // 8-1, table 8-2 caption; [kMinDownlinkRate_hz, kMaxDownlinkRate_hz]
  bool use_byte_positions{true};      // false: pack boundaries from the address sequence only
  DownlinkCheck check{DownlinkCheck::kNone};  // the frame format: the thesis's, or with a CRC-7 a frame
};

/// One downlink pack. values[a] is meaningful only where has(a).
struct PackRecord {
  std::uint64_t pack_index{0};  // k, counted from the first pack of the stream
  std::int64_t time_us{0};      // round(k * 1e6 / f_downlink)
  double t_s{0.0};              // k / f_downlink
  std::array<std::int32_t, kAddressCount> values{};
  std::uint32_t present_mask{0};  // bit a set: address a arrived

  constexpr bool has(std::uint8_t address) const { return ((present_mask >> address) & 1U) != 0; }
  constexpr std::optional<std::int32_t> value(std::uint8_t address) const {
    return has(address) ? std::optional<std::int32_t>(values[address]) : std::nullopt;
  }
  static constexpr std::uint32_t kFullMask = (1U << kAddressCount) - 1U;
  constexpr bool complete() const { return present_mask == kFullMask; }
  int present_count() const;
  friend bool operator==(const PackRecord&, const PackRecord&) = default;
};

/// Identities (after finish()):
///   frames_in == frames_accepted + frames_out_of_place
///   frames_accepted == sum over records of present_count()
///   records == complete + partial;  records + lost == last pack_index + 1
struct PackCounters {
  std::uint64_t frames_in{0};
  std::uint64_t frames_accepted{0};
  std::uint64_t frames_out_of_place{0};  // dropped: address contradicts the frame's stream position
  std::uint64_t realignments{0};         // the stream's pack phase shifted (bytes dropped or inserted)
  std::uint64_t records{0};
  std::uint64_t complete{0};
  std::uint64_t partial{0};  // emitted with some addresses absent
  std::uint64_t lost{0};     // packs of which no frame arrived (inferred from the stream position)
  std::array<std::uint64_t, kAddressCount> missing{};  // per address, absences over all records
  friend bool operator==(const PackCounters&, const PackCounters&) = default;
};

/// Time of pack k of a downlink at downlink_rate_hz: round(k 1e6 / f) us. The one formula of the
/// decoder and of the simulated stream (hil::RawStream), so that both place a pack alike.
std::int64_t pack_time_us(double downlink_rate_hz, std::uint64_t k);

class PackAssembler {
 public:
  /// Throws std::invalid_argument if the rate is outside [kMinDownlinkRate_hz, kMaxDownlinkRate_hz].
  explicit PackAssembler(PackConfig config = {});

  /// Feeds one result of Decoder::push; only kFrameOk results are used, others are ignored.
  /// Appends to `out` every pack this completes or closes (complete packs leave at once).
  void push(const DecodeResult& frame, std::vector<PackRecord>& out);
  /// End of stream: settles a held frame and emits the open pack.
  void finish(std::vector<PackRecord>& out);

  const PackCounters& counters() const { return counters_; }
  const PackConfig& config() const { return config_; }

  /// Time of pack k.
  double pack_time_s(std::uint64_t k) const;
  std::int64_t pack_time_us(std::uint64_t k) const;

 private:
  struct Placed {
    std::uint8_t address;
    std::int32_t value;
    std::uint64_t offset;
  };
  // Whether `to` sits in a slot consistent with `from`; if so, *boundaries = packs crossed.
  bool fits(const Placed& from, const Placed& to, std::uint64_t* boundaries) const;
  // d - F da: the bytes between the two frames beyond their slots' distance within a pack.
  std::int64_t slip_bytes(const Placed& from, const Placed& to) const;
  // Pack boundaries crossed from `from` to `to` when their positions disagree (a shifted stream).
  std::uint64_t boundaries_after_shift(const Placed& from, const Placed& to) const;
  void accept(const Placed& p, std::uint64_t boundaries, std::vector<PackRecord>& out);
  void emit(std::vector<PackRecord>& out);

  PackConfig config_;
  PackCounters counters_{};
  bool anchored_{false};   // a frame has been accepted
  Placed last_{};          // the last accepted frame
  std::optional<Placed> held_;
  PackRecord current_{};
  bool current_open_{false};  // current_ has fields and has not been emitted
};

}  // namespace quadnav::telemetry
