#pragma once
// ClockSync: the offset of a peer's clock from this node's clock, estimated in band from the
// stamps two streams already echo (an NTP-style four-timestamp exchange, RFC 5905 section 8),
// as a pure Params / State / Step (no clock of its own, no I/O, no allocation). docs/dds.md,
// "Clocks".
//
// One exchange, the own node "A" and its peer "B":
//   t1  A sends a message, stamped in A's clock;
//   t2  B receives it, in B's clock;
//   t3  B sends its answer (which echoes t1 and t2), stamped in B's clock;
//   t4  A receives the answer, in A's clock.
// With theta = clock_B - clock_A (the offset) and one-way delays d_AB, d_BA >= 0:
//   offset sample  theta_i = ((t2 - t1) + (t3 - t4)) / 2 = theta + (d_AB - d_BA) / 2,
//   round trip     delta_i = (t4 - t1) - (t3 - t2)       = d_AB + d_BA,
// so |theta_i - theta| <= delta_i / 2 whatever the asymmetry: the sample with the smallest round
// trip is the most accurate. The clock filter keeps the last `window` samples and chooses the one
// with the smallest round trip (NTP's clock filter); a slow filter (first order, time constant
// `smoothing_time`) smooths the chosen offsets; a chosen offset further than `step_threshold` from
// the filtered one is a clock step, taken at once.
//
// Stated accuracy (the uncertainty of ClockEstimate), for a true offset that drifts at most
// `drift_rate`:
//   |offset - theta(now)| <= delta_c / 2 + |offset - theta_c| + drift_rate (now - t4_c),
// the half round trip of the chosen sample c, the filter's spread from it, and the drift since.
// It holds for any one-way delays >= 0 (tests/core/clock_sync_test.cpp).

#include <teleop/core/types.hpp>

#include <array>
#include <cstdint>

namespace teleop::core {

/// Largest window of the clock filter, samples.
constexpr int kClockSyncMaxWindow = 64;
/// A stamp beyond +-2^60 ns (36 years) is not a CLOCK_MONOTONIC time: rejected, so every
/// difference of stamps computed here fits in int64.
constexpr std::int64_t kClockSyncMaxStampNs = std::int64_t{1} << 60;

/// One four-timestamp exchange (see the file comment), ns. 0 means "not known" (a peer that
/// received nothing yet sends t2 = 0).
struct ClockSample {
  std::int64_t t1_ns = 0;  ///< Own send stamp of the message answered, own clock.
  std::int64_t t2_ns = 0;  ///< Its reception by the peer, peer's clock.
  std::int64_t t3_ns = 0;  ///< The peer's send stamp of the answer, peer's clock.
  std::int64_t t4_ns = 0;  ///< The answer's reception, own clock.
};

struct ClockSyncParams {
  int window = 16;               ///< Samples of the minimum-delay clock filter, 1..64.
  double smoothing_time = 0.2;   ///< Time constant of the slow filter, s (0: none).
  double step_threshold = 1e-3;  ///< A chosen offset this far from the filtered one: a step, s.
  double max_round_trip = 1.0;   ///< Samples with a longer round trip are rejected, s.
  double max_age = 1.0;          ///< No accepted sample for this long: no estimate, s.
  double drift_rate = 1e-4;      ///< Bound of the clocks' relative rate error, s/s (100 ppm).
  ProblemList Validate() const;
};

/// Verdict on one sample; every rejection is counted by name.
enum class ClockSampleVerdict : std::uint8_t {
  kAccepted,
  kMissing,        ///< A stamp is 0 (not known yet).
  kOutOfRange,     ///< A stamp beyond +-kClockSyncMaxStampNs.
  kNotCausal,      ///< t4 < t1 or t3 < t2: an answer before its question in one clock.
  kNegativeDelay,  ///< Round trip < 0: the peer's processing exceeds the whole exchange.
  kTooSlow,        ///< Round trip above max_round_trip.
  kOutOfOrder,     ///< t4 before the previous accepted sample's t4 (the window is in time order).
};

struct ClockSyncCounters {
  std::uint64_t accepted = 0;
  std::uint32_t missing = 0, out_of_range = 0, not_causal = 0, negative_delay = 0, too_slow = 0,
                out_of_order = 0;
  std::uint32_t steps = 0;  ///< Clock steps taken (the filtered offset jumped to the chosen one).
};

struct ClockSyncState {
  // The clock filter: a ring of the last `window` accepted samples.
  std::array<double, kClockSyncMaxWindow> offset_ns{};  ///< theta_i, ns.
  std::array<double, kClockSyncMaxWindow> delay_ns{};   ///< delta_i, ns.
  std::array<std::int64_t, kClockSyncMaxWindow> t4_ns{};
  int count = 0;  ///< Samples in the ring (<= window).
  int next = 0;   ///< Ring index of the next sample.
  // The chosen sample and the slow filter.
  int chosen = -1;  ///< Ring index of the minimum-delay sample, -1: none.
  double filtered_offset_ns = 0.0;
  std::int64_t last_t4_ns = 0;  ///< Of the newest accepted sample.
  ClockSyncCounters counters;
};

/// The estimate at a given time of the own clock.
struct ClockEstimate {
  bool valid = false;               ///< An accepted sample within max_age.
  std::int64_t offset_ns = 0;       ///< Peer's clock minus own clock, ns.
  std::int64_t delay_ns = 0;        ///< One-way delay estimate: half the chosen round trip, ns.
  std::int64_t uncertainty_ns = 0;  ///< Bound of |offset_ns - true offset| (file comment), ns.
};

/// Forgets every sample (a new peer, e.g. a restarted process).
void ResetClockSync(ClockSyncState& state) noexcept;

/// Takes one exchange: validated (ClockSampleVerdict), entered into the window, the chosen sample
/// and the slow filter updated. Allocation-free; O(window).
ClockSampleVerdict StepClockSync(const ClockSyncParams& params, ClockSyncState& state,
                                 const ClockSample& sample) noexcept;

/// The estimate at `now_ns` (own clock): the uncertainty grows by drift_rate with the age of the
/// chosen sample; invalid without an accepted sample within max_age.
ClockEstimate EstimateClock(const ClockSyncParams& params, const ClockSyncState& state,
                            std::int64_t now_ns) noexcept;

/// Bounds of the age, in the own clock at `now_ns`, of a message stamped `peer_stamp_ns` in the
/// peer's clock, from an estimate: [now - (stamp - offset) - u, now - (stamp - offset) + u], ns.
/// A stamp out of range (or an invalid estimate) gives {INT64_MIN, INT64_MAX}: nothing known.
struct AgeBounds {
  std::int64_t lower_ns = 0;
  std::int64_t upper_ns = 0;
};
AgeBounds PeerStampAge(const ClockEstimate& estimate, std::int64_t peer_stamp_ns,
                       std::int64_t now_ns) noexcept;

/// The same estimate seen from the peer: offset negated (own clock minus peer's), delay and
/// uncertainty unchanged. The side that estimates sends its estimate; the peer inverts it.
inline ClockEstimate Inverted(ClockEstimate e) noexcept {
  e.offset_ns = -e.offset_ns;
  return e;
}

}  // namespace teleop::core
