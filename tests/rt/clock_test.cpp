// The loops' clock (rt/clock.hpp): monotonic, absolute deadlines without drift, the overrun rule.
#include <teleop/rt/clock.hpp>

#include <gtest/gtest.h>

namespace teleop::rt {
namespace {

TEST(Clock, MonotonicNeverGoesBack) {
  std::int64_t previous = MonotonicNs();
  for (int i = 0; i < 10000; ++i) {
    const std::int64_t now = MonotonicNs();
    ASSERT_GE(now, previous);
    previous = now;
  }
}

TEST(Clock, SleepUntilReturnsNotBeforeTheDeadline) {
  const std::int64_t deadline = MonotonicNs() + 2'000'000;  // 2 ms.
  SleepUntilNs(deadline);
  EXPECT_GE(MonotonicNs(), deadline);
}

TEST(Clock, WaitForNextPeriodAdvancesTheDeadlineByOnePeriodWhenOnTime) {
  // 50 ms, not 1 ms: "on time" must hold on a loaded machine, where the test thread may lose the
  // CPU for several milliseconds (5.5 ms seen in a CI run beside a build), which at 1 ms is
  // rightly an overrun.
  const std::int64_t period = 50'000'000;
  std::int64_t deadline = MonotonicNs();
  const std::int64_t first = deadline;
  for (int i = 1; i <= 5; ++i) {
    EXPECT_FALSE(WaitForNextPeriod(deadline, period));
    EXPECT_EQ(deadline, first + i * period);  // Absolute: no drift from the work or the wake-up.
  }
}

TEST(Clock, FurtherBehindThanTheCatchUpLimitItSkipsToNowAndReportsAnOverrun) {
  const std::int64_t period = 1'000'000;
  std::int64_t deadline = MonotonicNs() - (kMaxCatchUpPeriods + 3) * period;
  const std::int64_t before = MonotonicNs();
  EXPECT_TRUE(WaitForNextPeriod(deadline, period));
  EXPECT_GE(deadline, before);  // Re-anchored at now, no burst of missed cycles.
  EXPECT_LE(deadline, MonotonicNs());
}

TEST(Clock, WithinTheCatchUpLimitItRunsTheMissedCycleAtOnce) {
  const std::int64_t period = 1'000'000'000;  // 1 s: a sleep here would be seen.
  std::int64_t deadline = MonotonicNs() - 2 * period;
  const std::int64_t expected = deadline + period;
  const std::int64_t before = MonotonicNs();
  EXPECT_FALSE(WaitForNextPeriod(deadline, period));
  EXPECT_EQ(deadline, expected);
  EXPECT_LT(MonotonicNs() - before, period / 2);  // Did not sleep: the deadline had passed.
}

TEST(Clock, ThreadCpuTimeGrowsWithWorkAndNotWithSleep) {
  const std::int64_t start = ThreadCpuNs();
  SleepUntilNs(MonotonicNs() + 20'000'000);  // 20 ms asleep.
  const std::int64_t after_sleep = ThreadCpuNs();
  EXPECT_LT(after_sleep - start, 10'000'000);
  volatile double x = 0.0;
  for (int i = 0; i < 20'000'000; ++i) x = x + 1.0;
  EXPECT_GT(ThreadCpuNs() - after_sleep, 1'000'000);  // > 1 ms of work.
}

}  // namespace
}  // namespace teleop::rt
