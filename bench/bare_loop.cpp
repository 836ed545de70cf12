// build/bench/bare_loop: a bare clock_nanosleep(TIMER_ABSTIME) loop, no DDS and no work: the
// machine's own wake-up lateness, the floor under every node loop. Same deadline logic and
// statistics as master_node (loop_stats.hpp).
//   bare_loop [--cycles N] [--rate-hz HZ] [--stats-json FILE] [--realtime]
// --realtime: SCHED_FIFO 80 and mlockall, the nodes' defaults (docs/realtime.md).
#include <teleop/rt/loop_stats.hpp>
#include <teleop/rt/realtime.hpp>

#include <teleop/rt/clock.hpp>  // The nodes' deadline logic.

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <string>

int main(int argc, char** argv) {
  unsigned long long cycles = 10000;
  double rate_hz = 1000.0;
  std::string json;
  teleop::rt::RealtimeRequest realtime;
  realtime.loop_priority = 80;
  realtime.lock_memory = true;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--realtime") {
      realtime.enabled = true;
    } else if (i + 1 < argc && arg == "--cycles") {
      cycles = std::strtoull(argv[++i], nullptr, 10);
    } else if (i + 1 < argc && arg == "--rate-hz") {
      rate_hz = std::strtod(argv[++i], nullptr);
    } else if (i + 1 < argc && arg == "--stats-json") {
      json = argv[++i];
    } else {
      std::fprintf(stderr,
                   "usage: bare_loop [--cycles N] [--rate-hz HZ] [--stats-json FILE] "
                   "[--realtime]\n");
      return 2;
    }
  }
  if (cycles == 0 || !(rate_hz > 0.0)) {
    std::fprintf(stderr, "bare_loop: --cycles must be > 0 and --rate-hz > 0\n");
    return 2;
  }
  const teleop::rt::RealtimeLimits limits = teleop::rt::ReadRealtimeLimits();
  for (const auto& o : {teleop::rt::ApplyProcessRealtime(realtime, limits),
                        teleop::rt::ApplyLoopRealtime(realtime, limits)}) {
    for (const auto& line : o.applied)
      std::fprintf(stderr, "bare_loop: real-time: %s\n", line.c_str());
    for (const auto& line : o.refused)
      std::fprintf(stderr, "bare_loop: real-time: %s\n", line.c_str());
  }
  const std::int64_t period_ns = static_cast<std::int64_t>(std::llround(1e9 / rate_hz));
  teleop::bench::WakeupTracker wakeups;
  teleop::bench::RoundTripTracker none;
  wakeups.Reserve(cycles);
  teleop::bench::LoopReport report;
  report.program = "bare_loop";
  report.rate_hz = rate_hz;
  const std::int64_t start = teleop::rt::MonotonicNs();
  const std::int64_t cpu_start = teleop::rt::ThreadCpuNs();
  std::int64_t deadline = start + period_ns;
  teleop::rt::SleepUntilNs(deadline);
  for (unsigned long long k = 0; k < cycles; ++k) {
    wakeups.Add(teleop::rt::MonotonicNs() - deadline, period_ns);
    if (teleop::rt::WaitForNextPeriod(deadline, period_ns)) ++report.overruns;
  }
  report.cycles = cycles;
  report.complete = true;
  report.wall_ns = teleop::rt::MonotonicNs() - start;
  report.cpu_ns = teleop::rt::ThreadCpuNs() - cpu_start;
  const auto s = wakeups.lateness().Summarise();
  std::fprintf(
      stderr, "bare_loop: %llu cycles, lateness p50 %lld us p99 %lld us max %lld us, %llu late\n",
      cycles, static_cast<long long>(s.p50 / 1000), static_cast<long long>(s.p99 / 1000),
      static_cast<long long>(s.max / 1000), static_cast<unsigned long long>(wakeups.late_cycles()));
  if (!json.empty() && !teleop::bench::WriteJson(json, report, none, wakeups)) {
    std::fprintf(stderr, "bare_loop: cannot write %s\n", json.c_str());
    return 1;
  }
  return 0;
}
