#pragma once
// Time base of every message stamp and every periodic loop: CLOCK_MONOTONIC in nanoseconds. All
// nodes of one setup run on one host (loopback), so stamps from different processes are directly
// comparable. Across hosts the stamps would need a synchronised clock (not supported yet:
// docs/dds.md). Header-only: a loop that includes it links nothing.

#include <cstdint>
#include <ctime>

namespace teleop::rt {

/// CLOCK_MONOTONIC now, ns. Lock-free, allocation-free, safe in the 1 kHz loops.
inline std::int64_t MonotonicNs() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000LL + ts.tv_nsec;
}

/// CPU time consumed by the calling thread, ns (CLOCK_THREAD_CPUTIME_ID). Safe in the loops.
inline std::int64_t ThreadCpuNs() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000LL + ts.tv_nsec;
}

/// Sleeps until the absolute CLOCK_MONOTONIC time `deadline_ns` (TIMER_ABSTIME: no drift).
inline void SleepUntilNs(std::int64_t deadline_ns) noexcept {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(deadline_ns / 1'000'000'000LL);
  ts.tv_nsec = static_cast<long>(deadline_ns % 1'000'000'000LL);
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) != 0) {
    // EINTR (a signal): sleep again until the deadline.
  }
}

/// A loop woken up late by up to this many periods catches up (runs the missed cycles at once).
constexpr std::int64_t kMaxCatchUpPeriods = 5;

/// The end of one cycle of a periodic loop: advances `deadline_ns` by `period_ns` and sleeps until
/// it. Further behind than kMaxCatchUpPeriods (the VM stalled), it skips the missed deadlines
/// instead of bursting through them (deadline_ns = now) and returns true: an overrun.
inline bool WaitForNextPeriod(std::int64_t& deadline_ns, std::int64_t period_ns) noexcept {
  deadline_ns += period_ns;
  const std::int64_t now = MonotonicNs();
  if (now > deadline_ns + kMaxCatchUpPeriods * period_ns) {
    deadline_ns = now;
    return true;
  }
  SleepUntilNs(deadline_ns);
  return false;
}

}  // namespace teleop::rt
