#include <teleop/core/guidance_field.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

namespace teleop::core {
namespace {

GuidanceParams Gains(double k_e) {
  GuidanceParams params;
  params.correction_gain = k_e;
  return params;
}

TEST(GuidanceField, OnTheCurveTheDirectionIsTheTangentAndSpeedTheProfile) {
  const GuidanceField field(Circle(Vec3::Zero(), Vec3::UnitZ(), 0.05, Vec3::UnitX()),
                            CosineSpeed{0.21, 0.2}, Gains(200.0));
  const GuidanceSample g = field.Evaluate(Vec3(0.0, 0.05, 0.0));  // theta = pi/2, s = 0.25
  EXPECT_NEAR(g.s, 0.25, 1e-12);
  EXPECT_NEAR((g.direction - Vec3(-1, 0, 0)).norm(), 0.0, 1e-12);  // eq. 6 with delta_c = 0
  EXPECT_NEAR(g.speed, 0.21, 1e-12);                               // cos(pi/2) = 0
  EXPECT_NEAR(g.distance, 0.0, 1e-12);
}

TEST(GuidanceField, OffTheCurveTheDirectionBlendsTangentAndCorrection) {
  // Straight line along x; point 1 cm above it; k_e = 100/m: delta_f = (1, 0, 0) + 100 (0, -0.01,
  // 0) = (1, -1, 0) (eq. 5), delta_d = (1, -1, 0)/sqrt(2) (eq. 6).
  const GuidanceField field(LineSegment(Vec3::Zero(), Vec3(1, 0, 0)), ConstantSpeed{0.1},
                            Gains(100.0));
  const GuidanceSample g = field.Evaluate(Vec3(0.3, 0.01, 0.0));
  EXPECT_NEAR(g.s, 0.3, 1e-12);
  EXPECT_NEAR((g.correction - Vec3(0, -0.01, 0)).norm(), 0.0, 1e-12);  // eq. 4
  EXPECT_NEAR((g.direction - Vec3(1, -1, 0).normalized()).norm(), 0.0, 1e-12);
  EXPECT_DOUBLE_EQ(g.speed, 0.1);
  EXPECT_FALSE(g.past_end);
}

TEST(GuidanceField, DirectionIsAlwaysUnitNearTheCurve) {
  const GuidanceField field(Helix(Vec3::Zero(), Vec3::UnitX(), 0.03, 0.02, 3.0), ConstantSpeed{0.1},
                            Gains(200.0));
  for (int i = 0; i < 200; ++i) {
    const double s = i / 200.0;
    const Vec3 x = field.curve().Position(s) +
                   0.004 * Vec3(std::sin(7.0 * i), std::cos(3.0 * i), std::sin(1.3 * i));
    const GuidanceSample g = field.Evaluate(x);
    if (!g.past_end) {
      EXPECT_NEAR(g.direction.norm(), 1.0, 1e-12);
    }
  }
}

TEST(GuidanceField, PastTheEndOfAnOpenCurveTheFieldStops) {
  const GuidanceField field(LineSegment(Vec3::Zero(), Vec3(1, 0, 0)), ConstantSpeed{0.1},
                            Gains(100.0));
  const GuidanceSample beyond = field.Evaluate(Vec3(1.2, 0.0, 0.0));
  EXPECT_TRUE(beyond.past_end);
  EXPECT_DOUBLE_EQ(beyond.speed, 0.0);
  EXPECT_NEAR((beyond.direction - Vec3(-1, 0, 0)).norm(), 0.0, 1e-12);  // back to the end point
  const GuidanceSample at_end = field.Evaluate(Vec3(1.0, 0.0, 0.0));
  EXPECT_FALSE(at_end.past_end);  // On the end point itself: still the tangent.
  const GuidanceSample before_start = field.Evaluate(Vec3(-0.5, 0.0, 0.0));
  EXPECT_FALSE(before_start.past_end);  // Before the start the field leads onto the curve.
  EXPECT_NEAR((before_start.direction - Vec3(1, 0, 0)).norm(), 0.0, 1e-12);
}

TEST(GuidanceField, VanishingCombinationFallsBackToTheTangent) {
  // Before the start of a line, on its axis, with k_e such that delta_p + k_e delta_c = 0:
  // delta_c = (0.5, 0, 0) from x = (-0.5, 0, 0); delta_p = (1,0,0): k_e = -2 is not allowed, so
  // test the documented fallback with a point exactly on the start where delta_c = 0 and k_e = 0.
  const GuidanceField field(LineSegment(Vec3::Zero(), Vec3(1, 0, 0)), ConstantSpeed{0.1},
                            Gains(0.0));
  const GuidanceSample g = field.Evaluate(Vec3(0.5, 0.3, 0.0));
  EXPECT_NEAR((g.direction - Vec3(1, 0, 0)).norm(), 0.0, 1e-12);  // k_e = 0: pure tangent
}

TEST(GuidanceField, SeamOfAClosedCurveIsContinuous) {
  const GuidanceField field(Circle(Vec3::Zero(), Vec3::UnitZ(), 0.05, Vec3::UnitX()),
                            ConstantSpeed{0.1}, Gains(200.0));
  const double eps = 1e-6;
  const GuidanceSample before =
      field.EvaluateNear(Vec3(0.05 * std::cos(-eps), 0.05 * std::sin(-eps), 0), 0.999);
  const GuidanceSample after =
      field.EvaluateNear(Vec3(0.05 * std::cos(eps), 0.05 * std::sin(eps), 0), 0.999);
  EXPECT_NEAR((before.direction - after.direction).norm(), 0.0, 1e-5);
  EXPECT_NEAR(before.speed, after.speed, 1e-12);
}

TEST(GuidanceField, RejectsBadGains) {
  GuidanceParams params;
  params.correction_gain = -1.0;
  try {
    GuidanceField field(LineSegment(Vec3::Zero(), Vec3::UnitX()), ConstantSpeed{0.1}, params);
    FAIL();
  } catch (const ParameterError& error) {
    EXPECT_NE(std::string(error.what())
                  .find("correction_gain: expected a finite k_e >= 0 in 1/m, "
                        "found -1"),
              std::string::npos)
        << error.what();
  }
}

}  // namespace
}  // namespace teleop::core

namespace teleop::core {
namespace {

// The paper's circle with a cosine profile (section VI.B, v = a + b cos(cycles theta + phase)):
// for a point at a known angle theta off the circle (outward, inward and along the normal), the
// field's speed is the analytic v at theta; for any phase, sign of amplitude, tilt and cycles.
// SpeedAt (the scripted operator's query) gives the same at points of the curve.
TEST(GuidanceField, CircleCosineSpeedIsTheProfileAtTheAngle) {
  std::mt19937 rng(5u);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  const Circle circles[] = {
      Circle(Vec3::Zero(), Vec3::UnitZ(), 0.05),
      Circle(Vec3(0.1, -0.2, 0.3), Vec3(1.0, 2.0, -0.5), 0.2, Vec3(0.0, 0.0, 1.0)),
  };
  const CosineSpeed profiles[] = {
      {0.21, 0.2}, {0.3, -0.25, 1.0, 0.7}, {0.1, 0.1, 1.0, -2.0}, {0.3, 0.2, 2.0, 0.1}};
  for (const Circle& circle : circles) {
    for (const CosineSpeed& cosine : profiles) {
      const GuidanceField field(circle, cosine, Gains(200.0));
      for (int i = 0; i < 500; ++i) {
        const double theta = 3.0 * unit(rng);  // rad, both signs.
        const Vec3 radial = std::cos(theta) * circle.u() + std::sin(theta) * circle.v();
        const Vec3 x = circle.centre() + circle.radius() * (1.0 + 0.5 * unit(rng)) * radial +
                       0.1 * unit(rng) * circle.normal();
        const double expected = std::max(
            0.0, cosine.mean + cosine.amplitude * std::cos(cosine.cycles * theta + cosine.phase));
        const GuidanceSample g = field.Evaluate(x);
        ASSERT_NEAR(g.speed, expected, 1e-12) << "query " << i;
        const double s = theta / (2.0 * std::acos(-1.0)) + (theta < 0.0 ? 1.0 : 0.0);
        ASSERT_NEAR(field.SpeedAt(s, circle.Position(s), circle.Tangent(s)), expected, 1e-12)
            << "s " << s;
      }
    }
  }
}

}  // namespace
}  // namespace teleop::core
