// UpperBoundInterpolated (the O(1) search of polylines and sampled speed profiles) against
// std::upper_bound, and SampledSpeed against a plain binary search, on random queries.
#include <teleop/core/sorted_search.hpp>
#include <teleop/core/speed_profile.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

namespace teleop::core {
namespace {

constexpr unsigned kSeed = 11u;

std::size_t Reference(const std::vector<double>& values, double x) {
  return static_cast<std::size_t>(std::upper_bound(values.begin(), values.end(), x) -
                                  values.begin());
}

/// Random queries below, inside and above the range, and every value itself.
void ExpectMatchesUpperBound(const std::vector<double>& values, std::mt19937& rng) {
  const double low = values.front() - 1.0;
  const double high = values.back() + 1.0;
  std::uniform_real_distribution<double> query(low, high);
  std::uniform_int_distribution<std::size_t> pick(0, values.size() - 1);
  for (int i = 0; i < 20000; ++i) {
    const double x = i % 3 == 0 ? values[pick(rng)] : query(rng);
    ASSERT_EQ(UpperBoundInterpolated(values.data(), values.size(), x), Reference(values, x))
        << "x = " << x << ", " << values.size() << " values";
  }
  for (double x :
       {values.front(), values.back(), low, high, std::numeric_limits<double>::quiet_NaN()}) {
    EXPECT_EQ(UpperBoundInterpolated(values.data(), values.size(), x), Reference(values, x));
  }
}

TEST(UpperBoundInterpolated, EvenlySpacedValuesMatchUpperBound) {
  std::mt19937 rng(kSeed);
  for (std::size_t n : {1u, 2u, 3u, 10u, 1000u, 100000u}) {
    std::vector<double> values(n);
    for (std::size_t i = 0; i < n; ++i) values[i] = static_cast<double>(i) / 7.0;
    ExpectMatchesUpperBound(values, rng);
  }
}

TEST(UpperBoundInterpolated, UnevenAndRepeatedValuesMatchUpperBound) {
  std::mt19937 rng(kSeed + 1);
  std::exponential_distribution<double> gap(1.0);
  for (std::size_t n : {2u, 5u, 100u, 10000u}) {
    // Random gaps, a geometric cluster (the guess far from the answer) and repeated values.
    std::vector<double> values(n);
    double value = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      if (i % 17 != 5) value += i < n / 2 ? gap(rng) : std::pow(1.5, static_cast<double>(i % 40));
      values[i] = value;
    }
    ExpectMatchesUpperBound(values, rng);
  }
}

TEST(SampledSpeed, InterpolatedLookupMatchesABinarySearch) {
  std::mt19937 rng(kSeed + 2);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  SampledSpeed sampled;
  double s = 0.0;
  for (int i = 0; i < 5000; ++i) {
    sampled.s.push_back(s);
    sampled.speed.push_back(0.3 * unit(rng));
    s += i % 100 < 50 ? 1e-5 : 3e-4 * unit(rng) + 1e-9;  // Uneven spacing.
  }
  for (double& value : sampled.s) value /= s;  // In [0, 1).
  const SpeedProfile profile = sampled;
  for (int i = 0; i < 20000; ++i) {
    const double query = 1.2 * unit(rng) - 0.1;
    double expected = 0.0;
    if (query <= sampled.s.front()) {
      expected = sampled.speed.front();
    } else if (query >= sampled.s.back()) {
      expected = sampled.speed.back();
    } else {
      const std::size_t k = Reference(sampled.s, query);
      const double w = (query - sampled.s[k - 1]) / (sampled.s[k] - sampled.s[k - 1]);
      expected = (1.0 - w) * sampled.speed[k - 1] + w * sampled.speed[k];
    }
    ASSERT_EQ(profile.At(query, Vec3::Zero()), expected) << "s = " << query;
  }
}

}  // namespace
}  // namespace teleop::core
