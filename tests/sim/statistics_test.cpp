// The statistics of the population analysis against closed forms, published examples (the source
// is named in each test) and brute-force enumeration.
#include <teleop/sim/statistics.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace teleop::sim::stats {
namespace {

constexpr double kPi = 3.14159265358979323846;

TEST(Distributions, NormalQuantileAndCdfAreInverse) {
  EXPECT_NEAR(NormalQuantile(0.975), 1.959963984540054, 1e-12);  // The textbook 1.96.
  EXPECT_NEAR(NormalCdf(1.0), 0.8413447460685429, 1e-14);
  for (double p : {1e-6, 0.01, 0.3, 0.5, 0.77, 0.999}) {
    EXPECT_NEAR(NormalCdf(NormalQuantile(p)), p, 1e-13 + 1e-10 * p);
  }
}

TEST(Distributions, IncompleteBetaClosedForms) {
  // I_x(a, 1) = x^a and I_x(1, b) = 1 - (1 - x)^b.
  for (double x : {0.05, 0.3, 0.5, 0.9}) {
    EXPECT_NEAR(IncompleteBeta(3.5, 1.0, x), std::pow(x, 3.5), 1e-13);
    EXPECT_NEAR(IncompleteBeta(1.0, 7.0, x), 1.0 - std::pow(1.0 - x, 7.0), 1e-13);
    EXPECT_NEAR(BetaQuantile(3.5, 1.0, std::pow(x, 3.5)), x, 1e-12);
  }
  // Symmetry I_x(a, b) = 1 - I_{1-x}(b, a).
  EXPECT_NEAR(IncompleteBeta(2.5, 4.0, 0.3), 1.0 - IncompleteBeta(4.0, 2.5, 0.7), 1e-14);
}

TEST(Distributions, StudentTClosedFormsForOneTwoThreeDegrees) {
  for (double t : {-3.0, -0.4, 0.0, 0.7, 2.5, 12.0}) {
    // df = 1: Cauchy. df = 2: 1/2 + t / (2 sqrt(2 + t^2)).
    EXPECT_NEAR(StudentTCdf(t, 1.0), 0.5 + std::atan(t) / kPi, 1e-13);
    EXPECT_NEAR(StudentTCdf(t, 2.0), 0.5 + t / (2.0 * std::sqrt(2.0 + t * t)), 1e-13);
    // df = 3: 1/2 + (theta + sin theta cos theta) / pi, theta = atan(t / sqrt 3).
    const double th = std::atan(t / std::sqrt(3.0));
    EXPECT_NEAR(StudentTCdf(t, 3.0), 0.5 + (th + std::sin(th) * std::cos(th)) / kPi, 1e-13);
  }
  EXPECT_NEAR(StudentTQuantile(0.975, 1.0), std::tan(kPi * 0.475), 1e-9);  // 12.706
  // Table values (any t table): t_{0.975, 8} = 2.306004, t_{0.975, 30} = 2.042272.
  EXPECT_NEAR(StudentTQuantile(0.975, 8.0), 2.306004, 1e-6);
  EXPECT_NEAR(StudentTQuantile(0.975, 30.0), 2.042272, 1e-6);
  EXPECT_NEAR(StudentTQuantile(0.025, 8.0), -2.306004, 1e-6);
}

TEST(Describe, MeanAndSampleStandardDeviation) {
  const Summary s = Describe({2, 4, 4, 4, 5, 5, 7, 9});
  EXPECT_EQ(s.n, 8);
  EXPECT_DOUBLE_EQ(s.mean, 5.0);
  EXPECT_NEAR(s.sd, std::sqrt(32.0 / 7.0), 1e-14);  // sum of squares 32, n - 1 = 7.
  EXPECT_EQ(Describe({3.0}).sd, 0.0);
}

// R's ?wilcox.test example (Hollander & Wolfe 1973, p. 29: depression scale before and after
// a tranquilliser): wilcox.test(x, y, paired = TRUE, alternative = "greater") gives
// V = 40, p-value = 0.01953 (= 10/512).
TEST(Wilcoxon, HollanderWolfeExampleAsInR) {
  const std::vector<double> x = {1.83, 0.50, 1.62, 2.48, 1.68, 1.88, 1.55, 3.06, 1.30};
  const std::vector<double> y = {0.878, 0.647, 0.598, 2.05, 1.06, 1.29, 1.06, 3.14, 1.29};
  const WilcoxonResult r = WilcoxonSignedRank(x, y);
  EXPECT_EQ(r.n, 9);
  EXPECT_TRUE(r.exact);
  EXPECT_DOUBLE_EQ(r.w_plus, 40.0);
  EXPECT_DOUBLE_EQ(r.w_minus, 5.0);
  EXPECT_NEAR(r.p_greater, 10.0 / 512.0, 1e-15);
  EXPECT_NEAR(r.p_two_sided, 20.0 / 512.0, 1e-15);
  EXPECT_NEAR(r.rank_biserial, 35.0 / 45.0, 1e-15);
  // Swapping x and y mirrors everything.
  const WilcoxonResult m = WilcoxonSignedRank(y, x);
  EXPECT_NEAR(m.p_less, r.p_greater, 1e-15);
  EXPECT_NEAR(m.rank_biserial, -r.rank_biserial, 1e-15);
}

TEST(Wilcoxon, ExactDistributionMatchesBruteForceEnumeration) {
  for (int n = 1; n <= 14; ++n) {
    const std::vector<double> dp = SignedRankCounts(n);
    std::vector<double> brute(dp.size(), 0.0);
    for (std::uint32_t mask = 0; mask < (1u << n); ++mask) {
      int w = 0;
      for (int i = 0; i < n; ++i) w += (mask >> i & 1u) ? i + 1 : 0;
      brute[static_cast<std::size_t>(w)] += 1.0;
    }
    EXPECT_EQ(dp, brute) << "n = " << n;
  }
  // Exact p-value of random untied data against enumeration of all sign patterns.
  std::mt19937_64 random(7);
  std::normal_distribution<double> normal(0.3, 1.0);
  std::vector<double> d(12);
  for (double& v : d) v = normal(random);
  const WilcoxonResult r = WilcoxonSignedRank(d);
  std::vector<int> rank(d.size());
  for (std::size_t i = 0; i < d.size(); ++i) {
    rank[i] = 1;
    for (std::size_t j = 0; j < d.size(); ++j) rank[i] += std::abs(d[j]) < std::abs(d[i]);
  }
  int at_least = 0;
  for (std::uint32_t mask = 0; mask < (1u << 12); ++mask) {
    double w = 0;
    for (int i = 0; i < 12; ++i) w += (mask >> i & 1u) ? rank[i] : 0;
    at_least += w >= r.w_plus;
  }
  EXPECT_NEAR(r.p_greater, at_least / 4096.0, 1e-15);
}

TEST(Wilcoxon, NormalApproximationApproachesTheExactTailForLargeN) {
  // n = 60 (beyond the exact limit): the corrected normal tail against the exact one.
  std::mt19937_64 random(3);
  std::normal_distribution<double> normal(0.25, 1.0);
  std::vector<double> d(60);
  for (double& v : d) v = normal(random);
  const WilcoxonResult r = WilcoxonSignedRank(d);
  ASSERT_FALSE(r.exact);
  const std::vector<double> counts = SignedRankCounts(60);
  double above = 0.0;
  for (std::size_t w = static_cast<std::size_t>(std::lround(r.w_plus)); w < counts.size(); ++w) {
    above += counts[w];
  }
  const double exact_greater = above / std::ldexp(1.0, 60);
  EXPECT_NEAR(r.p_greater, exact_greater, 0.02 * exact_greater + 1e-4);
}

TEST(Wilcoxon, TiesUseMidranksAndTheTieCorrectedVariance) {
  // |d| = 1, 1, 2, 3, 3, 3, 4 (signs + + - + + - +), a zero dropped. Midranks 1.5, 1.5, 3, 5, 5,
  // 5, 7: W+ = 1.5 + 1.5 + 5 + 5 + 7 = 20, W- = 3 + 5 = 8. n = 7: mean 14, variance
  // 7 * 8 * 15 / 24 - ((8 - 2) + (27 - 3)) / 48 = 35 - 0.625, z = (20 - 14 - 0.5) / sqrt(34.375).
  const WilcoxonResult r = WilcoxonSignedRank({1, 1, -2, 3, 3, -3, 4, 0});
  EXPECT_EQ(r.n, 7);
  EXPECT_FALSE(r.exact);
  EXPECT_DOUBLE_EQ(r.w_plus, 20.0);
  EXPECT_DOUBLE_EQ(r.w_minus, 8.0);
  const double z = 5.5 / std::sqrt(34.375);
  EXPECT_NEAR(r.z, z, 1e-14);
  EXPECT_NEAR(r.p_two_sided, 2.0 * NormalCdf(-z), 1e-14);
  EXPECT_NEAR(r.rank_biserial, 12.0 / 28.0, 1e-15);
}

TEST(Wilcoxon, RejectsUnpairedInput) {
  EXPECT_THROW(WilcoxonSignedRank({1.0, 2.0}, {1.0}), std::invalid_argument);
}

TEST(Permutation, ExactEnumerationOfAllPositiveDifferences) {
  // Nine positive differences: only the all-plus and all-minus patterns reach |sum|: p = 2/512.
  const std::vector<double> x = {1.1, 2.3, 0.4, 5.0, 1.7, 0.9, 2.2, 3.1, 0.6};
  const std::vector<double> y(9, 0.0);
  const PermutationResult r = PairedPermutationTest(x, y);
  EXPECT_TRUE(r.exact);
  EXPECT_NEAR(r.p_two_sided, 2.0 / 512.0, 1e-15);
}

TEST(Permutation, MonteCarloAgreesWithExactAndIsDeterministic) {
  std::mt19937_64 random(11);
  std::normal_distribution<double> normal(0.4, 1.0);
  std::vector<double> x(14), y(14, 0.0);
  for (double& v : x) v = normal(random);
  const PermutationResult exact = PairedPermutationTest(x, y, 1, 1, 16);
  const PermutationResult sampled = PairedPermutationTest(x, y, 5, 200000, 8);
  ASSERT_TRUE(exact.exact);
  ASSERT_FALSE(sampled.exact);
  // 200000 draws: the Monte Carlo standard error is below 0.0012 for any p.
  EXPECT_NEAR(sampled.p_two_sided, exact.p_two_sided, 0.005);
  EXPECT_EQ(PairedPermutationTest(x, y, 5, 1000, 8).p_two_sided,
            PairedPermutationTest(x, y, 5, 1000, 8).p_two_sided);
}

TEST(EffectSize, CohensDzIsMeanOverSdOfDifferences) {
  // d = 1, 2, 3: mean 2, sd 1.
  EXPECT_NEAR(CohensDz({2, 4, 6}, {1, 2, 3}), 2.0, 1e-15);
  EXPECT_TRUE(std::isinf(CohensDz({2, 3}, {1, 2})));
}

TEST(OlsSlope, WorkedExampleAgainstTheClosedFormTDistribution) {
  // y = 2, 4, 5, 4, 5 over x = 1..5: slope 0.6, intercept 2.2, SSE 2.4, s^2 = 0.8, Sxx = 10,
  // se = sqrt(0.08), t = 0.6 / sqrt(0.08), df = 3.
  const SlopeResult r = OlsSlope({1, 2, 3, 4, 5}, {2, 4, 5, 4, 5});
  EXPECT_NEAR(r.slope, 0.6, 1e-14);
  EXPECT_NEAR(r.intercept, 2.2, 1e-14);
  EXPECT_NEAR(r.se, std::sqrt(0.08), 1e-14);
  const double t = 0.6 / std::sqrt(0.08);
  const double th = std::atan(t / std::sqrt(3.0));
  EXPECT_NEAR(r.p_two_sided, 1.0 - 2.0 * (th + std::sin(th) * std::cos(th)) / kPi, 1e-12);
  // t_{0.975, 3} = 3.182446 (t table).
  EXPECT_NEAR(r.ci_high - r.slope, 3.182446 * std::sqrt(0.08), 1e-6);
  EXPECT_NEAR(r.slope - r.ci_low, 3.182446 * std::sqrt(0.08), 1e-6);
}

TEST(OlsSlope, ExactLineAndRejections) {
  const SlopeResult r = OlsSlope({0, 1, 2, 3}, {1, -1, -3, -5});
  EXPECT_NEAR(r.slope, -2.0, 1e-14);
  EXPECT_NEAR(r.se, 0.0, 1e-14);
  EXPECT_EQ(r.p_two_sided, 0.0);
  EXPECT_THROW(OlsSlope({1, 2}, {1, 2}), std::invalid_argument);
  EXPECT_THROW(OlsSlope({1, 1, 1}, {1, 2, 3}), std::invalid_argument);
}

TEST(Spearman, MonotoneAndTextbookCases) {
  EXPECT_NEAR(SpearmanRho({1, 2, 3, 4}, {1, 8, 27, 64}), 1.0, 1e-15);  // any increasing map.
  EXPECT_NEAR(SpearmanRho({1, 2, 3, 4}, {4, 3, 2, 1}), -1.0, 1e-15);
  // No ties: rho = 1 - 6 sum d^2 / (n (n^2 - 1)); ranks (1..5) against (2, 1, 4, 3, 5):
  // sum d^2 = 4, rho = 1 - 24 / 120 = 0.8.
  EXPECT_NEAR(SpearmanRho({10, 20, 30, 40, 50}, {2, 1, 4, 3, 5}), 0.8, 1e-15);
  EXPECT_EQ(SpearmanRho({1, 1, 1}, {1, 2, 3}), 0.0);
}

TEST(Fraction, ClopperPearsonAsRsBinomTest) {
  // R: binom.test(682, 925) gives the 95 % interval 0.7076683 0.7654066 (its ?binom.test
  // example, Mendel's peas).
  const Interval i = ClopperPearsonInterval(682, 925);
  EXPECT_NEAR(i.low, 0.7076683, 5e-8);
  EXPECT_NEAR(i.high, 0.7654066, 5e-8);
  // Closed forms at the ends: k = 0 gives [0, 1 - (alpha/2)^(1/n)], k = n [(alpha/2)^(1/n), 1].
  EXPECT_NEAR(ClopperPearsonInterval(0, 20).high, 1.0 - std::pow(0.025, 1.0 / 20), 1e-12);
  EXPECT_NEAR(ClopperPearsonInterval(20, 20).low, std::pow(0.025, 1.0 / 20), 1e-12);
}

TEST(Fraction, WilsonScoreInterval) {
  // k = 0: [0, z^2 / (n + z^2)].
  const double z = 1.959963984540054;
  EXPECT_NEAR(WilsonInterval(0, 10).high, z * z / (10 + z * z), 1e-12);
  EXPECT_EQ(WilsonInterval(0, 10).low, 0.0);
  // 95 of 100: centre (0.95 + z^2/200) / (1 + z^2/100), half width z/(1 + z^2/100)
  // sqrt(0.95 * 0.05 / 100 + z^2 / 40000): [0.8882, 0.9785] (Newcombe 1998, method 3 form).
  const Interval i = WilsonInterval(95, 100);
  EXPECT_NEAR(i.low, 0.8882, 1e-4);
  EXPECT_NEAR(i.high, 0.9785, 1e-4);
  EXPECT_THROW(WilsonInterval(3, 2), std::invalid_argument);
}

}  // namespace
}  // namespace teleop::sim::stats
