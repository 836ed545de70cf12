// The windowed helix query (the engine's query after its first step) against brute force over
// the window: small windows take the convex Newton path of Helix::ClosestInWindow (curve.cpp),
// large ones the general search. Minima inside the window and at either end are both exercised.
#include <teleop/core/curve.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

namespace teleop::core {
namespace {

/// The smallest distance from x to the helix over s in [s_min, s_max], by dense sampling
/// refined by golden-section search around the best sample.
double BruteForceDistance(const Helix& helix, const Vec3& x, double s_min, double s_max) {
  const int n = 4000;
  int best = 0;
  double best_d = 1e300;
  for (int i = 0; i <= n; ++i) {
    const double s = s_min + (s_max - s_min) * i / n;
    const double d = (helix.Position(s) - x).norm();
    if (d < best_d) {
      best_d = d;
      best = i;
    }
  }
  double a = s_min + (s_max - s_min) * std::max(0, best - 1) / n;
  double b = s_min + (s_max - s_min) * std::min(n, best + 1) / n;
  const double g = 0.5 * (std::sqrt(5.0) - 1.0);
  for (int k = 0; k < 100; ++k) {
    const double c = b - g * (b - a), d = a + g * (b - a);
    if ((helix.Position(c) - x).norm() < (helix.Position(d) - x).norm()) {
      b = d;
    } else {
      a = c;
    }
  }
  return std::min(best_d, (helix.Position(0.5 * (a + b)) - x).norm());
}

void ExpectWindowedMatchesBruteForce(const Helix& helix, double window, double spread) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> unit(0.0, 1.0), offset(-spread, spread);
  for (int i = 0; i < 300; ++i) {
    const double s_true = unit(rng);
    const Vec3 x = helix.Position(s_true) + Vec3(offset(rng), offset(rng), offset(rng));
    // Hints near the true parameter, and some a window or more away (minimum at a window end).
    const double hint = std::clamp(
        s_true + (i % 3 == 0 ? 1.5 : 0.3) * (unit(rng) - 0.5) * 2.0 * window / helix.Length(), 0.0,
        1.0);
    const CurvePoint p = helix.ClosestInWindow(x, hint, window);
    const double half = window / helix.Length();
    const double s_min = std::clamp(hint - half, 0.0, 1.0),
                 s_max = std::clamp(hint + half, 0.0, 1.0);
    ASSERT_GE(p.s, s_min - 1e-12) << i;
    ASSERT_LE(p.s, s_max + 1e-12) << i;
    EXPECT_NEAR(p.distance, BruteForceDistance(helix, x, s_min, s_max), 1e-9) << "query " << i;
    EXPECT_NEAR((p.position - helix.Position(p.s)).norm(), 0.0, 1e-12);
    EXPECT_NEAR((p.tangent - helix.Tangent(p.s)).norm(), 0.0, 1e-12);
    EXPECT_NEAR(p.distance, (p.position - x).norm(), 1e-15);
  }
}

TEST(HelixWindowTest, SmallWindowsMatchBruteForce) {
  // The engine benchmark's helix and window (convex path).
  ExpectWindowedMatchesBruteForce(Helix(Vec3::Zero(), Vec3::UnitX(), 0.03, 0.01, 5.0), 0.01, 0.003);
}

TEST(HelixWindowTest, TiltedLeftHandedHelixMatchesBruteForce) {
  ExpectWindowedMatchesBruteForce(
      Helix(Vec3(0.3, -0.2, 0.1), Vec3(1.0, 1.0, 0.0), 0.2, -0.05, 3.0, Vec3::UnitZ()), 0.05, 0.02);
}

TEST(HelixWindowTest, LargeWindowsAndFarQueriesMatchBruteForce) {
  // Windows of more than a turn and queries far off the curve fail the convexity test and take
  // the general search; the answer must agree either way.
  ExpectWindowedMatchesBruteForce(Helix(Vec3::Zero(), Vec3::UnitZ(), 0.05, 0.02, 4.0), 0.5, 0.05);
}

// The one Newton solver at its edges, against brute force over the window: queries on the axis
// (h' = c^2, every window convex), near it (the convexity test fails, the general search's windows
// take the solver), far outside the helix (h' ~ r rho, several local minima per window) and on
// the curve itself, with windows of a fraction of a turn to several turns and hints anywhere.
TEST(HelixWindowTest, AxisFarAndOnCurveQueriesMatchBruteForce) {
  const Vec3 base(0.01, 0.02, -0.03);
  const Helix helix(base, Vec3(0.2, 1.0, 0.3), 0.04, 0.015, 4.0);
  const Vec3 axis = Vec3(0.2, 1.0, 0.3).normalized();
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int i = 0; i < 400; ++i) {
    const double s_true = unit(rng);
    const Vec3 on_curve = helix.Position(s_true);
    const Vec3 on_axis = base + axis * axis.dot(on_curve - base);
    // On the axis, at rho = r / 20, at rho = 6 r, on the curve.
    const double radial_scale[] = {0.0, 0.05, 6.0, 1.0};
    const Vec3 x = on_axis + radial_scale[i % 4] * (on_curve - on_axis);
    const double window = helix.Length() * (0.002 + 0.4 * unit(rng));
    const double hint = unit(rng);
    const CurvePoint p = helix.ClosestInWindow(x, hint, window);
    const double half = window / helix.Length();
    const double s_min = std::clamp(hint - half, 0.0, 1.0);
    const double s_max = std::clamp(hint + half, 0.0, 1.0);
    ASSERT_GE(p.s, s_min - 1e-12) << i;
    ASSERT_LE(p.s, s_max + 1e-12) << i;
    EXPECT_NEAR(p.distance, BruteForceDistance(helix, x, s_min, s_max), 1e-9) << "query " << i;
    EXPECT_NEAR(p.distance, (p.position - x).norm(), 1e-15);
  }
}

// The engine's use: a walk along the helix, each query hinted by the previous answer. The fast
// path stops Newton's iteration on an error bound; the answer must be the root of
// h = (p(s) - x) . dp/ds to rounding: bisection of h's sign refined to the last bit around it.
TEST(HelixWindowTest, WalkAlongTheHelixFindsTheRootToRounding) {
  const Helix helix(Vec3::Zero(), Vec3::UnitX(), 0.03, 0.01, 5.0);
  double hint = 0.05;
  double worst = 0.0;
  for (int i = 0; i < 4000; ++i) {
    const double s_true = 0.05 + 0.0002 * i / helix.Length();
    const Vec3 x = helix.Position(s_true) + Vec3(0.0005 * std::sin(0.1 * i), 0.0003, 0.0);
    const CurvePoint p = helix.ClosestInWindow(x, hint, 0.01);
    hint = p.s;
    auto slope = [&](double s) { return (helix.Position(s) - x).dot(helix.Tangent(s)); };
    double low = p.s - 1e-6, high = p.s + 1e-6;
    ASSERT_LT(slope(low), 0.0) << i;
    ASSERT_GT(slope(high), 0.0) << i;
    for (int k = 0; k < 200 && high - low > 0.0; ++k) {
      const double mid = 0.5 * (low + high);
      if (mid <= low || mid >= high) break;
      (slope(mid) < 0.0 ? low : high) = mid;
    }
    worst = std::max(worst, std::abs(p.s - 0.5 * (low + high)));
  }
  EXPECT_LT(worst, 1e-14);  // In s; stopping after the first Newton step gives ~4e-9.
}

}  // namespace
}  // namespace teleop::core
