// The seeded in-process link (sim/delay_line.hpp): delay, jitter with reordering, independent
// and bursty loss, determinism.
#include <teleop/sim/delay_line.hpp>

#include <gtest/gtest.h>

#include <cmath>

namespace teleop::sim {
namespace {

TEST(DelayLine, DeliversAfterTheDelayInOrder) {
  LinkParams p;
  p.delay = 0.05;
  DelayLine<int> line(p);
  for (int n = 0; n < 200; ++n) {
    const double t = n * 1e-3;
    line.Send(t, n);
    for (int k : line.Deliver(t)) EXPECT_NEAR(t - k * 1e-3, 0.05, 1e-9);
  }
  EXPECT_EQ(line.counters().delivered, 150u);
  EXPECT_EQ(line.counters().reordered, 0u);
}

TEST(DelayLine, NeverDeliversWithinTheSendingTick) {
  LinkParams p;  // Zero delay: the next tick.
  DelayLine<int> line(p);
  line.Send(0.0, 1);
  EXPECT_TRUE(line.Deliver(0.0).empty());
  EXPECT_EQ(line.Deliver(1e-3).size(), 1u);
}

TEST(DelayLine, JitterReordersAndStaysWithinItsBounds) {
  LinkParams p;
  p.delay = 0.05;
  p.jitter = 0.02;
  DelayLine<int> line(p);
  for (int n = 0; n < 2000; ++n) {
    const double t = n * 1e-3;
    line.Send(t, n);
    for (int k : line.Deliver(t)) {
      const double d = t - k * 1e-3;
      EXPECT_GE(d, 0.03 - 1e-3);
      EXPECT_LE(d, 0.07 + 1e-3);
    }
  }
  EXPECT_GT(line.counters().reordered, 100u);
}

TEST(DelayLine, IndependentLossHasItsRate) {
  LinkParams p;
  p.loss = 0.3;
  DelayLine<int> line(p);
  for (int n = 0; n < 20000; ++n) line.Send(n * 1e-3, n);
  EXPECT_NEAR(static_cast<double>(line.counters().lost_independent) / 20000.0, 0.3, 0.02);
}

TEST(DelayLine, BurstsHaveTheirMeanLength) {
  LinkParams p;
  p.burst_probability = 0.001;
  p.burst_length = 0.2;  // 200 packets at 1 kHz.
  DelayLine<int> line(p);
  int bursts = 0;
  bool was_lost = false;
  std::uint64_t lost = 0;
  for (int n = 0; n < 200000; ++n) {
    line.Send(n * 1e-3, n);
    const bool now_lost = line.counters().lost_burst > lost;
    lost = line.counters().lost_burst;
    if (now_lost && !was_lost) ++bursts;
    was_lost = now_lost;
  }
  ASSERT_GT(bursts, 50);
  const double mean = static_cast<double>(lost) / bursts;
  EXPECT_NEAR(mean, 200.0, 40.0);
}

TEST(DelayLine, TheSameSeedGivesTheSameRun) {
  LinkParams p;
  p.delay = 0.01;
  p.jitter = 0.01;
  p.loss = 0.2;
  p.seed = 42;
  DelayLine<int> a(p), b(p);
  for (int n = 0; n < 1000; ++n) {
    a.Send(n * 1e-3, n);
    b.Send(n * 1e-3, n);
    ASSERT_EQ(a.Deliver(n * 1e-3), b.Deliver(n * 1e-3));
  }
  p.seed = 43;
  DelayLine<int> c(p);
  for (int n = 0; n < 1000; ++n) c.Send(n * 1e-3, n);
  EXPECT_NE(a.counters().lost_independent, c.counters().lost_independent);
}

TEST(DelayLine, RejectsBadParameters) {
  LinkParams p;
  p.loss = 1.0;
  EXPECT_THROW(DelayLine<int>{p}, core::ParameterError);
  p = LinkParams{};
  p.delay = -1.0;
  EXPECT_FALSE(p.Validate().empty());
}

}  // namespace
}  // namespace teleop::sim
