// The one trajectory description (core/trajectory_spec.hpp): its checks name the key, the
// expected and the found value, equal the constructors' checks, and its builder gives the very
// field the constructors gave when they were called field by field (the configuration's old
// path), checked at random points (fixed seed) and against a brute-force closest point.
#include <teleop/core/trajectory_spec.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>

namespace teleop::core {
namespace {

bool Contains(const ProblemList& problems, const std::string& text) {
  for (const auto& p : problems.problems()) {
    if (p.find(text) != std::string::npos) return true;
  }
  return false;
}

std::string Joined(const ProblemList& problems) {
  std::string text;
  for (const auto& p : problems.problems()) text += p + "\n";
  return text;
}

// One description of each curve kind, with members away from the defaults.
CurveSpec Line() {
  CurveSpec c;
  c.kind = CurveKind::kLine;
  c.start = Vec3(0.01, -0.02, 0.03);
  c.end = Vec3(0.12, 0.05, -0.01);
  return c;
}
CurveSpec CircleSpec() {
  CurveSpec c;
  c.kind = CurveKind::kCircle;
  c.centre = Vec3(0.01, 0.02, -0.01);
  c.normal = Vec3(0.2, 0.1, 1.0);
  c.radius = 0.07;
  c.reference = Vec3(1.0, 1.0, 0.0);
  return c;
}
CurveSpec HelixSpec() {
  CurveSpec c;
  c.kind = CurveKind::kHelix;
  c.base = Vec3(0.0, 0.01, 0.0);
  c.axis = Vec3(0.0, 0.3, 1.0);
  c.radius = 0.03;
  c.pitch = 0.015;
  c.turns = 2.5;
  c.reference = Vec3(0.0, 0.0, 1.0);  // Not along the axis: its projection gives s = 0.
  return c;
}
CurveSpec PolylineSpec(bool closed) {
  CurveSpec c;
  c.kind = CurveKind::kPolyline;
  c.closed = closed;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> noise(-0.004, 0.004);
  for (int i = 0; i < 60; ++i) {
    const double a = 0.1 * i;
    c.points.emplace_back(0.05 * std::cos(a) + noise(rng), 0.04 * std::sin(a) + noise(rng),
                          0.002 * i);
  }
  return c;
}

// The curve the configuration built before the description existed: each constructor called
// with the members of its kind.
Curve OldCurve(const CurveSpec& c) {
  switch (c.kind) {
    case CurveKind::kLine:
      return LineSegment(c.start, c.end);
    case CurveKind::kCircle:
      return Circle(c.centre, c.normal, c.radius, c.reference);
    case CurveKind::kHelix:
      return Helix(c.base, c.axis, c.radius, c.pitch, c.turns, c.reference);
    default:
      return Polyline(c.points, c.closed);
  }
}

std::vector<SpeedSpec> EverySpeed() {
  std::vector<SpeedSpec> speeds(4);
  speeds[0].kind = SpeedKind::kConstant;
  speeds[0].speed = 0.07;
  speeds[1].kind = SpeedKind::kCosine;
  speeds[1].mean = 0.2;
  speeds[1].amplitude = -0.15;
  speeds[1].cycles = 2.0;
  speeds[1].phase = 0.4;
  speeds[2].kind = SpeedKind::kSampled;
  speeds[2].s = {0.0, 0.2, 0.55, 1.0};
  speeds[2].values = {0.05, 0.2, 0.1, 0.0};
  speeds[3].kind = SpeedKind::kAxisCosine;
  speeds[3].origin = Vec3(0.01, 0.0, 0.0);
  speeds[3].axis = Vec3(2.0, 1.0, 0.0);
  speeds[3].x_start = -0.02;
  speeds[3].x_end = 0.08;
  speeds[3].mean = 0.1;
  speeds[3].amplitude = 0.05;
  speeds[3].cycles = 1.5;
  speeds[3].phase = -0.3;
  return speeds;
}

SpeedProfile OldSpeed(const SpeedSpec& v) {
  switch (v.kind) {
    case SpeedKind::kConstant:
      return ConstantSpeed{v.speed};
    case SpeedKind::kCosine:
      return CosineSpeed{v.mean, v.amplitude, v.cycles, v.phase};
    case SpeedKind::kSampled:
      return SampledSpeed{v.s, v.values};
    default:
      return AxisCosineSpeed{v.origin, v.axis,      v.x_start, v.x_end,
                             v.mean,   v.amplitude, v.cycles,  v.phase};
  }
}

// Smallest distance (m) from x to `samples` points of the curve: an upper bound of the true
// closest distance that is within the chord error of it.
double BruteForceDistance(const Curve& curve, const Vec3& x, int samples) {
  double best = INFINITY;
  for (int i = 0; i <= samples; ++i) {
    best = std::min(best, (curve.Position(static_cast<double>(i) / samples) - x).norm());
  }
  return best;
}

TEST(TrajectorySpec, KindNamesRoundTrip) {
  for (CurveKind k : {CurveKind::kLine, CurveKind::kCircle, CurveKind::kHelix, CurveKind::kPolyline,
                      CurveKind::kRecording}) {
    CurveKind back = CurveKind::kLine;
    ASSERT_TRUE(ParseCurveKind(ToString(k), back)) << ToString(k);
    EXPECT_EQ(back, k);
  }
  for (SpeedKind k : {SpeedKind::kConstant, SpeedKind::kCosine, SpeedKind::kSampled,
                      SpeedKind::kAxisCosine, SpeedKind::kRecording}) {
    SpeedKind back = SpeedKind::kConstant;
    ASSERT_TRUE(ParseSpeedKind(ToString(k), back)) << ToString(k);
    EXPECT_EQ(back, k);
  }
  CurveKind curve = CurveKind::kLine;
  EXPECT_FALSE(ParseCurveKind("spline", curve));
  SpeedKind speed = SpeedKind::kConstant;
  EXPECT_FALSE(ParseSpeedKind("warp", speed));
}

TEST(TrajectorySpec, FieldEqualsTheOldPathForEveryCurveAndSpeedKind) {
  const std::vector<CurveSpec> curves = {Line(), CircleSpec(), HelixSpec(), PolylineSpec(false),
                                         PolylineSpec(true)};
  GuidanceParams guidance;
  guidance.correction_gain = 150.0;
  guidance.window_length = 0.03;
  std::mt19937 rng(20261216);
  std::uniform_real_distribution<double> coordinate(-0.12, 0.12);
  int compared = 0;
  for (const CurveSpec& curve : curves) {
    for (const SpeedSpec& speed : EverySpeed()) {
      TrajectorySpec spec;
      spec.curve = curve;
      spec.speed = speed;
      spec.guidance = guidance;
      ASSERT_TRUE(spec.Validate().empty()) << Joined(spec.Validate());
      const GuidanceField built = BuildGuidanceField(spec);
      const GuidanceField old(OldCurve(curve), OldSpeed(speed), guidance);
      const std::string what =
          std::string(ToString(curve.kind)) + " + " + std::string(ToString(speed.kind));
      EXPECT_EQ(built.curve().variant().index(), old.curve().variant().index()) << what;
      EXPECT_EQ(built.speed().variant().index(), old.speed().variant().index()) << what;
      for (int i = 0; i < 200; ++i) {
        const Vec3 x(coordinate(rng), coordinate(rng), coordinate(rng));
        const GuidanceSample a = built.Evaluate(x);
        const GuidanceSample b = old.Evaluate(x);
        // The same computation: bit for bit.
        EXPECT_EQ(a.s, b.s) << what;
        EXPECT_EQ(a.closest, b.closest) << what;
        EXPECT_EQ(a.direction, b.direction) << what;
        EXPECT_EQ(a.speed, b.speed) << what;
        const double hint = std::uniform_real_distribution<double>(0.0, 1.0)(rng);
        const GuidanceSample near_a = built.EvaluateNear(x, hint);
        const GuidanceSample near_b = old.EvaluateNear(x, hint);
        EXPECT_EQ(near_a.closest, near_b.closest) << what;
        EXPECT_EQ(near_a.speed, near_b.speed) << what;
        // And it is the closest point: no sample of the curve is nearer (up to the chord error
        // of 20000 samples), and the point found is on the curve.
        if (i % 10 == 0) {
          const int samples = 20000;
          const double brute = BruteForceDistance(built.curve(), x, samples);
          const double chord = 0.5 * built.curve().Length() / samples;  // m.
          EXPECT_LE(a.distance, brute + 1e-12) << what;
          EXPECT_GE(a.distance, brute - chord) << what;
          EXPECT_LT((built.curve().Position(a.s) - a.closest).norm(), 1e-9) << what;
        }
        ++compared;
      }
    }
  }
  EXPECT_EQ(compared, 5 * 4 * 200);
}

TEST(TrajectorySpec, ValidateNamesTheKeyTheExpectedAndTheFoundValue) {
  TrajectorySpec spec;
  spec.curve.radius = 0.0;
  EXPECT_TRUE(Contains(spec.Validate(), "curve.radius: expected > 0, found 0"))
      << Joined(spec.Validate());

  spec = TrajectorySpec{};
  spec.curve = HelixSpec();
  spec.curve.pitch = 0.0;
  EXPECT_TRUE(Contains(spec.Validate(), "curve.pitch: expected != 0")) << Joined(spec.Validate());

  spec = TrajectorySpec{};
  spec.curve.kind = CurveKind::kLine;
  spec.curve.start = spec.curve.end;
  EXPECT_TRUE(Contains(spec.Validate(), "curve.end: expected a point different from start"));

  spec = TrajectorySpec{};
  spec.curve.kind = CurveKind::kPolyline;
  spec.curve.points = {Vec3::Zero(), Vec3::Zero(), Vec3::UnitX()};
  EXPECT_TRUE(Contains(spec.Validate(),
                       "curve.points[1]: expected a point different from points[0] (dT/ds != 0, "
                       "eq. 1), found [0, 0, 0]"))
      << Joined(spec.Validate());
  spec.curve.points = {Vec3::Zero(), Vec3(NAN, 0, 0)};
  EXPECT_TRUE(Contains(spec.Validate(),
                       "curve.points[1]: expected finite coordinates, found "
                       "[nan, 0, 0]"));

  spec = TrajectorySpec{};
  spec.speed.kind = SpeedKind::kSampled;
  spec.speed.s = {0.0, 1.0};
  spec.speed.values = {0.1};
  EXPECT_TRUE(Contains(spec.Validate(), "speed.values: expected 2 values (one per s), found 1"))
      << Joined(spec.Validate());
  spec.speed.values = {0.1, -0.2};
  EXPECT_TRUE(Contains(spec.Validate(),
                       "speed.values[1]: expected a finite speed >= 0 m/s, "
                       "found -0.2"));

  spec = TrajectorySpec{};
  spec.speed.mean = 0.1;
  spec.speed.amplitude = 0.2;
  EXPECT_TRUE(Contains(spec.Validate(), "speed.mean: expected >= |amplitude| = 0.2"));

  spec = TrajectorySpec{};
  spec.guidance.correction_gain = -1.0;
  EXPECT_TRUE(Contains(spec.Validate(), "guidance.correction_gain"));
  spec = TrajectorySpec{};
  spec.demonstration.min_spacing = 0.0;
  EXPECT_TRUE(Contains(spec.Validate(), "demonstration.min_spacing"));
}

TEST(TrajectorySpec, ARecordingIsAPathWithItsOwnSpeedsAndIsNotBuiltByTheCore) {
  TrajectorySpec spec;
  spec.curve.kind = CurveKind::kRecording;
  spec.speed.kind = SpeedKind::kRecording;
  EXPECT_TRUE(Contains(spec.Validate(),
                       "curve.file: expected the path of a recording (curve "
                       "type 'recording'), found none"));
  spec.curve.file = "demo.rec";
  EXPECT_TRUE(spec.Validate().empty()) << Joined(spec.Validate());
  try {
    BuildGuidanceField(spec);
    FAIL() << "the core built a recording";
  } catch (const ParameterError& error) {
    EXPECT_NE(std::string(error.what())
                  .find("trajectory.curve.type: expected one of line, "
                        "circle, helix, polyline"),
              std::string::npos)
        << error.what();
  }
  spec.speed.kind = SpeedKind::kConstant;
  EXPECT_TRUE(Contains(spec.Validate(),
                       "speed.type: expected 'recording' (the curve is a "
                       "recording, its speeds guide), found 'constant'"));
  spec = TrajectorySpec{};
  spec.speed.kind = SpeedKind::kRecording;
  EXPECT_TRUE(Contains(spec.Validate(),
                       "speed.type: expected one of constant, cosine, sampled, "
                       "axis_cosine (the curve is 'circle', not a recording), "
                       "found 'recording'"));
}

TEST(TrajectorySpec, TheBuilderRefusesWhatValidateRefusesWithTheSameMessages) {
  std::vector<TrajectorySpec> bad(4);
  bad[0].curve.radius = -1.0;
  bad[1].curve = HelixSpec();
  bad[1].curve.turns = 0.0;
  bad[2].curve.kind = CurveKind::kPolyline;
  bad[2].curve.closed = true;
  bad[2].curve.points = {Vec3::Zero(), Vec3::UnitX(), Vec3::Zero()};
  bad[3].speed.kind = SpeedKind::kAxisCosine;
  bad[3].speed.x_end = bad[3].speed.x_start;
  for (const TrajectorySpec& spec : bad) {
    const ProblemList problems = spec.Validate();
    ASSERT_FALSE(problems.empty());
    try {
      BuildGuidanceField(spec);
      FAIL() << "built: " << Joined(problems);
    } catch (const ParameterError& error) {
      ASSERT_EQ(error.problems().size(), problems.problems().size());
      for (std::size_t i = 0; i < problems.problems().size(); ++i) {
        EXPECT_EQ(error.problems()[i], "trajectory." + problems.problems()[i]);
      }
    }
  }
}

TEST(TrajectorySpec, EqualityComparesEveryMember) {
  TrajectorySpec a;
  a.curve = PolylineSpec(false);
  a.speed = EverySpeed()[2];
  TrajectorySpec b = a;
  EXPECT_EQ(a, b);
  b.curve.points[3].y() += 1e-12;
  EXPECT_NE(a, b);
  b = a;
  b.speed.values[1] = 0.0;
  EXPECT_NE(a, b);
  b = a;
  b.guidance.window_length = 0.0;
  EXPECT_NE(a, b);
  b = a;
  b.demonstration.bridge_pauses = false;
  EXPECT_NE(a, b);
  b = a;
  b.curve.file = "x";
  EXPECT_NE(a, b);
}

}  // namespace
}  // namespace teleop::core
