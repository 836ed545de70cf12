#pragma once
// LoopProbe: the optional measurement of a 1 kHz publish/answer loop for `teleop bench`
// (master_node --stats-json, bench/raw_pingpong), kept out of the production loop: the loop holds
// a null pointer when measurement is off and calls the probe at two points of a cycle:
//   1. at wake-up: OnWake(now, deadline), then OnAnswer(seq, arrival) for each answer taken;
//   2. right before writing its sample: OnPublish(seq, ready, overruns).
// Phases: waiting until `ready` (the loop is closed), `warmup_cycles`, `cycles` measured cycles
// (round trips publish -> matching answer, wake-up lateness, thread CPU time, allocations of the
// loop thread when bench/alloc_counter is preloaded), `drain_cycles` for the last answers, then
// Done(). Everything is sized in the constructor; the calls in the loop are O(1), allocation-free
// and lock-free. Finish() writes the JSON report after the loop.

#include <teleop/rt/loop_stats.hpp>

#include <time.h>

#include <cstdint>
#include <string>
#include <utility>

// Defined by the allocation counter of bench/ when it is preloaded (LD_PRELOAD): heap allocations
// made so far by the calling thread. Absent otherwise (weak: the address is null).
extern "C" unsigned long long teleop_alloc_thread_count() __attribute__((weak));

namespace teleop::bench {

/// What to measure; an empty `json_path` means no probe.
struct ProbeOptions {
  std::string json_path;
  std::uint64_t cycles = 10000;
  std::uint64_t warmup_cycles = 500;
  std::uint64_t drain_cycles = 100;
};

class LoopProbe {
 public:
  LoopProbe(ProbeOptions options, std::string program, double rate_hz)
      : options_(std::move(options)), period_ns_(static_cast<std::int64_t>(1e9 / rate_hz + 0.5)) {
    report_.program = std::move(program);
    report_.rate_hz = rate_hz;
    round_trips_.Reserve(options_.cycles + 16);
    stages_.Reserve(options_.cycles + 16);
    wakeups_.Reserve(options_.cycles + 16);
  }

  /// Point 1: the cycle woke at `now_ns` for `deadline_ns`.
  void OnWake(std::int64_t now_ns, std::int64_t deadline_ns) noexcept {
    if (phase_ == Phase::kMeasuring) wakeups_.Add(now_ns - deadline_ns, period_ns_);
  }
  /// Point 1: an answer to sample `seq` arrived at `arrival_ns` (stamped in the DDS callback).
  void OnAnswer(std::uint64_t seq, std::int64_t arrival_ns) noexcept {
    round_trips_.OnAnswer(seq, arrival_ns);
  }
  /// Point 1, with the stamps of the answer (StageTracker): `wake_ns` the answered sample's
  /// stamp (the measurer's wake), `responder_wake_ns` / `responder_write_ns` the responder's
  /// (ForceCommand.master_receive_ns / stamp_ns), `pickup_ns` this cycle's wake.
  void OnAnswer(std::uint64_t seq, std::int64_t arrival_ns, std::int64_t wake_ns,
                std::int64_t responder_wake_ns, std::int64_t responder_write_ns,
                std::int64_t pickup_ns) noexcept {
    const std::int64_t publish_ns = round_trips_.PublishNs(seq);
    if (round_trips_.OnAnswer(seq, arrival_ns)) {
      stages_.Add(wake_ns, publish_ns, responder_wake_ns, responder_write_ns, arrival_ns,
                  pickup_ns);
    }
  }
  /// Point 2: sample `seq` is about to be written. `ready`: the loop is closed (answers come).
  /// `overruns`: the loop's overrun count so far.
  void OnPublish(std::uint64_t seq, bool ready, std::uint64_t overruns) noexcept {
    round_trips_.OnPublish(seq, Now(), phase_ == Phase::kMeasuring);
    if (phase_ == Phase::kWarmup && ready && ++phase_cycles_ >= options_.warmup_cycles) {
      phase_ = Phase::kMeasuring;
      phase_cycles_ = 0;
      overruns_at_start_ = overruns;
      window_start_ns_ = Now();
      window_cpu_ns_ = ThreadCpuNs();
      window_allocations_ = ThreadAllocations();
    } else if (phase_ == Phase::kMeasuring && ++phase_cycles_ >= options_.cycles) {
      phase_ = Phase::kDraining;
      CloseWindow(overruns);
      if (window_allocations_ >= 0) {
        report_.loop_allocations = ThreadAllocations() - window_allocations_;
      }
    } else if (phase_ == Phase::kDraining && ++phase_cycles_ >= options_.drain_cycles) {
      phase_ = Phase::kDone;
      report_.complete = true;
    }
  }
  /// The loop should end: measured and drained.
  bool Done() const noexcept { return phase_ == Phase::kDone; }

  /// After the loop, once: writes the report (what was measured if stopped early; no file when
  /// json_path is empty). Returns false when the file cannot be written; `summary` gets a one-line
  /// summary.
  bool Finish(std::uint64_t overruns, std::string& summary) {
    if (phase_ == Phase::kMeasuring) CloseWindow(overruns);
    round_trips_.Finish();
    const auto rt = round_trips_.round_trips().Summarise();
    summary = std::to_string(report_.cycles) + " cycles, round trip p50 " +
              std::to_string(rt.p50 / 1000) + " us p99 " + std::to_string(rt.p99 / 1000) + " us, " +
              std::to_string(round_trips_.lost()) + " lost -> " + options_.json_path;
    return options_.json_path.empty() ||
           WriteJson(options_.json_path, report_, round_trips_, wakeups_, &stages_);
  }
  const LoopReport& report() const noexcept { return report_; }
  const RoundTripTracker& round_trips() const noexcept { return round_trips_; }

  static std::int64_t ThreadCpuNs() noexcept { return ClockNs(CLOCK_THREAD_CPUTIME_ID); }
  static long long ThreadAllocations() noexcept {
    return teleop_alloc_thread_count != nullptr
               ? static_cast<long long>(teleop_alloc_thread_count())
               : -1;
  }

 private:
  enum class Phase { kWarmup, kMeasuring, kDraining, kDone };
  static std::int64_t ClockNs(clockid_t clock) noexcept {
    timespec ts{};
    clock_gettime(clock, &ts);
    return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000LL + ts.tv_nsec;
  }
  static std::int64_t Now() noexcept { return ClockNs(CLOCK_MONOTONIC); }
  void CloseWindow(std::uint64_t overruns) noexcept {
    report_.cycles = phase_cycles_;
    phase_cycles_ = 0;
    report_.wall_ns = Now() - window_start_ns_;
    report_.cpu_ns = ThreadCpuNs() - window_cpu_ns_;
    report_.overruns = overruns - overruns_at_start_;
  }

  ProbeOptions options_;
  std::int64_t period_ns_;
  Phase phase_ = Phase::kWarmup;
  std::uint64_t phase_cycles_ = 0, overruns_at_start_ = 0;
  std::int64_t window_start_ns_ = 0, window_cpu_ns_ = 0;
  long long window_allocations_ = -1;
  RoundTripTracker round_trips_;
  WakeupTracker wakeups_;
  StageTracker stages_;
  LoopReport report_;
};

}  // namespace teleop::bench
