#include <teleop/core/clock_sync.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

namespace teleop::core {

namespace {

constexpr double kMaxTime = 1e4;  // s: above it a time is a typo.

bool InRange(std::int64_t t) noexcept {
  return t >= -kClockSyncMaxStampNs && t <= kClockSyncMaxStampNs;
}

double Ns(double seconds) noexcept { return seconds * 1e9; }

}  // namespace

ProblemList ClockSyncParams::Validate() const {
  ProblemList p;
  p.Require(window >= 1 && window <= kClockSyncMaxWindow, "window",
            "an integer in [1, " + std::to_string(kClockSyncMaxWindow) + "] samples",
            static_cast<double>(window));
  auto time = [&p](double v, const char* key, bool zero_ok) {
    const bool ok = std::isfinite(v) && (zero_ok ? v >= 0.0 : v > 0.0) && v <= kMaxTime;
    p.Require(ok, key, zero_ok ? "a time in [0, 10000] s" : "a time in (0, 10000] s", v);
  };
  time(smoothing_time, "smoothing_time", true);
  time(step_threshold, "step_threshold", false);
  time(max_round_trip, "max_round_trip", false);
  time(max_age, "max_age", false);
  p.Require(std::isfinite(drift_rate) && drift_rate >= 0.0 && drift_rate <= 0.01, "drift_rate",
            "a rate in [0, 0.01] s/s", drift_rate);
  return p;
}

void ResetClockSync(ClockSyncState& state) noexcept {
  const ClockSyncCounters counters = state.counters;
  state = ClockSyncState{};
  state.counters = counters;  // Counters run since start.
}

ClockSampleVerdict StepClockSync(const ClockSyncParams& params, ClockSyncState& s,
                                 const ClockSample& x) noexcept {
  ClockSyncCounters& c = s.counters;
  if (x.t1_ns == 0 || x.t2_ns == 0 || x.t3_ns == 0 || x.t4_ns == 0) {
    ++c.missing;
    return ClockSampleVerdict::kMissing;
  }
  if (!InRange(x.t1_ns) || !InRange(x.t2_ns) || !InRange(x.t3_ns) || !InRange(x.t4_ns)) {
    ++c.out_of_range;
    return ClockSampleVerdict::kOutOfRange;
  }
  // In range: every difference below fits in int64 (|t| <= 2^60).
  const std::int64_t own = x.t4_ns - x.t1_ns;   // Whole exchange, own clock.
  const std::int64_t peer = x.t3_ns - x.t2_ns;  // Peer's processing, peer's clock.
  if (own < 0 || peer < 0) {
    ++c.not_causal;
    return ClockSampleVerdict::kNotCausal;
  }
  const std::int64_t delay = own - peer;
  if (delay < 0) {
    ++c.negative_delay;
    return ClockSampleVerdict::kNegativeDelay;
  }
  if (static_cast<double>(delay) > Ns(params.max_round_trip)) {
    ++c.too_slow;
    return ClockSampleVerdict::kTooSlow;
  }
  if (s.count > 0 && x.t4_ns < s.last_t4_ns) {
    ++c.out_of_order;
    return ClockSampleVerdict::kOutOfOrder;
  }
  // theta_i = ((t2 - t1) + (t3 - t4)) / 2, each half exact in double up to 2^53 ns.
  const double offset =
      0.5 * static_cast<double>(x.t2_ns - x.t1_ns) + 0.5 * static_cast<double>(x.t3_ns - x.t4_ns);
  const int window = params.window < 1                     ? 1
                     : params.window > kClockSyncMaxWindow ? kClockSyncMaxWindow
                                                           : params.window;
  if (s.count > window) s.count = window;  // Window shrunk between calls: keep the newest.
  const auto i = static_cast<std::size_t>(s.next);
  s.offset_ns[i] = offset;
  s.delay_ns[i] = static_cast<double>(delay);
  s.t4_ns[i] = x.t4_ns;
  s.next = (s.next + 1) % window;
  if (s.count < window) ++s.count;
  const std::int64_t previous_t4 = s.last_t4_ns;
  const bool first = s.chosen < 0;
  s.last_t4_ns = x.t4_ns;
  ++c.accepted;

  // Clock filter: the minimum round trip of the window (the newest wins a tie).
  int best = -1;
  for (int k = 0; k < s.count; ++k) {
    // Newest first: k = 0 is the sample just entered.
    const int j = ((s.next - 1 - k) % window + window) % window;
    if (best < 0 ||
        s.delay_ns[static_cast<std::size_t>(j)] < s.delay_ns[static_cast<std::size_t>(best)]) {
      best = j;
    }
  }
  s.chosen = best;
  const double chosen = s.offset_ns[static_cast<std::size_t>(best)];

  // Slow filter: first order towards the chosen offset; a step is taken at once.
  if (first || std::abs(chosen - s.filtered_offset_ns) > Ns(params.step_threshold)) {
    if (!first) ++c.steps;
    s.filtered_offset_ns = chosen;
  } else if (params.smoothing_time <= 0.0) {
    s.filtered_offset_ns = chosen;
  } else {
    const double dt = static_cast<double>(x.t4_ns - previous_t4) * 1e-9;
    const double alpha = 1.0 - std::exp(-dt / params.smoothing_time);
    s.filtered_offset_ns += alpha * (chosen - s.filtered_offset_ns);
  }
  return ClockSampleVerdict::kAccepted;
}

ClockEstimate EstimateClock(const ClockSyncParams& params, const ClockSyncState& s,
                            std::int64_t now_ns) noexcept {
  ClockEstimate e;
  if (s.chosen < 0 || s.count == 0 || !InRange(now_ns)) return e;
  if (static_cast<double>(now_ns - s.last_t4_ns) > Ns(params.max_age)) return e;
  const auto c = static_cast<std::size_t>(s.chosen);
  const double age = std::max(0.0, static_cast<double>(now_ns - s.t4_ns[c]));
  const double bound = 0.5 * s.delay_ns[c] + std::abs(s.filtered_offset_ns - s.offset_ns[c]) +
                       params.drift_rate * age;
  e.valid = true;
  e.offset_ns = std::llround(s.filtered_offset_ns);
  e.delay_ns = std::llround(0.5 * s.delay_ns[c]);
  // Rounded up, plus the rounding of the offset itself.
  e.uncertainty_ns = static_cast<std::int64_t>(std::ceil(bound)) + 1;
  return e;
}

AgeBounds PeerStampAge(const ClockEstimate& e, std::int64_t peer_stamp_ns,
                       std::int64_t now_ns) noexcept {
  constexpr AgeBounds kUnknown{std::numeric_limits<std::int64_t>::min(),
                               std::numeric_limits<std::int64_t>::max()};
  // Offsets and uncertainties come from the wire: any value. In range, the sums below stay
  // within 4 * 2^60 < 2^63.
  if (!e.valid || !InRange(peer_stamp_ns) || !InRange(now_ns) || !InRange(e.offset_ns) ||
      e.uncertainty_ns < 0 || e.uncertainty_ns > kClockSyncMaxStampNs) {
    return kUnknown;
  }
  const std::int64_t age = now_ns - peer_stamp_ns + e.offset_ns;
  return {age - e.uncertainty_ns, age + e.uncertainty_ns};
}

}  // namespace teleop::core
