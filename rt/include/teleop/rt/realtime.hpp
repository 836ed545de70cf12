#pragma once
// Real-time options of a loop (docs/realtime.md): SCHED_FIFO with a priority, mlockall, the CPU of
// the loop thread, and the priority of the threads the loop's process creates before the loop
// (Fast DDS 2.9 has no per-thread scheduling API: its threads inherit the policy of the thread
// that creates the participant). The decision (what to ask, whether the system can grant it, the
// one-line fallback message) is pure and unit-tested; the Apply* functions make the OS calls.
// Setup-time code: it may allocate, never call it in a loop.

#include <string>
#include <vector>

namespace teleop::rt {

/// What one node asks for. Priorities 1..99 are SCHED_FIFO priorities; 0 means SCHED_OTHER.
struct RealtimeRequest {
  bool enabled = false;      ///< Off: nothing is changed (every other field ignored).
  int loop_priority = 0;     ///< SCHED_FIFO priority of the loop thread; 0: SCHED_OTHER.
  int dds_priority = 0;      ///< SCHED_FIFO priority of the threads created before the loop.
  int cpu = -1;              ///< CPU the loop thread is pinned to; -1: any.
  bool lock_memory = false;  ///< mlockall(MCL_CURRENT | MCL_FUTURE): no page faults in the loop.
};

/// What the system allows, read once (ReadRealtimeLimits) or made up in a test.
struct RealtimeLimits {
  bool root = false;           ///< Effective uid 0 (CAP_SYS_NICE assumed).
  long rtprio_limit = 0;       ///< RLIMIT_RTPRIO soft limit (highest FIFO priority without root).
  long rt_runtime_us = -1;     ///< /proc/sys/kernel/sched_rt_runtime_us; -1: unlimited, 0: none.
  int cpus = 1;                ///< CPUs this process may run on (sched_getaffinity).
  long memlock_limit_kb = -1;  ///< RLIMIT_MEMLOCK soft limit, kB; -1: unlimited.
};

/// "" when `r` is consistent, else the first problem ("priority: expected ..., found ...").
/// `prefix` names the keys ("realtime.master." or "--rt-").
std::string CheckRealtimeRequest(const RealtimeRequest& r, const std::string& prefix);

/// Why the system will refuse a SCHED_FIFO priority `priority` (> 0), or "" when it will grant
/// it. One line, naming the limit and what to do.
std::string WhyFifoRefused(const RealtimeLimits& limits, int priority);
/// Why mlockall will fail, or "" (root, or RLIMIT_MEMLOCK unlimited).
std::string WhyLockRefused(const RealtimeLimits& limits);
/// Why pinning to `cpu` will fail, or "".
std::string WhyCpuRefused(const RealtimeLimits& limits, int cpu);

/// The system's limits for this process (getrlimit, /proc, sched_getaffinity).
RealtimeLimits ReadRealtimeLimits();

/// What applying a request did: one line per option, applied or refused with the reason.
struct RealtimeOutcome {
  std::vector<std::string> applied;  ///< "SCHED_FIFO 80 on the loop thread", ...
  std::vector<std::string> refused;  ///< "SCHED_FIFO 80 refused: not root and ...; runs ...".
  bool all_applied() const { return refused.empty(); }
};

/// Process-wide part, before any thread is created: mlockall, and the calling thread's policy at
/// `dds_priority` so that the threads it creates next (the DDS participant's) inherit it.
RealtimeOutcome ApplyProcessRealtime(const RealtimeRequest& r, const RealtimeLimits& limits);
/// Loop part, on the loop thread right before its first deadline: `loop_priority` and `cpu`.
RealtimeOutcome ApplyLoopRealtime(const RealtimeRequest& r, const RealtimeLimits& limits);
/// A helper thread (logging, housekeeping, a nice 19 worker) started after
/// ApplyProcessRealtime inherits SCHED_FIFO: this puts the calling thread back to SCHED_OTHER.
/// Returns "" or the error.
std::string MakeThisThreadNormal();

/// The calling thread's policy and priority as "SCHED_FIFO 80" / "SCHED_OTHER".
std::string ThisThreadPolicy();

/// One thread of a process as /proc/<pid>/task/<tid>/stat tells it.
struct ThreadSchedule {
  int tid = 0;
  std::string name;     ///< comm, e.g. "master_node", "dds.udp.7400".
  int policy = 0;       ///< SCHED_OTHER 0, SCHED_FIFO 1, SCHED_RR 2, ...
  int rt_priority = 0;  ///< 1..99 under SCHED_FIFO/RR, 0 otherwise.
  int last_cpu = -1;    ///< The CPU it last ran on.
};
/// Parses the text of /proc/<pid>/task/<tid>/stat (pure; the comm may hold spaces and ')').
bool ParseThreadStat(const std::string& text, ThreadSchedule& out);
/// Every thread of `pid` (empty when unreadable).
std::vector<ThreadSchedule> ReadThreadSchedules(int pid);
/// "SCHED_FIFO 80" / "SCHED_OTHER" for a policy and priority.
std::string PolicyName(int policy, int rt_priority);

}  // namespace teleop::rt
