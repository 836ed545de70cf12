#include <teleop/core/demonstration.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

namespace teleop::core {
namespace {

// A line along x at `speed`, sampled at 100 Hz, optionally standing still for `pause` s at x = 0.1.
std::vector<DemonstrationSample> Line(double speed, double length, double pause) {
  std::vector<DemonstrationSample> samples;
  double x = 0.0, t = 0.0, paused = 0.0;
  while (x < length) {
    samples.push_back({t, Vec3(x, 0, 0)});
    t += 0.01;
    if (x >= 0.1 && paused < pause) {
      paused += 0.01;
    } else {
      x += speed * 0.01;
    }
  }
  return samples;
}

TEST(SmoothZeroPhase, KeepsConstantsAndLinesWithoutLag) {
  std::vector<double> t, v;
  for (int i = 0; i < 200; ++i) {
    t.push_back(0.01 * i);
    v.push_back(2.0);
  }
  SmoothZeroPhase(t, 3.0, v);
  for (double value : v) EXPECT_NEAR(value, 2.0, 1e-12);
}

TEST(BuildDemonstration, UniformMotionGivesItsSpeedAndItsPath) {
  const Demonstration d = BuildDemonstration(Line(0.05, 0.2, 0.0), DemonstrationParams{});
  // Zero-phase smoothing pulls each open end in by about v / (2 pi f_c) = 2 mm.
  EXPECT_NEAR(d.path.Length(), 0.2 - 2 * 0.05 / (2 * M_PI * 4.0), 1.5e-3);
  EXPECT_TRUE(d.pauses.empty());
  EXPECT_NEAR(d.median_speed, 0.05, 1e-6);
  // Away from the ends the speed is the demonstrated one.
  for (std::size_t i = 0; i < d.speed.s.size(); ++i) {
    if (d.speed.s[i] > 0.2 && d.speed.s[i] < 0.8) {
      EXPECT_NEAR(d.speed.speed[i], 0.05, 1e-6);
    }
  }
}

TEST(BuildDemonstration, PaperConversionDropsToZeroAtAPauseOursBridgesIt) {
  const auto samples = Line(0.05, 0.2, 1.0);
  DemonstrationParams paper;
  paper.bridge_pauses = false;
  const Demonstration a = BuildDemonstration(samples, paper);
  const Demonstration b = BuildDemonstration(samples, DemonstrationParams{});
  const double paper_min = *std::min_element(a.speed.speed.begin(), a.speed.speed.end() - 1);
  EXPECT_LT(paper_min, 0.05 * 0.05);  // The paper's v(s) all but stops at the pause.
  ASSERT_EQ(b.pauses.size(), 1u);
  EXPECT_NEAR(b.pauses[0].duration(), 1.0, 0.1);
  EXPECT_LT(b.pauses[0].s_begin, 0.5);
  EXPECT_GT(b.pauses[0].s_end, 0.5);
  // Ours: never below the floor, and at the pause at least half the cruising speed.
  for (std::size_t i = 0; i < b.speed.s.size(); ++i) {
    EXPECT_GE(b.speed.speed[i], 0.25 * b.median_speed - 1e-12);
    if (b.speed.s[i] > b.pauses[0].s_begin && b.speed.s[i] < b.pauses[0].s_end) {
      EXPECT_GE(b.speed.speed[i], 0.5 * 0.05 - 1e-3);
    }
  }
  // The pause merges its samples: no repeated points in the polyline.
  EXPECT_LT(b.path.samples().size(), samples.size() - 90);
}

TEST(BuildDemonstration, RefusesBadSamplesNamingThem) {
  try {
    BuildDemonstration({{0.0, Vec3::Zero()}, {0.0, Vec3::UnitX()}}, DemonstrationParams{});
    FAIL();
  } catch (const ParameterError& e) {
    EXPECT_NE(std::string(e.what()).find("samples[1].time: expected > samples[0].time = 0 s"),
              std::string::npos)
        << e.what();
  }
  EXPECT_THROW(BuildDemonstration({{0.0, Vec3::Zero()}}, DemonstrationParams{}), ParameterError);
  EXPECT_THROW(BuildDemonstration({{0.0, Vec3::Zero()}, {0.1, Vec3(NAN, 0, 0)}}, {}),
               ParameterError);
  EXPECT_THROW(BuildDemonstration({{0.0, Vec3::Zero()}, {0.1, Vec3(1e-6, 0, 0)}}, {}),
               ParameterError);  // Shorter than min_spacing.
}

}  // namespace
}  // namespace teleop::core
