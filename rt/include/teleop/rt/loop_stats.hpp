#pragma once
// Measurement of a 1 kHz loop for `teleop bench`: round trips matched by sequence number, wake-up
// lateness, lost samples. Everything is sized at set-up (Reserve); Add/OnPublish/OnAnswer are
// O(1), allocation-free and lock-free, called from the loop thread only. Percentiles are computed
// after the loop (Summarise sorts a copy) and written as JSON (WriteJson), never in the loop.
// Used by master_node (--stats-json) and bench/raw_pingpong, so both measure the same way.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

namespace teleop::bench {

/// Percentiles of a set of durations, ns (nearest rank). Empty: count 0, the rest 0.
struct LatencySummary {
  std::uint64_t count = 0;  ///< Samples added (also those beyond the capacity).
  std::uint64_t kept = 0;   ///< Samples the percentiles are computed from (<= capacity).
  std::int64_t min = 0, p50 = 0, p90 = 0, p99 = 0, p999 = 0, max = 0;
  double mean = 0.0;
};

/// Fixed-capacity sample store. Samples beyond the capacity count in `count` and `max` only.
class LatencyRecorder {
 public:
  LatencyRecorder() = default;
  /// Set-up only: allocates room for `capacity` samples.
  void Reserve(std::size_t capacity) { samples_.assign(capacity, 0); }
  void Add(std::int64_t ns) noexcept {
    if (count_ < samples_.size()) samples_[count_] = ns;
    ++count_;
    max_ = std::max(max_, ns);
  }
  std::uint64_t count() const noexcept { return count_; }
  void Clear() noexcept {
    count_ = 0;
    max_ = std::numeric_limits<std::int64_t>::min();
  }

  /// After the loop: sorts a copy of the kept samples.
  LatencySummary Summarise() const {
    LatencySummary s;
    s.count = count_;
    const std::size_t n = std::min<std::size_t>(count_, samples_.size());
    s.kept = n;
    if (n == 0) return s;
    std::vector<std::int64_t> sorted(samples_.begin(), samples_.begin() + static_cast<long>(n));
    std::sort(sorted.begin(), sorted.end());
    auto rank = [&](double p) {
      // Nearest rank: the smallest sample with at least p % of the samples at or below it.
      // (The epsilon keeps 99.9 % of 1000 at rank 999 despite rounding in p / 100 * n.)
      const double r = std::ceil(p * static_cast<double>(n) / 100.0 - 1e-9);
      const std::size_t i = r < 1.0 ? 0 : static_cast<std::size_t>(r) - 1;
      return sorted[std::min(i, n - 1)];
    };
    s.min = sorted.front();
    s.p50 = rank(50.0);
    s.p90 = rank(90.0);
    s.p99 = rank(99.0);
    s.p999 = rank(99.9);
    s.max = std::max(max_, sorted.back());
    double sum = 0.0;
    for (std::int64_t v : sorted) sum += static_cast<double>(v);
    s.mean = sum / static_cast<double>(n);
    return s;
  }

 private:
  std::vector<std::int64_t> samples_;
  std::uint64_t count_ = 0;
  std::int64_t max_ = std::numeric_limits<std::int64_t>::min();
};

/// Round trips of a publish/answer loop matched by sequence number: the loop calls OnPublish(seq,
/// t) right before writing sample `seq` and OnAnswer(seq, t_arrival) for each answer (t_arrival
/// stamped in the DDS callback). A published sample of the measured window with no answer is
/// lost; an answer later than kRing samples counts as lost too.
class RoundTripTracker {
 public:
  static constexpr std::size_t kRing = 1024;  ///< > the answers in flight (1 s at 1 kHz).

  void Reserve(std::size_t capacity) { round_trips_.Reserve(capacity); }
  /// `measured`: the sample belongs to the measured window (its answer is expected).
  void OnPublish(std::uint64_t seq, std::int64_t publish_ns, bool measured) noexcept {
    Slot& slot = ring_[seq & (kRing - 1)];
    if (slot.seq != 0 && slot.measured && !slot.answered) ++lost_;
    slot.seq = seq;
    slot.publish_ns = publish_ns;
    slot.measured = measured;
    slot.answered = false;
    if (measured) ++measured_;
  }
  /// Returns true when `seq` matched a measured, not yet answered sample.
  bool OnAnswer(std::uint64_t seq, std::int64_t arrival_ns) noexcept {
    Slot& slot = ring_[seq & (kRing - 1)];
    if (slot.seq != seq || slot.answered) {
      if (slot.seq == seq) ++duplicates_;
      return false;
    }
    slot.answered = true;
    if (!slot.measured) return false;
    round_trips_.Add(arrival_ns - slot.publish_ns);
    return true;
  }
  /// After the loop (and a drain period): measured samples still unanswered are lost.
  void Finish() noexcept {
    for (Slot& slot : ring_) {
      if (slot.seq != 0 && slot.measured && !slot.answered) ++lost_;
      slot.measured = false;
    }
  }
  /// The publish time of sample `seq` while it is in the ring, else -1.
  std::int64_t PublishNs(std::uint64_t seq) const noexcept {
    const Slot& slot = ring_[seq & (kRing - 1)];
    return slot.seq == seq ? slot.publish_ns : -1;
  }
  std::uint64_t measured() const noexcept { return measured_; }
  std::uint64_t lost() const noexcept { return lost_; }
  std::uint64_t duplicates() const noexcept { return duplicates_; }
  const LatencyRecorder& round_trips() const noexcept { return round_trips_; }

 private:
  struct Slot {
    std::uint64_t seq = 0;
    std::int64_t publish_ns = 0;
    bool measured = false;
    bool answered = false;
  };
  std::array<Slot, kRing> ring_{};
  LatencyRecorder round_trips_;
  std::uint64_t measured_ = 0, lost_ = 0, duplicates_ = 0;
};

/// Wake-up regularity of a loop on absolute deadlines: lateness = wake-up - deadline, and the
/// cycles that started a whole period (or more) late, i.e. missed their period.
class WakeupTracker {
 public:
  void Reserve(std::size_t capacity) { lateness_.Reserve(capacity); }
  void Add(std::int64_t lateness_ns, std::int64_t period_ns) noexcept {
    lateness_.Add(lateness_ns);
    if (lateness_ns >= period_ns) {
      ++late_cycles_;
      missed_periods_ += static_cast<std::uint64_t>(lateness_ns / period_ns);
    }
  }
  const LatencyRecorder& lateness() const noexcept { return lateness_; }
  /// Cycles that woke >= 1 period late.
  std::uint64_t late_cycles() const noexcept { return late_cycles_; }
  /// Sum over cycles of floor(lateness / period): deadlines that passed without a wake-up.
  std::uint64_t missed_periods() const noexcept { return missed_periods_; }

 private:
  LatencyRecorder lateness_;
  std::uint64_t late_cycles_ = 0, missed_periods_ = 0;
};

/// Where the time of one round trip goes (docs/benchmarks.md "Where the time goes"), per answered
/// measured sample, from the stamps the messages carry and the measurer's own:
///   own_step      wake of the measurer's cycle -> its write (MasterState.stamp_ns -> publish);
///   out           write -> the responder's wake (ForceCommand.master_receive_ns);
///   responder     the responder's wake -> its write (ForceCommand.stamp_ns);
///   back          the responder's write -> arrival in the measurer's DDS callback;
///   pickup        arrival -> the measurer's loop takes it (its next wake).
/// The measured round trip is out + responder + back. One clock (one host) assumed: a stage
/// outside [0, 1 s] (clocks in different time namespaces) is not recorded.
class StageTracker {
 public:
  static constexpr int kStages = 5;
  static constexpr const char* kNames[kStages] = {"own_step", "out", "responder", "back", "pickup"};
  void Reserve(std::size_t capacity) {
    for (auto& r : stages_) r.Reserve(capacity);
  }
  /// All stamps CLOCK_MONOTONIC ns; a stamp <= 0 leaves its stages out.
  void Add(std::int64_t wake_ns, std::int64_t publish_ns, std::int64_t responder_wake_ns,
           std::int64_t responder_write_ns, std::int64_t arrival_ns,
           std::int64_t pickup_ns) noexcept {
    const std::int64_t t[6] = {wake_ns,    publish_ns, responder_wake_ns, responder_write_ns,
                               arrival_ns, pickup_ns};
    for (int i = 0; i < kStages; ++i) {
      if (t[i] <= 0 || t[i + 1] <= 0) continue;
      const std::int64_t d = t[i + 1] - t[i];
      if (d >= 0 && d <= 1'000'000'000) stages_[i].Add(d);
    }
  }
  const LatencyRecorder& stage(int i) const noexcept { return stages_[i]; }

 private:
  std::array<LatencyRecorder, kStages> stages_;
};

/// `"name": {"count": .., "p50_ns": .., ...}` (no trailing comma).
inline std::string SummaryJson(const std::string& name, const LatencySummary& s) {
  auto num = [](double v) {
    if (!std::isfinite(v)) return std::string("null");
    return std::to_string(v);
  };
  return "\"" + name + "\": {\"count\": " + std::to_string(s.count) +
         ", \"kept\": " + std::to_string(s.kept) + ", \"min_ns\": " + std::to_string(s.min) +
         ", \"p50_ns\": " + std::to_string(s.p50) + ", \"p90_ns\": " + std::to_string(s.p90) +
         ", \"p99_ns\": " + std::to_string(s.p99) + ", \"p999_ns\": " + std::to_string(s.p999) +
         ", \"max_ns\": " + std::to_string(s.max) + ", \"mean_ns\": " + num(s.mean) + "}";
}

/// What a measured loop reports at exit (master_node --stats-json, raw_pingpong).
struct LoopReport {
  std::string program;       ///< "master_node" or "raw_pingpong".
  bool complete = false;     ///< The requested cycles were measured.
  std::uint64_t cycles = 0;  ///< Measured cycles.
  double rate_hz = 0.0;
  std::uint64_t overruns = 0;  ///< Deadlines skipped after a stall of > 5 periods.
  std::int64_t cpu_ns = 0;     ///< CLOCK_THREAD_CPUTIME_ID of the loop thread over the window.
  std::int64_t wall_ns = 0;    ///< Wall time of the measured window.
  long long loop_allocations =
      -1;  ///< Heap allocations of the loop thread in the window (-1: not counted).
};

/// Writes the report; false when the file cannot be written.
inline bool WriteJson(const std::string& path, const LoopReport& r, const RoundTripTracker& rt,
                      const WakeupTracker& wake, const StageTracker* stages = nullptr) {
  std::ofstream out(path);
  if (!out) return false;
  out << "{\n  \"program\": \"" << r.program
      << "\",\n  \"complete\": " << (r.complete ? "true" : "false")
      << ",\n  \"cycles\": " << r.cycles << ",\n  \"rate_hz\": " << r.rate_hz
      << ",\n  \"overruns\": " << r.overruns << ",\n  \"measured_samples\": " << rt.measured()
      << ",\n  \"lost_samples\": " << rt.lost() << ",\n  \"duplicate_answers\": " << rt.duplicates()
      << ",\n  \"late_cycles\": " << wake.late_cycles()
      << ",\n  \"missed_periods\": " << wake.missed_periods()
      << ",\n  \"loop_cpu_ns\": " << r.cpu_ns << ",\n  \"wall_ns\": " << r.wall_ns
      << ",\n  \"loop_allocations\": " << r.loop_allocations << ",\n  "
      << SummaryJson("round_trip", rt.round_trips().Summarise()) << ",\n  "
      << SummaryJson("wakeup_lateness", wake.lateness().Summarise());
  if (stages != nullptr) {
    out << ",\n  \"stages\": {";
    for (int i = 0; i < StageTracker::kStages; ++i) {
      out << (i ? ",\n    " : "\n    ")
          << SummaryJson(StageTracker::kNames[i], stages->stage(i).Summarise());
    }
    out << "\n  }";
  }
  out << "\n}\n";
  return static_cast<bool>(out);
}

}  // namespace teleop::bench
