#include <teleop/rt/realtime.hpp>

#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <sys/resource.h>
#include <unistd.h>

#include <dirent.h>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>

namespace teleop::rt {

namespace {

std::string Num(long v) { return std::to_string(v); }

long ReadLong(const char* path, long fallback) {
  std::ifstream in(path);
  long v = fallback;
  if (!(in >> v)) return fallback;
  return v;
}

// Sets the calling thread's policy: priority 0 is SCHED_OTHER. Returns "" or strerror.
std::string SetThisThread(int priority) {
  sched_param param{};
  param.sched_priority = priority;
  const int policy = priority > 0 ? SCHED_FIFO : SCHED_OTHER;
  const int rc = pthread_setschedparam(pthread_self(), policy, &param);
  return rc == 0 ? "" : std::strerror(rc);
}

}  // namespace

std::string CheckRealtimeRequest(const RealtimeRequest& r, const std::string& prefix) {
  auto priority = [&](const char* key, int v) -> std::string {
    if (v < 0 || v > 99) {
      return prefix + key +
             ": expected 0 (SCHED_OTHER) or a SCHED_FIFO priority in [1, 99], found " + Num(v);
    }
    return "";
  };
  if (std::string p = priority("priority", r.loop_priority); !p.empty()) return p;
  if (std::string p = priority("dds_priority", r.dds_priority); !p.empty()) return p;
  if (r.cpu < -1 || r.cpu >= CPU_SETSIZE) {
    return prefix + "cpu: expected -1 (any) or a CPU number in [0, " + Num(CPU_SETSIZE - 1) +
           "], found " + Num(r.cpu);
  }
  if (r.dds_priority > 0 && r.loop_priority > 0 && r.dds_priority > r.loop_priority) {
    return prefix + "dds_priority: expected at most priority (" + Num(r.loop_priority) +
           ": the DDS threads must not preempt the loop), found " + Num(r.dds_priority);
  }
  return "";
}

std::string WhyFifoRefused(const RealtimeLimits& l, int priority) {
  if (priority <= 0) return "";
  if (l.rt_runtime_us == 0) {
    return "no real-time budget: /proc/sys/kernel/sched_rt_runtime_us is 0 (set it to 950000, "
           "the kernel's default, as root)";
  }
  if (!l.root && l.rtprio_limit < priority) {
    return "not root and RLIMIT_RTPRIO is " + Num(l.rtprio_limit) + " (ulimit -r), below " +
           Num(priority) + " (run as root, or raise rtprio in /etc/security/limits.conf)";
  }
  return "";
}

std::string WhyLockRefused(const RealtimeLimits& l) {
  if (l.root || l.memlock_limit_kb < 0) return "";
  return "not root and RLIMIT_MEMLOCK is " + Num(l.memlock_limit_kb) +
         " kB (ulimit -l), too little for a DDS process (run as root, or set memlock unlimited "
         "in /etc/security/limits.conf)";
}

std::string WhyCpuRefused(const RealtimeLimits& l, int cpu) {
  if (cpu < 0) return "";
  if (cpu >= l.cpus) {
    return "CPU " + Num(cpu) + " is not available: this process may run on " + Num(l.cpus) +
           " CPU(s), numbered from 0";
  }
  return "";
}

RealtimeLimits ReadRealtimeLimits() {
  RealtimeLimits l;
  l.root = geteuid() == 0;
  rlimit lim{};
  if (getrlimit(RLIMIT_RTPRIO, &lim) == 0) {
    l.rtprio_limit = lim.rlim_cur == RLIM_INFINITY ? 99 : static_cast<long>(lim.rlim_cur);
  }
  if (getrlimit(RLIMIT_MEMLOCK, &lim) == 0) {
    l.memlock_limit_kb =
        lim.rlim_cur == RLIM_INFINITY ? -1 : static_cast<long>(lim.rlim_cur / 1024);
  }
  l.rt_runtime_us = ReadLong("/proc/sys/kernel/sched_rt_runtime_us", -1);
  cpu_set_t set;
  CPU_ZERO(&set);
  if (sched_getaffinity(0, sizeof(set), &set) == 0) l.cpus = CPU_COUNT(&set);
  return l;
}

RealtimeOutcome ApplyProcessRealtime(const RealtimeRequest& r, const RealtimeLimits& limits) {
  RealtimeOutcome o;
  if (!r.enabled) return o;
  if (r.lock_memory) {
    if (const std::string why = WhyLockRefused(limits); !why.empty()) {
      o.refused.push_back("mlockall refused: " + why + "; memory stays pageable");
    } else if (mlockall(MCL_CURRENT | MCL_FUTURE) != 0) {
      o.refused.push_back(std::string("mlockall failed: ") + std::strerror(errno) +
                          "; memory stays pageable");
    } else {
      o.applied.push_back("mlockall(MCL_CURRENT | MCL_FUTURE)");
    }
  }
  if (r.dds_priority > 0) {
    const std::string why = WhyFifoRefused(limits, r.dds_priority);
    const std::string error = why.empty() ? SetThisThread(r.dds_priority) : why;
    if (error.empty()) {
      o.applied.push_back("SCHED_FIFO " + Num(r.dds_priority) +
                          " for the threads created before the loop (DDS)");
    } else {
      o.refused.push_back("SCHED_FIFO " + Num(r.dds_priority) +
                          " for the DDS threads refused: " + error + "; they run SCHED_OTHER");
    }
  }
  return o;
}

RealtimeOutcome ApplyLoopRealtime(const RealtimeRequest& r, const RealtimeLimits& limits) {
  RealtimeOutcome o;
  if (!r.enabled) return o;
  const std::string why = WhyFifoRefused(limits, r.loop_priority);
  const std::string error = why.empty() ? SetThisThread(r.loop_priority) : why;
  if (error.empty()) {
    o.applied.push_back(
        PolicyName(r.loop_priority > 0 ? SCHED_FIFO : SCHED_OTHER, r.loop_priority) +
        " on the loop thread");
  } else {
    o.refused.push_back("SCHED_FIFO " + Num(r.loop_priority) +
                        " on the loop thread refused: " + error + "; it runs SCHED_OTHER");
  }
  if (r.cpu >= 0) {
    std::string cpu_error = WhyCpuRefused(limits, r.cpu);
    if (cpu_error.empty()) {
      cpu_set_t set;
      CPU_ZERO(&set);
      CPU_SET(static_cast<unsigned>(r.cpu), &set);
      const int rc = pthread_setaffinity_np(pthread_self(), sizeof(set), &set);
      if (rc != 0) cpu_error = std::strerror(rc);
    }
    if (cpu_error.empty()) {
      o.applied.push_back("loop thread on CPU " + Num(r.cpu));
    } else {
      o.refused.push_back("CPU " + Num(r.cpu) + " for the loop thread refused: " + cpu_error +
                          "; it runs on any CPU");
    }
  }
  return o;
}

std::string MakeThisThreadNormal() {
  int policy = 0;
  sched_param param{};
  if (pthread_getschedparam(pthread_self(), &policy, &param) == 0 && policy == SCHED_OTHER) {
    return "";
  }
  return SetThisThread(0);
}

std::string PolicyName(int policy, int rt_priority) {
  switch (policy) {
    case SCHED_FIFO:
      return "SCHED_FIFO " + Num(rt_priority);
    case SCHED_RR:
      return "SCHED_RR " + Num(rt_priority);
    case SCHED_OTHER:
      return "SCHED_OTHER";
    case SCHED_BATCH:
      return "SCHED_BATCH";
    case SCHED_IDLE:
      return "SCHED_IDLE";
    default:
      return "policy " + Num(policy);
  }
}

std::string ThisThreadPolicy() {
  int policy = 0;
  sched_param param{};
  if (pthread_getschedparam(pthread_self(), &policy, &param) != 0) return "?";
  return PolicyName(policy, param.sched_priority);
}

bool ParseThreadStat(const std::string& text, ThreadSchedule& out) {
  // "tid (comm) state ppid ..." : comm is between the first '(' and the last ')'.
  const std::size_t open = text.find('(');
  const std::size_t close = text.rfind(')');
  if (open == std::string::npos || close == std::string::npos || close < open) return false;
  out.tid = std::atoi(text.substr(0, open).c_str());
  out.name = text.substr(open + 1, close - open - 1);
  std::istringstream rest(text.substr(close + 1));
  // Fields after comm, counted from 3 (state) as in proc(5): 39 processor, 40 rt_priority,
  // 41 policy.
  std::vector<std::string> f;
  std::string word;
  while (rest >> word) f.push_back(word);
  if (f.size() < 39) return false;
  out.last_cpu = std::atoi(f[39 - 3].c_str());
  out.rt_priority = std::atoi(f[40 - 3].c_str());
  out.policy = std::atoi(f[41 - 3].c_str());
  return out.tid > 0;
}

std::vector<ThreadSchedule> ReadThreadSchedules(int pid) {
  std::vector<ThreadSchedule> threads;
  const std::string dir = "/proc/" + std::to_string(pid) + "/task";
  DIR* d = opendir(dir.c_str());
  if (d == nullptr) return threads;
  while (dirent* e = readdir(d)) {
    if (e->d_name[0] == '.') continue;
    std::ifstream in(dir + "/" + e->d_name + "/stat");
    std::string text;
    std::getline(in, text);
    ThreadSchedule t;
    if (ParseThreadStat(text, t)) threads.push_back(t);
  }
  closedir(d);
  return threads;
}

}  // namespace teleop::rt
