// The link emulator's impairment model (link/impairment.hpp, docs/link.md): every statistic
// against its analytic value with fixed seeds, bounds and order exactly, the queue against the
// serialisation delay it must give, and one test per parameter error.
#include <teleop/link/impairment.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

namespace teleop::link {
namespace {

constexpr std::int64_t kPeriodNs = 1'000'000;  // 1 kHz stream.
constexpr std::size_t kBytes = 200;

struct Trace {
  std::vector<std::int64_t> arrival, release;  // Per released copy.
  std::vector<bool> lost;                      // Per input sample.
  int duplicates = 0, queue_drops = 0;
};

Trace Drive(const ImpairmentParams& p, std::uint64_t seed, int n,
            std::int64_t period_ns = kPeriodNs, std::size_t bytes = kBytes) {
  EXPECT_TRUE(p.Validate().empty());
  ImpairmentState s = MakeImpairmentState(seed);
  Trace r;
  for (int i = 0; i < n; ++i) {
    const std::int64_t t = 1'000'000'000 + i * period_ns;
    const Decision d = Impair(p, s, t, bytes);
    r.lost.push_back(d.drop == Drop::kLoss);
    if (d.drop == Drop::kQueueFull) ++r.queue_drops;
    if (d.copies == 2) ++r.duplicates;
    for (int c = 0; c < d.copies; ++c) {
      r.arrival.push_back(t);
      r.release.push_back(d.release_ns[static_cast<std::size_t>(c)]);
    }
  }
  return r;
}

struct Moments {
  double mean = 0.0, var = 0.0, min = 1e300, max = -1e300;
};
Moments DelayMoments(const Trace& r) {
  Moments m;
  const double n = static_cast<double>(r.release.size());
  for (std::size_t i = 0; i < r.release.size(); ++i) {
    const double d = static_cast<double>(r.release[i] - r.arrival[i]) * 1e-9;
    m.mean += d / n;
    m.min = std::min(m.min, d);
    m.max = std::max(m.max, d);
  }
  for (std::size_t i = 0; i < r.release.size(); ++i) {
    const double d = static_cast<double>(r.release[i] - r.arrival[i]) * 1e-9;
    m.var += (d - m.mean) * (d - m.mean) / (n - 1.0);
  }
  return m;
}

TEST(Impairment, DefaultsForwardEverySampleAtItsArrival) {
  const Trace r = Drive(ImpairmentParams{}, 1, 1000);
  ASSERT_EQ(r.release.size(), 1000u);
  for (std::size_t i = 0; i < r.release.size(); ++i) EXPECT_EQ(r.release[i], r.arrival[i]);
}

TEST(Impairment, ConstantDelayIsExactToTheNanosecond) {
  ImpairmentParams p;
  p.delay = 0.020;
  const Trace r = Drive(p, 1, 1000);
  for (std::size_t i = 0; i < r.release.size(); ++i)
    EXPECT_EQ(r.release[i] - r.arrival[i], 20'000'000);
}

TEST(Impairment, UniformJitterHasTheMeanVarianceAndBoundsOfU) {
  ImpairmentParams p;
  p.delay = 0.020;
  p.jitter = 0.005;
  p.reorder = true;  // No order floor: the released delays are the drawn ones.
  constexpr int kN = 200000;
  const Moments m = DelayMoments(Drive(p, 7, kN));
  const double var = p.jitter * p.jitter / 3.0;  // Var U[-j, j] = j^2 / 3.
  EXPECT_NEAR(m.mean, p.delay, 5.0 * std::sqrt(var / kN));
  EXPECT_NEAR(m.var, var, 0.01 * var);  // Relative sd of the estimator ~ sqrt(0.8 / N) = 0.2 %.
  EXPECT_GE(m.min, p.delay - p.jitter);
  EXPECT_LE(m.max, p.delay + p.jitter);
  EXPECT_LT(m.min, p.delay - 0.99 * p.jitter);  // The whole interval is used.
  EXPECT_GT(m.max, p.delay + 0.99 * p.jitter);
}

TEST(Impairment, NormalJitterIsTruncatedAtThreeSigmaWithTheTruncatedVariance) {
  ImpairmentParams p;
  p.delay = 0.050;
  p.jitter = 0.004;
  p.jitter_kind = JitterKind::kNormal;
  p.reorder = true;
  constexpr int kN = 200000;
  const Moments m = DelayMoments(Drive(p, 11, kN));
  // Var of N(0, 1) truncated to [-3, 3]: 1 - 2 * 3 phi(3) / (2 Phi(3) - 1).
  const double phi3 = std::exp(-4.5) / std::sqrt(2.0 * 3.14159265358979323846);
  const double mass = std::erf(3.0 / std::sqrt(2.0));
  const double var = p.jitter * p.jitter * (1.0 - 6.0 * phi3 / mass);
  EXPECT_NEAR(m.mean, p.delay, 5.0 * std::sqrt(var / kN));
  EXPECT_NEAR(m.var, var, 0.015 * var);
  EXPECT_GE(m.min, p.delay - 3.0 * p.jitter - 1e-9);
  EXPECT_LE(m.max, p.delay + 3.0 * p.jitter + 1e-9);
  EXPECT_GT(m.max, p.delay + 2.5 * p.jitter);  // Tails reach near the bound (P(|z| > 2.5) ~ 1 %).
}

TEST(Impairment, JitterLargerThanTheDelayNeverReleasesBeforeArrival) {
  ImpairmentParams p;
  p.delay = 0.001;
  p.jitter = 0.003;
  p.reorder = true;
  const Trace r = Drive(p, 3, 20000);
  int at_arrival = 0;
  for (std::size_t i = 0; i < r.release.size(); ++i) {
    EXPECT_GE(r.release[i], r.arrival[i]);
    at_arrival += r.release[i] == r.arrival[i];
  }
  // P(d + x <= 0) = (j - d) / (2 j) = 1/3 of the samples are clamped to their arrival.
  EXPECT_NEAR(at_arrival / 20000.0, 1.0 / 3.0, 0.02);
}

TEST(Impairment, ReorderOffKeepsTheOrderAndOnLetsSamplesOvertake) {
  ImpairmentParams p;
  p.delay = 0.010;
  p.jitter = 0.005;  // 10 ms spread at 1 ms spacing: most neighbours would swap.
  for (bool reorder : {false, true}) {
    p.reorder = reorder;
    const Trace r = Drive(p, 5, 10000);
    int inversions = 0;
    for (std::size_t i = 1; i < r.release.size(); ++i)
      inversions += r.release[i] < r.release[i - 1];
    if (reorder) {
      EXPECT_GT(inversions, 1000) << "reordering on must let later samples overtake";
    } else {
      EXPECT_EQ(inversions, 0);
    }
  }
}

TEST(Impairment, IndependentLossHasItsRateAndNoMemory) {
  ImpairmentParams p;
  p.loss = 0.2;
  constexpr int kN = 200000;
  const Trace r = Drive(p, 13, kN);
  int lost = 0, both = 0;
  for (int i = 0; i < kN; ++i) {
    lost += r.lost[static_cast<std::size_t>(i)];
    if (i > 0)
      both += r.lost[static_cast<std::size_t>(i)] && r.lost[static_cast<std::size_t>(i - 1)];
  }
  const double sd = std::sqrt(p.loss * (1 - p.loss) / kN);
  EXPECT_NEAR(lost / static_cast<double>(kN), p.loss, 5.0 * sd);
  // P(lost | previous lost) = L for independent loss.
  EXPECT_NEAR(both / static_cast<double>(lost), p.loss, 0.01);
}

TEST(Impairment, FullLossDropsEverySampleAndNoLossNone) {
  ImpairmentParams p;
  p.loss = 1.0;
  EXPECT_TRUE(Drive(p, 1, 5000).release.empty());
  p.loss = 0.0;
  EXPECT_EQ(Drive(p, 1, 5000).release.size(), 5000u);
}

TEST(Impairment, GilbertElliottHasItsStationaryLossAndMeanBurstLength) {
  for (const auto& [loss, burst] :
       {std::pair{0.2, 5.0}, std::pair{0.05, 2.0}, std::pair{0.5, 20.0}}) {
    ImpairmentParams p;
    p.loss_model = LossModel::kGilbertElliott;
    p.loss = loss;
    p.burst_length = burst;
    const GilbertElliott ge = GilbertElliottOf(p);
    EXPECT_NEAR(ge.p / (ge.p + ge.r), loss, 1e-12);
    EXPECT_NEAR(1.0 / ge.r, burst, 1e-12);
    constexpr int kN = 400000;
    const Trace r = Drive(p, 17, kN);
    int lost = 0, bursts = 0;
    for (int i = 0; i < kN; ++i) {
      const bool l = r.lost[static_cast<std::size_t>(i)];
      lost += l;
      if (l && (i == 0 || !r.lost[static_cast<std::size_t>(i - 1)])) ++bursts;
    }
    // Loose bounds for a correlated chain (effective sample ~ N / (2 b)).
    EXPECT_NEAR(lost / static_cast<double>(kN), loss, 0.1 * loss) << "L " << loss << " b " << burst;
    EXPECT_NEAR(lost / static_cast<double>(bursts), burst, 0.05 * burst) << "L " << loss;
  }
}

TEST(Impairment, GilbertElliottBurstsAreLongerThanIndependentOnesAtTheSameRate) {
  ImpairmentParams p;
  p.loss = 0.2;
  const auto mean_burst = [](const Trace& r) {
    int lost = 0, bursts = 0;
    for (std::size_t i = 0; i < r.lost.size(); ++i) {
      lost += r.lost[i];
      if (r.lost[i] && (i == 0 || !r.lost[i - 1])) ++bursts;
    }
    return lost / static_cast<double>(bursts);
  };
  const double independent = mean_burst(Drive(p, 19, 100000));
  EXPECT_NEAR(independent, 1.0 / (1.0 - p.loss), 0.03);  // Geometric: 1 / (1 - L) = 1.25.
  p.loss_model = LossModel::kGilbertElliott;
  p.burst_length = 8.0;
  EXPECT_GT(mean_burst(Drive(p, 19, 100000)), 5.0 * independent);
}

TEST(Impairment, DuplicationHasItsRateAndKeepsOrder) {
  ImpairmentParams p;
  p.duplicate = 0.1;
  p.delay = 0.005;
  p.jitter = 0.002;
  constexpr int kN = 100000;
  const Trace r = Drive(p, 23, kN);
  EXPECT_NEAR(r.duplicates / static_cast<double>(kN), p.duplicate, 5.0 * std::sqrt(0.09 / kN));
  EXPECT_EQ(r.release.size(), static_cast<std::size_t>(kN + r.duplicates));
  for (std::size_t i = 1; i < r.release.size(); ++i) EXPECT_GE(r.release[i], r.release[i - 1]);
}

TEST(Impairment, BandwidthSerialisesABurstAtBytesOverRate) {
  ImpairmentParams p;
  p.bandwidth = 1e6;  // 1 MB/s: 200 bytes take 200 us.
  p.delay = 0.001;
  p.queue_bytes = 1e9;
  // 50 samples at the same instant: the k-th (from 0) leaves after (k + 1) 200 us, + d.
  const Trace r = Drive(p, 1, 50, 0);
  ASSERT_EQ(r.release.size(), 50u);
  for (std::size_t k = 0; k < r.release.size(); ++k) {
    EXPECT_EQ(r.release[k] - r.arrival[k], static_cast<std::int64_t>(k + 1) * 200'000 + 1'000'000);
  }
  // A stream slower than the rate is only delayed by its own serialisation.
  const Trace slow = Drive(p, 1, 1000, kPeriodNs);
  for (std::size_t k = 0; k < slow.release.size(); ++k) {
    EXPECT_EQ(slow.release[k] - slow.arrival[k], 200'000 + 1'000'000);
  }
}

TEST(Impairment, AFullQueueDropsTheTail) {
  ImpairmentParams p;
  p.bandwidth = 1e6;
  p.queue_bytes = 1000.0;  // Five samples of 200 bytes.
  const Trace r = Drive(p, 1, 20, 0);
  EXPECT_EQ(r.release.size(), 5u);
  EXPECT_EQ(r.queue_drops, 15);
  // An overloaded stream (2x the rate) keeps half its samples in steady state.
  const Trace over = Drive(p, 1, 20000, 100'000);  // 200 bytes every 100 us = 2 MB/s.
  EXPECT_NEAR(over.release.size() / 20000.0, 0.5, 0.01);
}

TEST(Impairment, TheSameSeedGivesTheSameRunAndAnotherSeedAnother) {
  ImpairmentParams p;
  p.delay = 0.01;
  p.jitter = 0.002;
  p.jitter_kind = JitterKind::kNormal;
  p.loss = 0.1;
  p.duplicate = 0.05;
  p.reorder = true;
  const Trace a = Drive(p, 42, 5000), b = Drive(p, 42, 5000), c = Drive(p, 43, 5000);
  EXPECT_EQ(a.release, b.release);
  EXPECT_EQ(a.lost, b.lost);
  EXPECT_NE(a.release, c.release);
}

TEST(Impairment, UniformDrawsAreUniformAndNormalDrawsStandard) {
  ImpairmentState s = MakeImpairmentState(0);  // Seed 0 is a valid seed.
  constexpr int kN = 200000;
  std::vector<int> bins(10, 0);
  double sum = 0.0, sum2 = 0.0;
  for (int i = 0; i < kN; ++i) {
    const double u = NextUniform(s);
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    ++bins[static_cast<std::size_t>(u * 10.0)];
    const double z = NextNormal(s);
    sum += z;
    sum2 += z * z;
  }
  double chi2 = 0.0;
  for (int b : bins) chi2 += (b - kN / 10.0) * (b - kN / 10.0) / (kN / 10.0);
  EXPECT_LT(chi2, 27.9);  // chi^2, 9 degrees of freedom, p = 0.001.
  EXPECT_NEAR(sum / kN, 0.0, 5.0 / std::sqrt(kN));
  EXPECT_NEAR(sum2 / kN, 1.0, 0.02);
}

TEST(Impairment, HistogramBinsDoubleFromTenMicroseconds) {
  EXPECT_EQ(HistogramBin(0), 0);
  EXPECT_EQ(HistogramBin(9'999), 0);
  EXPECT_EQ(HistogramBin(10'000), 1);
  EXPECT_EQ(HistogramBin(19'999), 1);
  EXPECT_EQ(HistogramBin(20'000), 2);
  EXPECT_EQ(HistogramBin(20'000'000),
            11);  // 20 ms in [10.24, 20.48) ms = [10 us 2^10, 10 us 2^11).
  EXPECT_EQ(HistogramBin(std::int64_t{1} << 62), kHistogramBins - 1);
  // Brute force: every bin's lower edge falls in the bin, one ns less in the previous one.
  for (int b = 1; b < kHistogramBins; ++b) {
    EXPECT_EQ(HistogramBin(HistogramLowerEdgeNs(b)), b);
    EXPECT_EQ(HistogramBin(HistogramLowerEdgeNs(b) - 1), b - 1);
  }
}

TEST(ImpairmentParams, DefaultsAreValid) { EXPECT_TRUE(ImpairmentParams{}.Validate().empty()); }

// One test per parameter error: the message names the key, what was expected and what was found.
void ExpectProblem(const ImpairmentParams& p, const std::string& key, const std::string& found) {
  const auto problems = p.Validate().problems();
  ASSERT_EQ(problems.size(), 1u) << (problems.empty() ? "no problem" : problems[0]);
  EXPECT_EQ(problems[0].rfind(key + ": expected ", 0), 0u) << problems[0];
  EXPECT_NE(problems[0].find("found " + found), std::string::npos) << problems[0];
}

TEST(ImpairmentParams, EveryBadValueIsNamed) {
  ImpairmentParams p;
  p.delay = -0.001;
  ExpectProblem(p, "delay", "-0.001");
  p = {};
  p.delay = 61.0;
  ExpectProblem(p, "delay", "61");
  p = {};
  p.jitter = std::nan("");
  ExpectProblem(p, "jitter", "nan");
  p = {};
  p.loss = 1.5;
  ExpectProblem(p, "loss", "1.5");
  p = {};
  p.burst_length = 0.5;
  ExpectProblem(p, "burst_length", "0.5");
  p = {};
  p.duplicate = -0.1;
  ExpectProblem(p, "duplicate", "-0.1");
  p = {};
  p.bandwidth = -1.0;
  ExpectProblem(p, "bandwidth", "-1");
  p = {};
  p.queue_bytes = 0.0;
  ExpectProblem(p, "queue_bytes", "0");
  p = {};
  p.jitter_kind = static_cast<JitterKind>(7);
  ExpectProblem(p, "jitter_kind", "7");
  p = {};
  p.loss_model = static_cast<LossModel>(9);
  ExpectProblem(p, "loss_model", "9");
}

TEST(ImpairmentParams, GilbertElliottLossIsBoundedByTheBurstLength) {
  ImpairmentParams p;
  p.loss_model = LossModel::kGilbertElliott;
  p.burst_length = 1.0;
  p.loss = 0.5;  // b / (1 + b) = 0.5: allowed.
  EXPECT_TRUE(p.Validate().empty());
  p.loss = 0.6;
  ExpectProblem(p, "loss", "0.6");
  EXPECT_NE(p.Validate().problems()[0].find("at most b / (1 + b) = 0.5"), std::string::npos);
  p.burst_length = 4.0;  // 0.8 allowed now.
  EXPECT_TRUE(p.Validate().empty());
}

TEST(ImpairmentParams, NamesRoundTrip) {
  for (JitterKind k : {JitterKind::kUniform, JitterKind::kNormal}) {
    JitterKind parsed{};
    ASSERT_TRUE(ParseJitterKind(ToString(k), parsed));
    EXPECT_EQ(parsed, k);
  }
  for (LossModel m : {LossModel::kIndependent, LossModel::kGilbertElliott}) {
    LossModel parsed{};
    ASSERT_TRUE(ParseLossModel(ToString(m), parsed));
    EXPECT_EQ(parsed, m);
  }
  JitterKind k{};
  EXPECT_FALSE(ParseJitterKind("gauss", k));
  LossModel m{};
  EXPECT_FALSE(ParseLossModel("bursty", m));
}

}  // namespace
}  // namespace teleop::link
