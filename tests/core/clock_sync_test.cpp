// ClockSync (core/clock_sync.hpp): the four-timestamp offset estimator, analytic cases, its
// stated accuracy under random delays, clock steps, +-1000 s offsets, every rejection by name,
// and a brute-force reference of the clock filter.
#include <teleop/core/clock_sync.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <vector>

namespace teleop::core {
namespace {

constexpr std::int64_t kUs = 1'000;
constexpr std::int64_t kMs = 1'000'000;
constexpr std::int64_t kS = 1'000'000'000;

// An exchange started at true time `t` (= the own clock), peer clock = true time + theta; the
// message takes `d_out`, the peer answers after `hold` (its clock), the answer takes `d_back`.
ClockSample Exchange(std::int64_t t, std::int64_t theta, std::int64_t d_out, std::int64_t hold,
                     std::int64_t d_back) {
  ClockSample x;
  x.t1_ns = t;
  x.t2_ns = t + d_out + theta;
  x.t3_ns = x.t2_ns + hold;
  x.t4_ns = t + d_out + hold + d_back;
  return x;
}

TEST(ClockSync, ConstantOffsetSymmetricDelayIsExact) {
  ClockSyncParams p;
  ClockSyncState s;
  const std::int64_t theta = 123'456'789;  // 0.12 s
  std::int64_t t = 10 * kS;
  for (int k = 0; k < 100; ++k, t += kMs) {
    ASSERT_EQ(StepClockSync(p, s, Exchange(t, theta, 80 * kUs, 300 * kUs, 80 * kUs)),
              ClockSampleVerdict::kAccepted);
  }
  const ClockEstimate e = EstimateClock(p, s, t);
  ASSERT_TRUE(e.valid);
  EXPECT_EQ(e.offset_ns, theta);
  EXPECT_EQ(e.delay_ns, 80 * kUs);  // One way: half the round trip.
  // Half the round trip, plus drift over the chosen sample's age (<= 1 ms at 100 ppm: 100 ns).
  EXPECT_GE(e.uncertainty_ns, 80 * kUs);
  EXPECT_LE(e.uncertainty_ns, 80 * kUs + 200);
  EXPECT_EQ(s.counters.accepted, 100u);
  EXPECT_EQ(s.counters.steps, 0u);
}

TEST(ClockSync, AsymmetricDelayErrsByHalfTheDifferenceWithinTheBound) {
  ClockSyncParams p;
  ClockSyncState s;
  const std::int64_t theta = -7 * kMs;
  std::int64_t t = 5 * kS;
  for (int k = 0; k < 50; ++k, t += kMs) {
    StepClockSync(p, s, Exchange(t, theta, 300 * kUs, 50 * kUs, 100 * kUs));
  }
  const ClockEstimate e = EstimateClock(p, s, t);
  ASSERT_TRUE(e.valid);
  // theta_i = theta + (d_out - d_back) / 2 = theta + 100 us: no clock-free method can know better.
  EXPECT_EQ(e.offset_ns, theta + 100 * kUs);
  EXPECT_EQ(e.delay_ns, 200 * kUs);
  const std::int64_t error = std::abs(e.offset_ns - theta);
  EXPECT_LE(error, e.uncertainty_ns);
  EXPECT_LE(e.uncertainty_ns, 200 * kUs + 200);  // Half the round trip (400 us) + drift.
  // The worst asymmetry (all of the round trip one way) reaches the bound exactly.
  ClockSyncState worst;
  for (int k = 0; k < 5; ++k) {
    StepClockSync(p, worst, Exchange(t + k * kMs, theta, 400 * kUs, 10 * kUs, 0));
  }
  const ClockEstimate w = EstimateClock(p, worst, t + 4 * kMs + 410 * kUs);
  EXPECT_EQ(w.offset_ns - theta, 200 * kUs);
  EXPECT_GE(w.uncertainty_ns, 200 * kUs);
}

// Random one-way delays (fixed seed): the stated bound holds at every sample, and the minimum
// delay filter finds the fast samples (error well below the mean delay).
TEST(ClockSync, JitterStaysWithinTheStatedBound) {
  ClockSyncParams p;
  ClockSyncState s;
  std::mt19937_64 rng(20261216);
  std::exponential_distribution<double> jitter(1.0 / 200e3);  // mean 200 us
  std::uniform_int_distribution<std::int64_t> hold(0, 900 * kUs);
  const std::int64_t theta = 42 * kMs + 17;
  std::int64_t t = kS;
  double worst_error = 0.0, worst_ratio = 0.0;
  // 5 ms apart, so no answer overtakes the previous one (that would be out of order).
  for (int k = 0; k < 5000; ++k, t += 5 * kMs) {
    const auto d1 = 50 * kUs + static_cast<std::int64_t>(jitter(rng));
    const auto d2 = 50 * kUs + static_cast<std::int64_t>(jitter(rng));
    const ClockSample x = Exchange(t, theta, d1, hold(rng), d2);
    ASSERT_EQ(StepClockSync(p, s, x), ClockSampleVerdict::kAccepted);
    const ClockEstimate e = EstimateClock(p, s, x.t4_ns);
    ASSERT_TRUE(e.valid);
    const double error = std::abs(static_cast<double>(e.offset_ns - theta));
    ASSERT_LE(error, static_cast<double>(e.uncertainty_ns)) << "sample " << k;
    if (k > 100) {
      worst_error = std::max(worst_error, error);
      worst_ratio = std::max(worst_ratio, error / static_cast<double>(e.uncertainty_ns));
    }
  }
  EXPECT_LT(worst_error, 100e3);  // Mean one-way delay 250 us; the fast samples err < 100 us.
  EXPECT_GT(worst_ratio, 0.0);    // The test sees errors at all.
}

TEST(ClockSync, OffsetStepIsFollowedWithinTheWindow) {
  ClockSyncParams p;
  p.window = 8;
  ClockSyncState s;
  std::int64_t t = kS;
  const std::int64_t before = 3 * kMs, after = 3 * kMs + 20 * kMs;  // A 20 ms step.
  for (int k = 0; k < 50; ++k, t += kMs)
    StepClockSync(p, s, Exchange(t, before, 100 * kUs, 0, 100 * kUs));
  // After the step, slower samples: the old, faster ones stay chosen until they leave the window.
  for (int k = 0; k < p.window - 1; ++k, t += kMs) {
    StepClockSync(p, s, Exchange(t, after, 150 * kUs, 0, 150 * kUs));
    EXPECT_EQ(EstimateClock(p, s, t).offset_ns, before) << k;
  }
  StepClockSync(p, s, Exchange(t, after, 150 * kUs, 0, 150 * kUs));
  const ClockEstimate e = EstimateClock(p, s, t + 300 * kUs);
  EXPECT_EQ(e.offset_ns, after);
  EXPECT_EQ(s.counters.steps, 1u);
  EXPECT_LE(e.uncertainty_ns, 150 * kUs + 200);
}

// A change below step_threshold goes through the slow filter: first order, time constant
// smoothing_time, and the uncertainty covers the lag (the spread from the chosen sample).
TEST(ClockSync, SmallChangeIsSmoothedAndCovered) {
  ClockSyncParams p;
  p.smoothing_time = 0.1;
  ClockSyncState s;
  std::int64_t t = kS;
  for (int k = 0; k < 50; ++k, t += kMs) StepClockSync(p, s, Exchange(t, 0, 20 * kUs, 0, 20 * kUs));
  const std::int64_t theta = 500 * kUs;  // Below the 1 ms threshold.
  for (int k = 0; k < 100; ++k, t += kMs) {
    StepClockSync(p, s, Exchange(t, theta, 20 * kUs, 0, 20 * kUs));
    const ClockEstimate e = EstimateClock(p, s, t + 40 * kUs);
    EXPECT_LE(std::abs(e.offset_ns - theta), e.uncertainty_ns) << k;
  }
  // Equal round trips: the newest sample is chosen, the new offset at once; then 100 samples
  // 1 ms apart of first order lag at tau = 100 ms: 500 us * (1 - e^-1) reached.
  const ClockEstimate e = EstimateClock(p, s, t);
  const double expected = 500e3 * (1.0 - std::exp(-1.0));
  EXPECT_NEAR(static_cast<double>(e.offset_ns), expected, 0.02 * 500e3);
  EXPECT_EQ(s.counters.steps, 0u);
}

TEST(ClockSync, PlusMinusThousandSecondsAreExact) {
  for (const std::int64_t theta : {1000 * kS, -1000 * kS, 1000 * kS + 1, -1000 * kS - 999}) {
    ClockSyncParams p;
    ClockSyncState s;
    // The own clock near 10^6 s of uptime, the peer's 1000 s off (time namespaces).
    std::int64_t t = 1'000'000 * kS + 123;
    for (int k = 0; k < 20; ++k, t += kMs) {
      ASSERT_EQ(StepClockSync(p, s, Exchange(t, theta, 60 * kUs, 200 * kUs, 60 * kUs)),
                ClockSampleVerdict::kAccepted);
    }
    const ClockEstimate e = EstimateClock(p, s, t);
    EXPECT_EQ(e.offset_ns, theta);
    EXPECT_EQ(e.delay_ns, 60 * kUs);
    // The age of a peer stamp sent 1 ms ago (its clock), judged in the own clock.
    const AgeBounds age = PeerStampAge(e, (t - kMs) + theta, t);
    EXPECT_LE(age.lower_ns, kMs);
    EXPECT_GE(age.upper_ns, kMs);
    EXPECT_LE(age.upper_ns - age.lower_ns, 2 * e.uncertainty_ns);
    // The peer's view: its own stamps against our clock.
    const AgeBounds back = PeerStampAge(Inverted(e), t - 2 * kMs, t + theta);
    EXPECT_LE(back.lower_ns, 2 * kMs);
    EXPECT_GE(back.upper_ns, 2 * kMs);
  }
}

TEST(ClockSync, RejectsEachBadSampleByName) {
  ClockSyncParams p;
  p.max_round_trip = 0.01;
  ClockSyncState s;
  const std::int64_t t = 10 * kS;
  ClockSample missing = Exchange(t, kS, kUs, kUs, kUs);
  missing.t2_ns = 0;
  EXPECT_EQ(StepClockSync(p, s, missing), ClockSampleVerdict::kMissing);
  ClockSample far = Exchange(t, kS, kUs, kUs, kUs);
  far.t3_ns = std::numeric_limits<std::int64_t>::max();
  EXPECT_EQ(StepClockSync(p, s, far), ClockSampleVerdict::kOutOfRange);
  far.t3_ns = std::numeric_limits<std::int64_t>::min();
  EXPECT_EQ(StepClockSync(p, s, far), ClockSampleVerdict::kOutOfRange);
  ClockSample backwards = Exchange(t, kS, kUs, kUs, kUs);
  backwards.t4_ns = t - 1;  // The answer before the question.
  EXPECT_EQ(StepClockSync(p, s, backwards), ClockSampleVerdict::kNotCausal);
  ClockSample peer_backwards = Exchange(t, kS, kUs, kUs, kUs);
  peer_backwards.t3_ns = peer_backwards.t2_ns - 1;
  EXPECT_EQ(StepClockSync(p, s, peer_backwards), ClockSampleVerdict::kNotCausal);
  // The peer claims to have held the message longer than the whole exchange took.
  ClockSample negative = Exchange(t, kS, kUs, kUs, kUs);
  negative.t3_ns += 10 * kUs;
  EXPECT_EQ(StepClockSync(p, s, negative), ClockSampleVerdict::kNegativeDelay);
  EXPECT_EQ(StepClockSync(p, s, Exchange(t, kS, 6 * kMs, 0, 6 * kMs)),
            ClockSampleVerdict::kTooSlow);
  EXPECT_FALSE(EstimateClock(p, s, t).valid);  // Nothing accepted.
  EXPECT_EQ(StepClockSync(p, s, Exchange(t, kS, kUs, kUs, kUs)), ClockSampleVerdict::kAccepted);
  EXPECT_EQ(StepClockSync(p, s, Exchange(t - kMs, kS, kUs, kUs, kUs)),
            ClockSampleVerdict::kOutOfOrder);
  const ClockSyncCounters& c = s.counters;
  EXPECT_EQ(c.missing, 1u);
  EXPECT_EQ(c.out_of_range, 2u);
  EXPECT_EQ(c.not_causal, 2u);
  EXPECT_EQ(c.negative_delay, 1u);
  EXPECT_EQ(c.too_slow, 1u);
  EXPECT_EQ(c.out_of_order, 1u);
  EXPECT_EQ(c.accepted, 1u);
  EXPECT_EQ(EstimateClock(p, s, t + 3 * kUs).offset_ns, kS);  // The rejected left no trace.
}

TEST(ClockSync, EstimateExpiresAndItsUncertaintyGrowsWithAge) {
  ClockSyncParams p;
  p.max_age = 0.5;
  p.drift_rate = 1e-4;
  ClockSyncState s;
  StepClockSync(p, s, Exchange(kS, kMs, 10 * kUs, 0, 10 * kUs));
  const std::int64_t t4 = kS + 20 * kUs;
  const ClockEstimate fresh = EstimateClock(p, s, t4);
  const ClockEstimate old = EstimateClock(p, s, t4 + 400 * kMs);
  ASSERT_TRUE(fresh.valid && old.valid);
  EXPECT_NEAR(static_cast<double>(old.uncertainty_ns - fresh.uncertainty_ns), 1e-4 * 400e6, 2.0);
  EXPECT_FALSE(EstimateClock(p, s, t4 + 501 * kMs).valid);
  ResetClockSync(s);
  EXPECT_FALSE(EstimateClock(p, s, t4).valid);
  EXPECT_EQ(s.counters.accepted, 1u);  // Counters survive a reset.
}

TEST(ClockSync, PeerStampAgeOfNothingKnownIsUnbounded) {
  ClockEstimate none;
  const AgeBounds a = PeerStampAge(none, 5, 10);
  EXPECT_EQ(a.lower_ns, std::numeric_limits<std::int64_t>::min());
  EXPECT_EQ(a.upper_ns, std::numeric_limits<std::int64_t>::max());
  ClockEstimate e;
  e.valid = true;
  e.offset_ns = std::numeric_limits<std::int64_t>::max();  // From the wire: any value.
  EXPECT_EQ(PeerStampAge(e, 5, 10).upper_ns, std::numeric_limits<std::int64_t>::max());
  e.offset_ns = 0;
  e.uncertainty_ns = -1;
  EXPECT_EQ(PeerStampAge(e, 5, 10).upper_ns, std::numeric_limits<std::int64_t>::max());
}

// Brute force: the clock filter's choice equals a plain search over the last `window` accepted
// samples, kept in a vector; with smoothing off the estimate is the chosen sample itself.
TEST(ClockSync, ClockFilterMatchesBruteForce) {
  for (const int window : {1, 3, 16, 64}) {
    ClockSyncParams p;
    p.window = window;
    p.smoothing_time = 0.0;
    p.step_threshold = 10.0;
    ClockSyncState s;
    std::mt19937_64 rng(static_cast<std::uint64_t>(window) * 7919u);
    std::uniform_int_distribution<std::int64_t> delay(0, 2 * kMs), hold(0, kMs);
    std::uniform_int_distribution<int> spoil(0, 9);
    struct Ref {
      double offset, delay;
    };
    std::vector<Ref> accepted;
    std::int64_t last_t4 = 0;  // Samples overtaking each other are out of order.
    std::int64_t t = kS;
    for (int k = 0; k < 2000; ++k, t += kMs) {
      ClockSample x = Exchange(t, 5 * kS, delay(rng), hold(rng), delay(rng));
      if (spoil(rng) == 0) x.t3_ns += 5 * kMs;  // Some samples with a negative delay.
      const std::int64_t own = x.t4_ns - x.t1_ns, peer = x.t3_ns - x.t2_ns;
      const bool valid = own - peer >= 0 && (last_t4 == 0 || x.t4_ns >= last_t4);
      if (valid) last_t4 = x.t4_ns;
      const ClockSampleVerdict v = StepClockSync(p, s, x);
      ASSERT_EQ(v == ClockSampleVerdict::kAccepted, valid) << k;
      if (valid) {
        accepted.push_back({0.5 * static_cast<double>((x.t2_ns - x.t1_ns) + (x.t3_ns - x.t4_ns)),
                            static_cast<double>(own - peer)});
      }
      if (accepted.empty()) continue;
      const std::size_t from =
          accepted.size() > static_cast<std::size_t>(window) ? accepted.size() - window : 0;
      Ref best = accepted.back();
      for (std::size_t i = accepted.size(); i-- > from;) {
        if (accepted[i].delay < best.delay) best = accepted[i];
      }
      const ClockEstimate e = EstimateClock(p, s, x.t4_ns);
      ASSERT_EQ(e.offset_ns, std::llround(best.offset)) << "window " << window << " sample " << k;
      ASSERT_EQ(e.delay_ns, std::llround(0.5 * best.delay));
    }
  }
}

TEST(ClockSyncParams, EachProblemNamesItsKey) {
  EXPECT_TRUE(ClockSyncParams{}.Validate().empty());
  auto first = [](const ClockSyncParams& p) {
    const ProblemList l = p.Validate();
    return l.empty() ? std::string() : l.problems().front();
  };
  ClockSyncParams p;
  p.window = 0;
  EXPECT_NE(first(p).find("window"), std::string::npos);
  p = {};
  p.window = kClockSyncMaxWindow + 1;
  EXPECT_NE(first(p).find("window"), std::string::npos);
  p = {};
  p.smoothing_time = -1.0;
  EXPECT_NE(first(p).find("smoothing_time"), std::string::npos);
  p = {};
  p.step_threshold = 0.0;
  EXPECT_NE(first(p).find("step_threshold"), std::string::npos);
  p = {};
  p.max_round_trip = std::nan("");
  EXPECT_NE(first(p).find("max_round_trip"), std::string::npos);
  p = {};
  p.max_age = 0.0;
  EXPECT_NE(first(p).find("max_age"), std::string::npos);
  p = {};
  p.drift_rate = -1e-6;
  EXPECT_NE(first(p).find("drift_rate"), std::string::npos);
}

}  // namespace
}  // namespace teleop::core
