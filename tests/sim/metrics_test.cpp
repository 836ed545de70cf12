#include <teleop/sim/metrics.hpp>

#include <gtest/gtest.h>

#include <cmath>

namespace teleop::sim {
namespace {

TEST(SpeedMatchingError, ConstantOffsetIsOffsetTimesLength) {
  // v_u = 0.1 m/s, v_d = 0.2 m/s over [0, 0.1] m: Err = 0.1 * 0.1 = 0.01 m^2/s.
  std::vector<double> x, v;
  for (int i = 0; i <= 100; ++i) {
    x.push_back(-0.01 + 0.0012 * i);
    v.push_back(0.1);
  }
  EXPECT_NEAR(SpeedMatchingError(
                  x, v, [](double) { return 0.2; }, 0.0, 0.1),
              0.01, 1e-12);
}

TEST(SpeedMatchingError, LinearProfileAgainstStandingStillIsTriangle) {
  // v_d(x) = x, the user never moves past x0: Err = integral_0^xf x dx = xf^2 / 2.
  const std::vector<double> x = {0.0, 0.0}, v = {0.0, 0.0};
  EXPECT_NEAR(SpeedMatchingError(
                  x, v, [](double at) { return at; }, 0.0, 0.3),
              0.045, 1e-9);
}

TEST(SpeedMatchingError, ShortTrialPaysForTheRest) {
  // Exact speed up to x = 0.05, then stops: the rest [0.05, 0.1] counts with v_u = 0.
  const std::vector<double> x = {0.0, 0.05}, v = {0.2, 0.2};
  EXPECT_NEAR(SpeedMatchingError(
                  x, v, [](double) { return 0.2; }, 0.0, 0.1),
              0.01, 1e-12);
}

TEST(SpeedMatchingError, RejectsMismatchedInput) {
  EXPECT_THROW(SpeedMatchingError(
                   {0.0}, {}, [](double) { return 0.0; }, 0.0, 1.0),
               std::invalid_argument);
  EXPECT_THROW(SpeedMatchingError(
                   {}, {}, [](double) { return 0.0; }, 1.0, 1.0),
               std::invalid_argument);
}

core::GuidanceField StraightReference(double speed) {
  return core::GuidanceField(core::LineSegment(core::Vec3::Zero(), core::Vec3(1, 0, 0)),
                             core::ConstantSpeed{speed}, core::GuidanceParams{});
}

std::vector<MotionSample> Parallel(double offset, double speed, double duration) {
  std::vector<MotionSample> motion;
  for (int i = 0; i <= 1000; ++i) {
    const double t = duration * i / 1000.0;
    motion.push_back({t, core::Vec3(0.1 + speed * t, offset, 0.0), core::Vec3(speed, 0, 0)});
  }
  return motion;
}

TEST(TrajectoryMatchingErrors, ParallelOffsetAtTheRightSpeed) {
  // 1 cm beside the reference at its speed: Err_p = 0.01 m, Err_s = 0.
  const TrajectoryErrors e =
      TrajectoryMatchingErrors(StraightReference(0.1), Parallel(0.01, 0.1, 5));
  EXPECT_NEAR(e.position, 0.01, 1e-12);
  EXPECT_NEAR(e.speed, 0.0, 1e-12);
  EXPECT_NEAR(e.duration, 5.0, 1e-12);
}

TEST(TrajectoryMatchingErrors, TooFastIntegratesTheSpeedDifferenceOverTime) {
  // Twice the speed for 2 s: Err_s = |0.1 - 0.2| * 2 s = 0.2 m; Err_p does not depend on speed.
  const TrajectoryErrors e =
      TrajectoryMatchingErrors(StraightReference(0.1), Parallel(0.02, 0.2, 2));
  EXPECT_NEAR(e.speed, 0.2, 1e-12);
  EXPECT_NEAR(e.position, 0.02, 1e-12);
}

TEST(TrajectoryMatchingErrors, NormIsEuclidean) {
  // Offset (0.03, 0.04) across the line: distance 0.05 m.
  std::vector<MotionSample> motion = Parallel(0.03, 0.1, 1);
  for (auto& m : motion) m.position.z() = 0.04;
  EXPECT_NEAR(TrajectoryMatchingErrors(StraightReference(0.1), motion).position, 0.05, 1e-12);
}

TEST(TrajectoryMatchingErrors, AnUnfinishedTrialPaysForTheRestAsEquationTwentyThreeDoes) {
  // 1 cm beside the 1 m line at its 0.1 m/s for 5 s: stops at s = 0.6. The rest, 0.4 m at
  // 0.1 m/s, takes T_rest = 4 s with the user standing at (0.6, 0.01, 0): Err_s' = 0 + 0.4 m,
  // Err_p' = (5 s * 0.01 m + 10 s/m * integral_0^0.4 sqrt(u^2 + a^2) du) / (5 s + 4 s), a = 0.01.
  const TrajectoryErrors e =
      TrajectoryMatchingErrors(StraightReference(0.1), Parallel(0.01, 0.1, 5));
  EXPECT_FALSE(e.finished);
  EXPECT_NEAR(e.final_s, 0.6, 1e-9);
  EXPECT_NEAR(e.speed_completed, 0.4, 1e-9);
  const double a = 0.01, u = 0.4;
  const double rest = 0.5 * (u * std::sqrt(u * u + a * a) + a * a * std::asinh(u / a));
  EXPECT_NEAR(e.position_completed, (5.0 * 0.01 + 10.0 * rest) / 9.0, 1e-7);
  // The plain eq. 24-25 are unchanged, and a trial that reaches the end pays nothing more.
  EXPECT_NEAR(e.position, 0.01, 1e-12);
  std::vector<MotionSample> full;
  for (int i = 0; i <= 1000; ++i) {
    const double t = 10.0 * i / 1000.0;
    full.push_back({t, core::Vec3(0.1 * t, 0.01, 0.0), core::Vec3(0.1, 0, 0)});
  }
  const TrajectoryErrors f = TrajectoryMatchingErrors(StraightReference(0.1), full);
  EXPECT_TRUE(f.finished);
  EXPECT_EQ(f.position_completed, f.position);
  EXPECT_EQ(f.speed_completed, f.speed);
}

TEST(Summarise, MeanAndSampleStandardDeviation) {
  const MeanStd s = Summarise({1.0, 2.0, 3.0, 4.0});
  EXPECT_DOUBLE_EQ(s.mean, 2.5);
  EXPECT_NEAR(s.std, std::sqrt(5.0 / 3.0), 1e-15);
}

}  // namespace
}  // namespace teleop::sim
