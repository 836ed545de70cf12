// The real-time options (rt/realtime.hpp): the pure decisions (request checks, the fallback
// messages for a refusing system, /proc stat parsing) and, in forked children, what the OS calls
// do: a thread created after ApplyProcessRealtime inherits SCHED_FIFO, the loop thread gets its
// own priority and CPU, MakeThisThreadNormal undoes the inheritance. The OS cases need root (as
// on the project's machines) and are skipped otherwise.
#include <teleop/rt/realtime.hpp>

#include <gtest/gtest.h>
#include <sched.h>
#include <sys/syscall.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <functional>
#include <thread>

namespace teleop::rt {
namespace {

RealtimeRequest Request(int loop, int dds, int cpu = -1) {
  RealtimeRequest r;
  r.enabled = true;
  r.loop_priority = loop;
  r.dds_priority = dds;
  r.cpu = cpu;
  return r;
}

TEST(RealtimeRequest, AcceptsTheDefaultsAndEveryPriority) {
  EXPECT_EQ(CheckRealtimeRequest(RealtimeRequest{}, "realtime.master."), "");
  EXPECT_EQ(CheckRealtimeRequest(Request(99, 1, 0), "realtime.master."), "");
  EXPECT_EQ(CheckRealtimeRequest(Request(1, 0), "realtime.master."), "");
}

TEST(RealtimeRequest, NamesTheKeyTheExpectedAndTheFound) {
  EXPECT_EQ(CheckRealtimeRequest(Request(100, 0), "realtime.master."),
            "realtime.master.priority: expected 0 (SCHED_OTHER) or a SCHED_FIFO priority in "
            "[1, 99], found 100");
  EXPECT_EQ(CheckRealtimeRequest(Request(10, -1), "--rt-"),
            "--rt-dds_priority: expected 0 (SCHED_OTHER) or a SCHED_FIFO priority in [1, 99], "
            "found -1");
  EXPECT_NE(CheckRealtimeRequest(Request(10, 5, -2), "x.").find("x.cpu: expected -1 (any)"),
            std::string::npos);
  // DDS threads above the loop would preempt it with every sample.
  EXPECT_EQ(CheckRealtimeRequest(Request(50, 60), "realtime.proxy."),
            "realtime.proxy.dds_priority: expected at most priority (50: the DDS threads must "
            "not preempt the loop), found 60");
}

TEST(RealtimeLimits, RootWithABudgetIsGrantedEverything) {
  RealtimeLimits l;
  l.root = true;
  l.rt_runtime_us = 950000;
  l.cpus = 2;
  EXPECT_EQ(WhyFifoRefused(l, 99), "");
  EXPECT_EQ(WhyLockRefused(l), "");
  EXPECT_EQ(WhyCpuRefused(l, 1), "");
  EXPECT_EQ(WhyFifoRefused(l, 0), "");  // SCHED_OTHER is always granted.
}

TEST(RealtimeLimits, AUserWithoutRtprioIsRefusedWithTheLimitNamed) {
  RealtimeLimits l;
  l.root = false;
  l.rtprio_limit = 0;
  l.rt_runtime_us = 950000;
  l.memlock_limit_kb = 8192;
  EXPECT_EQ(WhyFifoRefused(l, 80),
            "not root and RLIMIT_RTPRIO is 0 (ulimit -r), below 80 (run as root, or raise "
            "rtprio in /etc/security/limits.conf)");
  l.rtprio_limit = 80;
  EXPECT_EQ(WhyFifoRefused(l, 80), "");  // Up to the limit, a user may.
  EXPECT_NE(WhyFifoRefused(l, 81), "");
  EXPECT_NE(WhyLockRefused(l).find("RLIMIT_MEMLOCK is 8192 kB"), std::string::npos);
  l.memlock_limit_kb = -1;  // unlimited
  EXPECT_EQ(WhyLockRefused(l), "");
}

TEST(RealtimeLimits, NoRealTimeBudgetRefusesEvenRoot) {
  RealtimeLimits l;
  l.root = true;
  l.rt_runtime_us = 0;
  EXPECT_NE(WhyFifoRefused(l, 10).find("sched_rt_runtime_us is 0"), std::string::npos);
}

TEST(RealtimeLimits, ACpuBeyondTheAffinityMaskIsRefused) {
  RealtimeLimits l;
  l.cpus = 2;
  EXPECT_EQ(WhyCpuRefused(l, -1), "");
  EXPECT_EQ(WhyCpuRefused(l, 2),
            "CPU 2 is not available: this process may run on 2 CPU(s), numbered from 0");
}

TEST(RealtimeApply, ARefusalIsOneLineAndNothingIsChanged) {
  RealtimeLimits l;
  l.root = false;
  l.rtprio_limit = 0;
  l.rt_runtime_us = 950000;
  l.cpus = 1;
  RealtimeRequest r = Request(80, 70, 3);
  const std::string before = ThisThreadPolicy();
  const RealtimeOutcome p = ApplyProcessRealtime(r, l);
  const RealtimeOutcome o = ApplyLoopRealtime(r, l);
  EXPECT_EQ(ThisThreadPolicy(), before);
  ASSERT_EQ(p.refused.size(), 1u);
  EXPECT_EQ(p.refused[0].find("SCHED_FIFO 70 for the DDS threads refused: not root"), 0u);
  ASSERT_EQ(o.refused.size(), 2u);
  EXPECT_NE(o.refused[0].find("; it runs SCHED_OTHER"), std::string::npos);
  EXPECT_NE(o.refused[1].find("CPU 3 for the loop thread refused"), std::string::npos);
  for (const auto& line : o.refused) EXPECT_EQ(line.find('\n'), std::string::npos);
  // Disabled: nothing at all, whatever the fields say.
  r.enabled = false;
  EXPECT_TRUE(ApplyLoopRealtime(r, l).applied.empty());
  EXPECT_TRUE(ApplyLoopRealtime(r, l).refused.empty());
}

TEST(ThreadStat, ParsesPolicyPriorityAndCpuAfterACommWithSpacesAndParentheses) {
  // 52 fields as kernel 6.x writes them; comm "dds (x) y", processor 1, rt_priority 70, policy 1.
  std::string text = "4242 (dds (x) y) S 1 4242 4242 0 -1 4194624";
  // Fields 10..38: 29 numbers.
  for (int i = 10; i <= 38; ++i) text += " " + std::to_string(i);
  text += " 1 70 1";  // 39 processor, 40 rt_priority, 41 policy
  for (int i = 42; i <= 52; ++i) text += " 0";
  ThreadSchedule t;
  ASSERT_TRUE(ParseThreadStat(text, t));
  EXPECT_EQ(t.tid, 4242);
  EXPECT_EQ(t.name, "dds (x) y");
  EXPECT_EQ(t.last_cpu, 1);
  EXPECT_EQ(t.rt_priority, 70);
  EXPECT_EQ(t.policy, SCHED_FIFO);
  EXPECT_FALSE(ParseThreadStat("12 (short) S 1 2", t));
  EXPECT_FALSE(ParseThreadStat("no parentheses", t));
}

TEST(ThreadStat, ReadsThisProcess) {
  const auto threads = ReadThreadSchedules(static_cast<int>(getpid()));
  ASSERT_FALSE(threads.empty());
  bool found = false;
  for (const auto& t : threads) found = found || t.tid == static_cast<int>(getpid());
  EXPECT_TRUE(found);
}

/// Runs `body` in a forked child; true when it exited 0 (failures print their reason).
bool InChild(const std::function<int()>& body) {
  const pid_t pid = fork();
  if (pid == 0) _exit(body());
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) && WEXITSTATUS(status) == 0;
}

int TidPolicy(int tid, int& priority) {
  for (const auto& t : ReadThreadSchedules(static_cast<int>(getpid()))) {
    if (t.tid == tid) {
      priority = t.rt_priority;
      return t.policy;
    }
  }
  return -1;
}

TEST(RealtimeApply, ThreadsCreatedAfterTheProcessPartInheritTheDdsPriority) {
  const RealtimeLimits l = ReadRealtimeLimits();
  if (!WhyFifoRefused(l, 20).empty()) GTEST_SKIP() << WhyFifoRefused(l, 20);
  EXPECT_TRUE(InChild([&] {
    RealtimeRequest r = Request(30, 20, 0);
    if (!ApplyProcessRealtime(r, l).all_applied()) return 1;
    std::atomic<int> helper_tid{0}, normal_tid{0};
    std::atomic<bool> release{false};
    // A "DDS" thread created now inherits SCHED_FIFO 20; a helper thread drops to SCHED_OTHER.
    std::thread dds([&] {
      helper_tid = static_cast<int>(syscall(SYS_gettid));
      while (!release) std::this_thread::yield();
    });
    std::thread helper([&] {
      if (!MakeThisThreadNormal().empty()) return;
      normal_tid = static_cast<int>(syscall(SYS_gettid));
      while (!release) std::this_thread::yield();
    });
    while (helper_tid == 0 || normal_tid == 0) std::this_thread::yield();
    const RealtimeOutcome loop = ApplyLoopRealtime(r, l);
    int p_dds = 0, p_helper = 0, p_loop = 0;
    const int dds_policy = TidPolicy(helper_tid, p_dds);
    const int helper_policy = TidPolicy(normal_tid, p_helper);
    const int loop_policy = TidPolicy(static_cast<int>(getpid()), p_loop);
    release = true;
    dds.join();
    helper.join();
    cpu_set_t set;
    CPU_ZERO(&set);
    sched_getaffinity(0, sizeof(set), &set);
    const bool pinned = CPU_COUNT(&set) == 1 && CPU_ISSET(0, &set);
    const bool ok = loop.all_applied() && dds_policy == SCHED_FIFO && p_dds == 20 &&
                    helper_policy == SCHED_OTHER && loop_policy == SCHED_FIFO && p_loop == 30 &&
                    pinned && ThisThreadPolicy() == "SCHED_FIFO 30";
    if (!ok) {
      std::fprintf(stderr, "dds %d/%d helper %d/%d loop %d/%d pinned %d\n", dds_policy, p_dds,
                   helper_policy, p_helper, loop_policy, p_loop, pinned ? 1 : 0);
    }
    return ok ? 0 : 1;
  }));
}

TEST(RealtimeApply, MlockallLocksTheProcessMemory) {
  const RealtimeLimits l = ReadRealtimeLimits();
  if (!WhyLockRefused(l).empty()) GTEST_SKIP() << WhyLockRefused(l);
  EXPECT_TRUE(InChild([&] {
    RealtimeRequest r;
    r.enabled = true;
    r.lock_memory = true;
    if (!ApplyProcessRealtime(r, l).all_applied()) return 1;
    std::FILE* f = std::fopen("/proc/self/status", "r");
    char line[256];
    long locked_kb = 0;
    while (f != nullptr && std::fgets(line, sizeof line, f) != nullptr) {
      if (std::sscanf(line, "VmLck: %ld", &locked_kb) == 1) break;
    }
    if (f != nullptr) std::fclose(f);
    return locked_kb > 0 ? 0 : 1;
  }));
}

}  // namespace
}  // namespace teleop::rt
