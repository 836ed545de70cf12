#pragma once
// Statistics as section VI would report them over a population of simulated operators
// (docs/results-experiments.md): descriptive summaries, paired tests with effect sizes, the trend
// over trials as an OLS slope, and intervals for a fraction. Pure: no I/O, deterministic (the
// permutation test takes its seed).

#include <cstdint>
#include <vector>

namespace teleop::sim::stats {

// --- Distributions ---
/// Standard normal CDF Phi(z).
double NormalCdf(double z);
/// Phi^-1(p), p in (0, 1) (Acklam's rational approximation refined by one Halley step,
/// |error| < 1e-12).
double NormalQuantile(double p);
/// Regularised incomplete beta I_x(a, b), a, b > 0, x in [0, 1] (continued fraction, Lentz).
double IncompleteBeta(double a, double b, double x);
/// x with I_x(a, b) = p (bisection to 1e-14).
double BetaQuantile(double a, double b, double p);
/// Student t CDF with `df` > 0 degrees of freedom.
double StudentTCdf(double t, double df);
/// t with StudentTCdf(t, df) = p, p in (0, 1).
double StudentTQuantile(double p, double df);

// --- Descriptive ---
struct Summary {
  int n = 0;
  double mean = 0.0;
  double sd = 0.0;  ///< Sample standard deviation (n - 1); 0 for n < 2.
};
Summary Describe(const std::vector<double>& values);

// --- Paired tests: differences d_i = x_i - y_i ---
struct WilcoxonResult {
  int n = 0;             ///< Pairs with d_i != 0 (zeros are dropped, Wilcoxon's convention).
  double w_plus = 0.0;   ///< Sum of the ranks of positive d_i (R's V).
  double w_minus = 0.0;  ///< Sum of the ranks of negative d_i.
  bool exact = false;    ///< Exact null distribution (n <= 50, no ties) or normal approximation.
  double z = 0.0;        ///< Normal approximation's z (tie and continuity corrected); 0 if exact.
  double p_two_sided = 1.0;
  double p_less = 1.0;     ///< H1: x tends to be smaller than y.
  double p_greater = 1.0;  ///< H1: x tends to be larger than y.
  /// Matched-pairs rank-biserial correlation (W+ - W-) / (W+ + W-), in [-1, 1] (Kerby 2014).
  double rank_biserial = 0.0;
};
/// Wilcoxon signed-rank test of x against y (paired, equal sizes; throws std::invalid_argument
/// otherwise). As R's wilcox.test(x, y, paired = TRUE): exact when n <= 50 and no ties among
/// |d_i|, else the normal approximation with the tie correction of the variance and a continuity
/// correction of 0.5.
WilcoxonResult WilcoxonSignedRank(const std::vector<double>& x, const std::vector<double>& y);
/// One-sample form: the differences themselves against 0.
WilcoxonResult WilcoxonSignedRank(const std::vector<double>& differences);
/// Exact null distribution of W+ for n untied ranks 1..n: count[w] of the 2^n sign patterns,
/// w = 0 .. n(n+1)/2 (dynamic programming). For tests and the exact p-values.
std::vector<double> SignedRankCounts(int n);

struct PermutationResult {
  double mean_difference = 0.0;  ///< mean(d), in the unit of x.
  double p_two_sided = 1.0;      ///< P(|mean(d*)| >= |mean(d)|) under random sign flips.
  bool exact = false;            ///< All 2^n sign patterns (n <= exact_limit) or Monte Carlo.
  int resamples = 0;             ///< Monte Carlo sign patterns drawn (0 when exact).
};
/// Paired sign-flip permutation test of mean(x - y) = 0. Exact enumeration for n <= exact_limit
/// (at most 24), else `resamples` random sign patterns from std::mt19937_64(seed), p =
/// (hits + 1) / (resamples + 1) (Phipson & Smyth 2010).
PermutationResult PairedPermutationTest(const std::vector<double>& x, const std::vector<double>& y,
                                        std::uint64_t seed = 1, int resamples = 20000,
                                        int exact_limit = 16);

/// Cohen's d_z = mean(d) / sd(d) of paired differences (0 when sd = 0 and mean = 0).
double CohensDz(const std::vector<double>& x, const std::vector<double>& y);

// --- Trend ---
struct SlopeResult {
  int n = 0;
  double slope = 0.0, intercept = 0.0;  ///< y = intercept + slope x.
  double se = 0.0;                      ///< Standard error of the slope.
  double t = 0.0;                       ///< slope / se, df = n - 2.
  double p_two_sided = 1.0;             ///< Test of slope = 0.
  double ci_low = 0.0, ci_high = 0.0;   ///< Confidence interval of the slope at `level`.
};
/// Ordinary least squares of y on x (n >= 3, x not all equal; throws std::invalid_argument).
SlopeResult OlsSlope(const std::vector<double>& x, const std::vector<double>& y,
                     double level = 0.95);

/// Spearman's rank correlation (midranks for ties; Pearson's r of the ranks); 0 when either
/// sample is constant. Throws std::invalid_argument on unequal sizes or fewer than 2 values.
double SpearmanRho(const std::vector<double>& x, const std::vector<double>& y);

// --- A fraction k of n ---
struct Interval {
  double low = 0.0, high = 1.0;
};
/// Wilson score interval (no continuity correction) at `level`.
Interval WilsonInterval(int k, int n, double level = 0.95);
/// Clopper-Pearson ("exact") interval at `level`, as R's binom.test.
Interval ClopperPearsonInterval(int k, int n, double level = 0.95);

}  // namespace teleop::sim::stats
