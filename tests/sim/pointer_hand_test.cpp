// The pointer as the simulated hand (sim/pointer_hand.hpp): the spring-damper, its bounds, and
// when the scripted hand takes over again.
#include <teleop/sim/pointer_hand.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace teleop::sim {
namespace {

constexpr std::int64_t kNow = 10'000'000'000;

PointerSample Fresh() {
  PointerSample s;
  s.received = true;
  s.stamp_ns = kNow - 10'000'000;  // 10 ms old.
  s.target = core::Vec3(0.10, -0.02, 0.03);
  s.stiffness = 40.0;
  s.damping = 2.0;
  s.active = true;
  return s;
}

TEST(PointerHand, SpringDamperTowardTheTarget) {
  PointerHandParams p;
  p.force_limit = 100.0;
  const core::Vec3 x(0.05, 0.0, 0.0), v(0.1, 0.0, -0.2);
  const PointerHandOutput out = PointerHandForce(p, Fresh(), kNow, x, v);
  ASSERT_EQ(out.verdict, PointerVerdict::kDriving);
  // k (p - x) - b v = 40 (0.05, -0.02, 0.03) - 2 (0.1, 0, -0.2) = (1.8, -0.8, 1.6).
  EXPECT_NEAR(out.force.x(), 1.8, 1e-12);
  EXPECT_NEAR(out.force.y(), -0.8, 1e-12);
  EXPECT_NEAR(out.force.z(), 1.6, 1e-12);
  EXPECT_FALSE(out.clamped);
  // At the target and at rest: no force.
  const PointerHandOutput still =
      PointerHandForce(p, Fresh(), kNow, Fresh().target, core::Vec3::Zero());
  EXPECT_EQ(still.force.norm(), 0.0);
}

TEST(PointerHand, NoSampleOrReleasedLeavesTheScriptedHand) {
  const PointerHandParams p;
  EXPECT_EQ(
      PointerHandForce(p, PointerSample{}, kNow, core::Vec3::Zero(), core::Vec3::Zero()).verdict,
      PointerVerdict::kNone);
  PointerSample released = Fresh();
  released.active = false;
  const PointerHandOutput out =
      PointerHandForce(p, released, kNow, core::Vec3::Zero(), core::Vec3::Zero());
  EXPECT_EQ(out.verdict, PointerVerdict::kReleased);
  EXPECT_EQ(out.force.norm(), 0.0);
}

TEST(PointerHand, StaleSamplesResumeTheScriptAfterTheBound) {
  PointerHandParams p;
  p.max_age_ns = 200'000'000;
  PointerSample s = Fresh();
  s.stamp_ns = kNow - 200'000'000;  // Exactly at the bound: still used.
  EXPECT_EQ(PointerHandForce(p, s, kNow, core::Vec3::Zero(), core::Vec3::Zero()).verdict,
            PointerVerdict::kDriving);
  // The pointer stopped sending: 1 ns past the bound the scripted hand resumes.
  EXPECT_EQ(PointerHandForce(p, s, kNow + 1, core::Vec3::Zero(), core::Vec3::Zero()).verdict,
            PointerVerdict::kStale);
  // A stamp from too far in the future is not trusted either.
  s.stamp_ns = kNow + 200'000'001;
  const PointerHandOutput future =
      PointerHandForce(p, s, kNow, core::Vec3::Zero(), core::Vec3::Zero());
  EXPECT_EQ(future.verdict, PointerVerdict::kStale);
  EXPECT_EQ(future.force.norm(), 0.0);
}

TEST(PointerHand, ThePagesClutchIsHeldOnlyWhileFreshSamplesSaySo) {
  PointerHandParams p;
  p.max_age_ns = 200'000'000;
  EXPECT_FALSE(PointerClutch(p, PointerSample{}, kNow));  // Nothing received.
  PointerSample s = Fresh();
  EXPECT_FALSE(PointerClutch(p, s, kNow));  // Driving, clutch not asked for.
  s.clutch = true;
  EXPECT_TRUE(PointerClutch(p, s, kNow));
  s.active = false;  // The clutch does not need the pointer's spring.
  s.target = core::Vec3::Constant(std::numeric_limits<double>::quiet_NaN());
  EXPECT_TRUE(PointerClutch(p, s, kNow));
  // The page stopped sending: released 1 ns past the bound, as the pointer is.
  s.stamp_ns = kNow - 200'000'000;
  EXPECT_TRUE(PointerClutch(p, s, kNow));
  EXPECT_FALSE(PointerClutch(p, s, kNow + 1));
  s.stamp_ns = kNow + 200'000'001;  // From too far in the future.
  EXPECT_FALSE(PointerClutch(p, s, kNow));
}

TEST(PointerHand, NonFiniteValuesAreIgnored) {
  const PointerHandParams p;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  for (int field = 0; field < 5; ++field) {
    PointerSample s = Fresh();
    if (field == 0) s.target.x() = nan;
    if (field == 1) s.target.z() = inf;
    if (field == 2) s.stiffness = nan;
    if (field == 3) s.damping = inf;
    if (field == 4) s.stiffness = -inf;
    const PointerHandOutput out =
        PointerHandForce(p, s, kNow, core::Vec3::Zero(), core::Vec3::Zero());
    EXPECT_EQ(out.verdict, PointerVerdict::kNonFinite) << "field " << field;
    EXPECT_EQ(out.force.norm(), 0.0) << "field " << field;
  }
}

TEST(PointerHand, GainsAndForceAreClamped) {
  PointerHandParams p;
  p.max_stiffness = 200.0;
  p.max_damping = 5.0;
  p.force_limit = 1000.0;
  PointerSample s = Fresh();
  s.target = core::Vec3(0.01, 0.0, 0.0);
  s.stiffness = 1e6;
  s.damping = 0.0;
  PointerHandOutput out = PointerHandForce(p, s, kNow, core::Vec3::Zero(), core::Vec3::Zero());
  ASSERT_EQ(out.verdict, PointerVerdict::kDriving);
  EXPECT_NEAR(out.force.x(), 200.0 * 0.01, 1e-12);  // k clamped to 200 N/m.
  EXPECT_TRUE(out.clamped);
  s.stiffness = 0.0;
  s.damping = 50.0;
  out = PointerHandForce(p, s, kNow, core::Vec3::Zero(), core::Vec3(0.0, 0.2, 0.0));
  EXPECT_NEAR(out.force.y(), -5.0 * 0.2, 1e-12);  // b clamped to 5 N s/m.
  s.stiffness = -10.0;  // A negative spring would push away: clamped to 0.
  s.damping = 0.0;
  out = PointerHandForce(p, s, kNow, core::Vec3::Zero(), core::Vec3::Zero());
  EXPECT_EQ(out.force.norm(), 0.0);
  EXPECT_TRUE(out.clamped);
  // |f_h| clipped to the force limit, direction kept.
  p.force_limit = 0.5;
  s = Fresh();
  s.target = core::Vec3(3.0, 4.0, 0.0);  // 5 m away: 200 N before the clip.
  out = PointerHandForce(p, s, kNow, core::Vec3::Zero(), core::Vec3::Zero());
  EXPECT_NEAR(out.force.norm(), 0.5, 1e-12);
  EXPECT_NEAR(out.force.x() / out.force.y(), 0.75, 1e-12);
  EXPECT_TRUE(out.clamped);
}

TEST(PointerHand, ParamsValidateNamesTheKey) {
  PointerHandParams p;
  EXPECT_TRUE(p.Validate().empty());
  p.force_limit = 0.0;
  const core::ProblemList problems = p.Validate();
  ASSERT_FALSE(problems.empty());
  EXPECT_NE(problems.problems().front().find("pointer.force_limit"), std::string::npos);
}

}  // namespace
}  // namespace teleop::sim
