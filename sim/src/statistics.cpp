#include <teleop/sim/statistics.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>
#include <stdexcept>
#include <string>

namespace teleop::sim::stats {
namespace {
constexpr double kSqrtTwoPi = 2.5066282746310002;  // sqrt(2 pi)

void RequirePaired(const std::vector<double>& x, const std::vector<double>& y, const char* what) {
  if (x.size() != y.size()) {
    throw std::invalid_argument(std::string(what) +
                                ": expected paired samples of equal size, found " +
                                std::to_string(x.size()) + " and " + std::to_string(y.size()));
  }
}

std::vector<double> Differences(const std::vector<double>& x, const std::vector<double>& y) {
  std::vector<double> d(x.size());
  for (std::size_t i = 0; i < x.size(); ++i) d[i] = x[i] - y[i];
  return d;
}

// Continued fraction of the incomplete beta (Numerical Recipes 6.4, modified Lentz).
double BetaContinuedFraction(double a, double b, double x) {
  constexpr double kTiny = 1e-300;
  constexpr double kEps = 1e-15;
  const double qab = a + b, qap = a + 1.0, qam = a - 1.0;
  double c = 1.0;
  double d = 1.0 - qab * x / qap;
  if (std::abs(d) < kTiny) d = kTiny;
  d = 1.0 / d;
  double h = d;
  for (int m = 1; m <= 10000; ++m) {
    const double m2 = 2.0 * m;
    double aa = m * (b - m) * x / ((qam + m2) * (a + m2));
    d = 1.0 + aa * d;
    if (std::abs(d) < kTiny) d = kTiny;
    c = 1.0 + aa / c;
    if (std::abs(c) < kTiny) c = kTiny;
    d = 1.0 / d;
    h *= d * c;
    aa = -(a + m) * (qab + m) * x / ((a + m2) * (qap + m2));
    d = 1.0 + aa * d;
    if (std::abs(d) < kTiny) d = kTiny;
    c = 1.0 + aa / c;
    if (std::abs(c) < kTiny) c = kTiny;
    d = 1.0 / d;
    const double del = d * c;
    h *= del;
    if (std::abs(del - 1.0) < kEps) break;
  }
  return h;
}

}  // namespace

double NormalCdf(double z) { return 0.5 * std::erfc(-z / std::sqrt(2.0)); }

double NormalQuantile(double p) {
  if (!(p > 0.0 && p < 1.0)) {
    throw std::invalid_argument("NormalQuantile: expected p in (0, 1), found " + std::to_string(p));
  }
  // P. J. Acklam's approximation (relative error 1.15e-9), then one Halley step.
  static const double a[] = {-3.969683028665376e+01, 2.209460984245205e+02,  -2.759285104469687e+02,
                             1.383577518672690e+02,  -3.066479806614716e+01, 2.506628277459239e+00};
  static const double b[] = {-5.447609879822406e+01, 1.615858368580409e+02, -1.556989798598866e+02,
                             6.680131188771972e+01, -1.328068155288572e+01};
  static const double c[] = {-7.784894002430293e-03, -3.223964580411365e-01, -2.400758277161838e+00,
                             -2.549732539343734e+00, 4.374664141464968e+00,  2.938163982698783e+00};
  static const double d[] = {7.784695709041462e-03, 3.224671290700398e-01, 2.445134137142996e+00,
                             3.754408661907416e+00};
  const double low = 0.02425;
  double x;
  if (p < low) {
    const double q = std::sqrt(-2.0 * std::log(p));
    x = (((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
        ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1.0);
  } else if (p <= 1.0 - low) {
    const double q = p - 0.5, r = q * q;
    x = (((((a[0] * r + a[1]) * r + a[2]) * r + a[3]) * r + a[4]) * r + a[5]) * q /
        (((((b[0] * r + b[1]) * r + b[2]) * r + b[3]) * r + b[4]) * r + 1.0);
  } else {
    const double q = std::sqrt(-2.0 * std::log(1.0 - p));
    x = -(((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
        ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1.0);
  }
  const double e = NormalCdf(x) - p;
  const double u = e * kSqrtTwoPi * std::exp(0.5 * x * x);
  return x - u / (1.0 + 0.5 * x * u);
}

double IncompleteBeta(double a, double b, double x) {
  if (!(a > 0.0 && b > 0.0) || !(x >= 0.0 && x <= 1.0)) {
    throw std::invalid_argument("IncompleteBeta: expected a, b > 0 and x in [0, 1]");
  }
  if (x == 0.0 || x == 1.0) return x;
  const double front = std::exp(std::lgamma(a + b) - std::lgamma(a) - std::lgamma(b) +
                                a * std::log(x) + b * std::log1p(-x));
  if (x < (a + 1.0) / (a + b + 2.0)) return front * BetaContinuedFraction(a, b, x) / a;
  return 1.0 - front * BetaContinuedFraction(b, a, 1.0 - x) / b;
}

double BetaQuantile(double a, double b, double p) {
  if (!(p >= 0.0 && p <= 1.0)) {
    throw std::invalid_argument("BetaQuantile: expected p in [0, 1], found " + std::to_string(p));
  }
  double lo = 0.0, hi = 1.0;
  for (int i = 0; i < 200 && hi - lo > 1e-15; ++i) {
    const double mid = 0.5 * (lo + hi);
    (IncompleteBeta(a, b, mid) < p ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

double StudentTCdf(double t, double df) {
  if (!(df > 0.0)) {
    throw std::invalid_argument("StudentTCdf: expected df > 0, found " + std::to_string(df));
  }
  if (std::isinf(t)) return t > 0 ? 1.0 : 0.0;
  const double tail = 0.5 * IncompleteBeta(0.5 * df, 0.5, df / (df + t * t));
  return t >= 0.0 ? 1.0 - tail : tail;
}

double StudentTQuantile(double p, double df) {
  if (!(p > 0.0 && p < 1.0)) {
    throw std::invalid_argument("StudentTQuantile: expected p in (0, 1), found " +
                                std::to_string(p));
  }
  double lo = -1.0, hi = 1.0;
  while (StudentTCdf(lo, df) > p) lo *= 2.0;
  while (StudentTCdf(hi, df) < p) hi *= 2.0;
  for (int i = 0; i < 200 && hi - lo > 1e-13 * std::max(1.0, std::abs(hi)); ++i) {
    const double mid = 0.5 * (lo + hi);
    (StudentTCdf(mid, df) < p ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

Summary Describe(const std::vector<double>& values) {
  Summary s;
  s.n = static_cast<int>(values.size());
  if (values.empty()) return s;
  s.mean = std::accumulate(values.begin(), values.end(), 0.0) / s.n;
  if (s.n > 1) {
    double sum = 0.0;
    for (double v : values) sum += (v - s.mean) * (v - s.mean);
    s.sd = std::sqrt(sum / (s.n - 1));
  }
  return s;
}

std::vector<double> SignedRankCounts(int n) {
  const int total = n * (n + 1) / 2;
  std::vector<double> count(static_cast<std::size_t>(total) + 1, 0.0);
  count[0] = 1.0;
  int reach = 0;
  for (int rank = 1; rank <= n; ++rank) {
    reach += rank;
    for (int w = reach; w >= rank; --w) count[w] += count[w - rank];
  }
  return count;
}

WilcoxonResult WilcoxonSignedRank(const std::vector<double>& differences) {
  std::vector<double> d;
  for (double v : differences) {
    if (!std::isfinite(v)) {
      throw std::invalid_argument("WilcoxonSignedRank: expected finite differences, found " +
                                  std::to_string(v));
    }
    if (v != 0.0) d.push_back(v);
  }
  WilcoxonResult r;
  r.n = static_cast<int>(d.size());
  if (r.n == 0) return r;
  // Midranks of |d|.
  std::vector<std::size_t> order(d.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(),
            [&](std::size_t a, std::size_t b) { return std::abs(d[a]) < std::abs(d[b]); });
  std::vector<double> rank(d.size());
  double tie_term = 0.0;  // sum of t^3 - t over tie groups.
  bool ties = false;
  for (std::size_t i = 0; i < order.size();) {
    std::size_t j = i;
    while (j + 1 < order.size() && std::abs(d[order[j + 1]]) == std::abs(d[order[i]])) ++j;
    const double mid = 0.5 * static_cast<double>(i + j) + 1.0;
    for (std::size_t k = i; k <= j; ++k) rank[order[k]] = mid;
    const double t = static_cast<double>(j - i + 1);
    if (t > 1.0) ties = true;
    tie_term += t * t * t - t;
    i = j + 1;
  }
  for (std::size_t i = 0; i < d.size(); ++i) (d[i] > 0.0 ? r.w_plus : r.w_minus) += rank[i];
  const double n = r.n;
  const double total = n * (n + 1.0) / 2.0;
  r.rank_biserial = (r.w_plus - r.w_minus) / total;
  r.exact = r.n <= 50 && !ties;
  if (r.exact) {
    const std::vector<double> count = SignedRankCounts(r.n);
    const double all = std::ldexp(1.0, r.n);
    const int v = static_cast<int>(std::lround(r.w_plus));
    double below = 0.0, above = 0.0;  // P(V <= v), P(V >= v)
    for (int w = 0; w < static_cast<int>(count.size()); ++w) {
      if (w <= v) below += count[w];
      if (w >= v) above += count[w];
    }
    r.p_less = below / all;
    r.p_greater = above / all;
    r.p_two_sided = std::min(1.0, 2.0 * std::min(r.p_less, r.p_greater));
    return r;
  }
  const double mean = total / 2.0;
  const double sigma = std::sqrt(n * (n + 1.0) * (2.0 * n + 1.0) / 24.0 - tie_term / 48.0);
  const double diff = r.w_plus - mean;
  if (sigma == 0.0) return r;
  const double correction = diff > 0 ? 0.5 : (diff < 0 ? -0.5 : 0.0);
  r.z = (diff - correction) / sigma;
  r.p_two_sided = std::min(1.0, 2.0 * std::min(NormalCdf(r.z), NormalCdf(-r.z)));
  r.p_less = NormalCdf((diff + 0.5) / sigma);
  r.p_greater = 1.0 - NormalCdf((diff - 0.5) / sigma);
  return r;
}

WilcoxonResult WilcoxonSignedRank(const std::vector<double>& x, const std::vector<double>& y) {
  RequirePaired(x, y, "WilcoxonSignedRank");
  return WilcoxonSignedRank(Differences(x, y));
}

PermutationResult PairedPermutationTest(const std::vector<double>& x, const std::vector<double>& y,
                                        std::uint64_t seed, int resamples, int exact_limit) {
  RequirePaired(x, y, "PairedPermutationTest");
  if (exact_limit > 24 || resamples < 1) {
    throw std::invalid_argument(
        "PairedPermutationTest: expected exact_limit <= 24 and resamples >= 1, found " +
        std::to_string(exact_limit) + " and " + std::to_string(resamples));
  }
  const std::vector<double> d = Differences(x, y);
  PermutationResult r;
  if (d.empty()) return r;
  const double observed = std::accumulate(d.begin(), d.end(), 0.0);
  r.mean_difference = observed / static_cast<double>(d.size());
  double scale = 0.0;
  for (double v : d) scale += std::abs(v);
  const double threshold = std::abs(observed) - 1e-12 * scale;  // ties with |observed| count.
  if (static_cast<int>(d.size()) <= exact_limit) {
    r.exact = true;
    const std::uint64_t patterns = std::uint64_t{1} << d.size();
    std::uint64_t hits = 0;
    for (std::uint64_t mask = 0; mask < patterns; ++mask) {
      double sum = 0.0;
      for (std::size_t i = 0; i < d.size(); ++i) sum += (mask >> i & 1u) ? -d[i] : d[i];
      if (std::abs(sum) >= threshold) ++hits;
    }
    r.p_two_sided = static_cast<double>(hits) / static_cast<double>(patterns);
    return r;
  }
  std::mt19937_64 random(seed);
  std::uint64_t hits = 0;
  for (int k = 0; k < resamples; ++k) {
    double sum = 0.0;
    std::uint64_t bits = 0;
    for (std::size_t i = 0; i < d.size(); ++i) {
      if (i % 64 == 0) bits = random();
      sum += (bits & 1u) ? -d[i] : d[i];
      bits >>= 1;
    }
    if (std::abs(sum) >= threshold) ++hits;
  }
  r.resamples = resamples;
  r.p_two_sided = static_cast<double>(hits + 1) / static_cast<double>(resamples + 1);
  return r;
}

double CohensDz(const std::vector<double>& x, const std::vector<double>& y) {
  RequirePaired(x, y, "CohensDz");
  const Summary s = Describe(Differences(x, y));
  if (s.sd == 0.0) {
    return s.mean == 0.0 ? 0.0 : std::copysign(std::numeric_limits<double>::infinity(), s.mean);
  }
  return s.mean / s.sd;
}

SlopeResult OlsSlope(const std::vector<double>& x, const std::vector<double>& y, double level) {
  RequirePaired(x, y, "OlsSlope");
  if (x.size() < 3) {
    throw std::invalid_argument("OlsSlope: expected at least 3 points, found " +
                                std::to_string(x.size()));
  }
  if (!(level > 0.0 && level < 1.0)) {
    throw std::invalid_argument("OlsSlope: expected a level in (0, 1), found " +
                                std::to_string(level));
  }
  SlopeResult r;
  r.n = static_cast<int>(x.size());
  const double mx = Describe(x).mean, my = Describe(y).mean;
  double sxx = 0.0, sxy = 0.0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    sxx += (x[i] - mx) * (x[i] - mx);
    sxy += (x[i] - mx) * (y[i] - my);
  }
  if (sxx == 0.0) throw std::invalid_argument("OlsSlope: expected x not all equal");
  r.slope = sxy / sxx;
  r.intercept = my - r.slope * mx;
  double sse = 0.0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    const double e = y[i] - r.intercept - r.slope * x[i];
    sse += e * e;
  }
  const double df = r.n - 2.0;
  r.se = std::sqrt(sse / df / sxx);
  const double q = StudentTQuantile(0.5 + 0.5 * level, df);
  r.ci_low = r.slope - q * r.se;
  r.ci_high = r.slope + q * r.se;
  if (r.se > 0.0) {
    r.t = r.slope / r.se;
    r.p_two_sided = 2.0 * StudentTCdf(-std::abs(r.t), df);
  } else {
    r.t = r.slope == 0.0 ? 0.0 : std::copysign(std::numeric_limits<double>::infinity(), r.slope);
    r.p_two_sided = r.slope == 0.0 ? 1.0 : 0.0;
  }
  return r;
}

namespace {
std::vector<double> Midranks(const std::vector<double>& v) {
  std::vector<std::size_t> order(v.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return v[a] < v[b]; });
  std::vector<double> rank(v.size());
  for (std::size_t i = 0; i < order.size();) {
    std::size_t j = i;
    while (j + 1 < order.size() && v[order[j + 1]] == v[order[i]]) ++j;
    for (std::size_t k = i; k <= j; ++k) rank[order[k]] = 0.5 * static_cast<double>(i + j) + 1.0;
    i = j + 1;
  }
  return rank;
}
}  // namespace

double SpearmanRho(const std::vector<double>& x, const std::vector<double>& y) {
  RequirePaired(x, y, "SpearmanRho");
  if (x.size() < 2) throw std::invalid_argument("SpearmanRho: expected at least 2 pairs");
  const std::vector<double> rx = Midranks(x), ry = Midranks(y);
  const double m = (static_cast<double>(x.size()) + 1.0) / 2.0;
  double sxy = 0.0, sxx = 0.0, syy = 0.0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    sxy += (rx[i] - m) * (ry[i] - m);
    sxx += (rx[i] - m) * (rx[i] - m);
    syy += (ry[i] - m) * (ry[i] - m);
  }
  if (sxx == 0.0 || syy == 0.0) return 0.0;
  return sxy / std::sqrt(sxx * syy);
}

namespace {
void RequireFraction(int k, int n, double level, const char* what) {
  if (n < 1 || k < 0 || k > n || !(level > 0.0 && level < 1.0)) {
    throw std::invalid_argument(std::string(what) +
                                ": expected 0 <= k <= n, n >= 1, level in (0, 1), found k = " +
                                std::to_string(k) + ", n = " + std::to_string(n));
  }
}
}  // namespace

Interval WilsonInterval(int k, int n, double level) {
  RequireFraction(k, n, level, "WilsonInterval");
  const double z = NormalQuantile(0.5 + 0.5 * level);
  const double nn = n, p = k / nn, z2 = z * z;
  const double centre = (p + z2 / (2.0 * nn)) / (1.0 + z2 / nn);
  const double half = z / (1.0 + z2 / nn) * std::sqrt(p * (1.0 - p) / nn + z2 / (4.0 * nn * nn));
  return {k == 0 ? 0.0 : centre - half, k == n ? 1.0 : centre + half};
}

Interval ClopperPearsonInterval(int k, int n, double level) {
  RequireFraction(k, n, level, "ClopperPearsonInterval");
  const double alpha = 1.0 - level;
  Interval i;
  i.low = k == 0 ? 0.0 : BetaQuantile(k, n - k + 1.0, alpha / 2.0);
  i.high = k == n ? 1.0 : BetaQuantile(k + 1.0, n - k, 1.0 - alpha / 2.0);
  return i;
}

}  // namespace teleop::sim::stats
