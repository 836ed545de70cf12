// The guidance energy tank (core/engine.hpp, GuidanceTankParams; issue 13): the active fixtures'
// work on the tool is bounded by capacity + refill_power t, braking refills the tank, a roomy tank
// changes nothing, and a reset of the engine cannot refill it.
#include <teleop/core/constants.hpp>
#include <teleop/core/engine.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

namespace teleop::core {
namespace {

constexpr double kRadius = 0.05;  // m.
constexpr double kDt = 0.001;     // s.

GuidanceField Circle5cm(double speed) {
  return GuidanceField(Circle(Vec3::Zero(), Vec3::UnitZ(), kRadius), ConstantSpeed{speed},
                       GuidanceParams{});
}

// The master on the circle at `speed` m/s, from angle 0.
EngineInput MasterOnCircle(double speed, double t) {
  const double w = speed / kRadius;
  EngineInput in;
  in.master_position = kRadius * Vec3(std::cos(w * t), std::sin(w * t), 0.0);
  in.master_velocity = speed * Vec3(-std::sin(w * t), std::cos(w * t), 0.0);
  in.dt = kDt;
  return in;
}

struct TankRun {
  double max_excess = -INFINITY;  // max over t of (work so far - (E0 + P t)), J.
  double work = 0.0;              // Total work of the fixture on the tool, J.
  double min_scale = 1.0;
  double min_energy = INFINITY, max_energy = -INFINITY;  // J.
  int limited_steps = 0;
};

// `steps` steps of the engine with the master driven along the circle at `master_speed`.
TankRun DriveAlongCircle(const EngineParams& params, FixtureSelection selection,
                         double desired_speed, double master_speed, int steps, EngineState& state) {
  const GuidanceField field = Circle5cm(desired_speed);
  EngineWorkspace workspace;
  TankRun run;
  const double initial =
      state.tank_energy < 0.0 ? params.guidance_tank.capacity : state.tank_energy;
  for (int i = 0; i < steps; ++i) {
    const EngineInput in = MasterOnCircle(master_speed, i * kDt);
    const EngineOutput out = StepEngine(params, field, selection, state, in, workspace);
    EXPECT_TRUE(out.valid);
    run.work += out.guidance_power * kDt;
    run.max_excess = std::max(
        run.max_excess, run.work - (initial + params.guidance_tank.refill_power * (i + 1) * kDt));
    run.min_scale = std::min(run.min_scale, out.tank_scale);
    run.min_energy = std::min(run.min_energy, state.tank_energy);
    run.max_energy = std::max(run.max_energy, state.tank_energy);
    if (out.tank_scale < 1.0) ++run.limited_steps;
  }
  return run;
}

// A strong fixture that keeps pushing a proxy the master holds back: the master moves along the
// path at 0.05 m/s, the fixture wants 0.3 m/s.
EngineParams PushingParams() {
  EngineParams p;
  p.coupling.stiffness = 500.0;
  p.active.velocity_gain = 20.0;
  p.active.direction_force = 3.0;
  p.guidance_tank.capacity = 0.05;
  p.guidance_tank.refill_power = 0.02;
  return p;
}

TEST(GuidanceTank, TheActiveFixturesWorkStaysWithinCapacityPlusRefill) {
  for (const FixtureSelection selection :
       {FixtureSelection{FixtureKind::kActive, true}, FixtureSelection{FixtureKind::kActive, false},
        FixtureSelection{FixtureKind::kDirectActive, true},
        FixtureSelection{FixtureKind::kDirectActive, false}}) {
    SCOPED_TRACE(std::string(ToString(selection.kind)) + (selection.speed_guidance ? "+sg" : ""));
    const EngineParams params = PushingParams();
    EngineState state;
    const TankRun run = DriveAlongCircle(params, selection, 0.3, 0.05, 20000, state);
    // Without the tank the fixture does far more work than the bound over these 20 s ...
    EngineParams unbounded = params;
    unbounded.guidance_tank.enabled = false;
    EngineState free_state;
    const TankRun free_run = DriveAlongCircle(unbounded, selection, 0.3, 0.05, 20000, free_state);
    EXPECT_GT(free_run.work,
              2.0 * (params.guidance_tank.capacity + params.guidance_tank.refill_power * 20.0));
    EXPECT_EQ(free_run.limited_steps, 0);
    // ... with it, the work never exceeds E_max + P t, and the tank scaled the force.
    EXPECT_LE(run.max_excess, 1e-12);
    EXPECT_GT(run.limited_steps, 1000);
    EXPECT_LT(run.min_scale, 0.5);
    EXPECT_GE(run.min_energy, 0.0);
    EXPECT_LE(run.max_energy, params.guidance_tank.capacity);
  }
}

TEST(GuidanceTank, BrakingRefillsTheTankUpToItsCapacity) {
  // A master faster than v_d: the speed-guided fixture brakes (W_g < 0) and refills the tank.
  EngineParams params = PushingParams();
  params.guidance_tank.refill_power = 0.0;
  for (const FixtureKind kind : {FixtureKind::kActive, FixtureKind::kDirectActive}) {
    SCOPED_TRACE(ToString(kind));
    EngineState state;
    DriveAlongCircle(params, {kind, true}, 0.3, 0.05, 5000, state);  // Drains it.
    const double drained = state.tank_energy;
    EXPECT_LT(drained, 0.5 * params.guidance_tank.capacity);
    const TankRun braking = DriveAlongCircle(params, {kind, true}, 0.05, 0.3, 5000, state);
    EXPECT_LT(braking.work, 0.0);
    EXPECT_GT(state.tank_energy, drained);
    EXPECT_LE(braking.max_energy, params.guidance_tank.capacity);
  }
}

TEST(GuidanceTank, ARoomyTankChangesNothing) {
  // The shipped tank against the fixture unbounded, with the master on the path at v_d.
  const EngineParams params;
  EngineParams unbounded = params;
  unbounded.guidance_tank.enabled = false;
  for (const FixtureKind kind :
       {FixtureKind::kActive, FixtureKind::kDirectActive, FixtureKind::kPassive}) {
    for (const bool sg : {true, false}) {
      SCOPED_TRACE(std::string(ToString(kind)) + (sg ? "+sg" : ""));
      const GuidanceField field = Circle5cm(0.1);
      EngineState a, b;
      EngineWorkspace wa, wb;
      for (int i = 0; i < 5000; ++i) {
        const EngineInput in = MasterOnCircle(0.08, i * kDt);
        const EngineOutput oa = StepEngine(params, field, {kind, sg}, a, in, wa);
        const EngineOutput ob = StepEngine(unbounded, field, {kind, sg}, b, in, wb);
        ASSERT_EQ(oa.tank_scale, 1.0) << "step " << i;
        ASSERT_EQ(oa.force_on_master, ob.force_on_master) << "step " << i;
        ASSERT_EQ(a.proxy_position, b.proxy_position) << "step " << i;
        if (kind == FixtureKind::kPassive) {
          ASSERT_EQ(oa.guidance_power, 0.0);
        }
      }
    }
  }
}

TEST(GuidanceTank, AResetOfTheEngineDoesNotRefillIt) {
  const EngineParams params = PushingParams();
  EngineState state;
  DriveAlongCircle(params, {FixtureKind::kActive, true}, 0.3, 0.05, 5000, state);
  const double drained = state.tank_energy;
  ASSERT_LT(drained, 0.5 * params.guidance_tank.capacity);
  ResetEngine(state, Vec3(kRadius, 0, 0), {FixtureKind::kActive, true});
  EXPECT_EQ(state.tank_energy, drained);
}

TEST(GuidanceTank, InvalidParamsNameTheirKey) {
  EngineParams p;
  p.guidance_tank.capacity = 0.0;
  p.guidance_tank.refill_power = NAN;
  const ProblemList problems = p.Validate();
  std::string all;
  for (const auto& s : problems.problems()) all += s + "\n";
  EXPECT_NE(all.find("guidance_tank.capacity"), std::string::npos) << all;
  EXPECT_NE(all.find("guidance_tank.refill_power"), std::string::npos) << all;
}

}  // namespace
}  // namespace teleop::core
