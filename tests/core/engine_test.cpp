#include <teleop/core/constants.hpp>
#include <teleop/core/engine.hpp>
#include <teleop/core/master_plant.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <new>

// Counts every heap allocation of this test program.
static std::atomic<long> g_allocations{0};
void* operator new(std::size_t size) {
  ++g_allocations;
  if (void* p = std::malloc(size ? size : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace teleop::core {
namespace {

using teleop::core::kPi;

std::vector<Vec3> FigureEight(int n) {
  std::vector<Vec3> points;
  for (int i = 0; i < n; ++i) {
    const double t = 2 * kPi * i / n;
    points.emplace_back(0.05 * std::sin(t), 0.03 * std::sin(2 * t), 0.0);
  }
  return points;
}

const FixtureSelection kAll[] = {
    {FixtureKind::kFreehand, false},     {FixtureKind::kDirectActive, true},
    {FixtureKind::kDirectActive, false}, {FixtureKind::kActive, true},
    {FixtureKind::kActive, false},       {FixtureKind::kPassive, true},
    {FixtureKind::kPassive, false},
};

TEST(Engine, StepAllocatesNothing) {
  EngineParams params;
  params.active.velocity_gain = 1.0;
  GuidanceParams guidance;
  guidance.window_length = 0.01;
  const GuidanceField fields[] = {
      GuidanceField(Circle(Vec3::Zero(), Vec3::UnitZ(), 0.05), CosineSpeed{0.21, 0.2}, guidance),
      GuidanceField(Polyline(FigureEight(2000), true), ConstantSpeed{0.1}, guidance),
      GuidanceField(Helix(Vec3::Zero(), Vec3::UnitX(), 0.03, 0.01, 4), ConstantSpeed{0.1},
                    guidance),
  };
  for (const GuidanceField& field : fields) {
    for (const FixtureSelection& selection : kAll) {
      EngineState state;
      EngineWorkspace workspace;
      MasterPlantState master;
      master.position = Vec3(0.05, 0.001, 0.0);
      const long before = g_allocations.load();
      for (int i = 0; i < 2000; ++i) {
        EngineInput input;
        input.master_position = master.position;
        input.master_velocity = master.velocity;
        const EngineOutput out = StepEngine(params, field, selection, state, input, workspace);
        StepMasterPlant(MasterPlantParams{}, master, out.force_on_master + Vec3(0.1, 0.2, 0.0),
                        input.dt);
      }
      EXPECT_EQ(g_allocations.load() - before, 0) << ToString(selection.kind);
    }
  }
}

TEST(Engine, SwitchingFixturesDoesNotMakeTheForceJump) {
  EngineParams params;
  params.active.velocity_gain = 1.0;
  params.active.direction_force = 0.3;
  MasterPlantParams plant;
  plant.damping = 0.5;
  GuidanceParams guidance;
  const GuidanceField field(Circle(Vec3::Zero(), Vec3::UnitZ(), 0.05), CosineSpeed{0.21, 0.2},
                            guidance);
  MasterPlantState master;
  master.position = Vec3(0.05, 0.0, 0.0);
  EngineState state;
  Vec3 previous_force = Vec3::Zero();
  double largest_change_while_steady = 0.0, largest_change_at_switch = 0.0;
  int index = 0;
  for (int i = 0; i < 30000; ++i) {
    if (i % 700 == 0) index = (index + 3) % 7;  // Every pair of fixtures in turn.
    const bool switch_step = i % 700 == 0 && i > 0;
    EngineInput input;
    input.master_position = master.position;
    input.master_velocity = master.velocity;
    // A hand pulling around the circle.
    const Vec3 hand = 0.3 * Vec3(-master.position.y(), master.position.x(), 0).normalized() +
                      5.0 * (0.05 - master.position.norm()) * master.position.normalized();
    const EngineOutput out = StepEngine(params, field, kAll[index], state, input);
    const double change = (out.force_on_master - previous_force).norm();
    if (i > 0) {
      if (switch_step)
        largest_change_at_switch = std::max(largest_change_at_switch, change);
      else
        largest_change_while_steady = std::max(largest_change_while_steady, change);
    }
    previous_force = out.force_on_master;
    StepMasterPlant(plant, master, out.force_on_master + hand, input.dt);
  }
  // The step at a switch is no larger than the ordinary change from one period to the next.
  EXPECT_LE(largest_change_at_switch, 1.5 * largest_change_while_steady + 1e-9);
}

TEST(Engine, NonFiniteInputIsRejectedAndLeavesTheStateAlone) {
  EngineParams params;
  const GuidanceField field(LineSegment(Vec3::Zero(), Vec3::UnitX()), ConstantSpeed{0.1},
                            GuidanceParams{});
  EngineState state;
  EngineInput input;
  input.master_position = Vec3(0.1, 0.01, 0);
  StepEngine(params, field, {}, state, input);
  const EngineState before = state;
  for (double bad : {NAN, INFINITY}) {
    EngineInput broken = input;
    broken.master_position.y() = bad;
    const EngineOutput out = StepEngine(params, field, {}, state, broken);
    EXPECT_FALSE(out.valid);
    EXPECT_EQ(out.force_on_master, Vec3::Zero());
    EXPECT_EQ(state.proxy_position, before.proxy_position);
    broken = input;
    broken.dt = bad;
    EXPECT_FALSE(StepEngine(params, field, {}, state, broken).valid);
  }
}

TEST(Engine, ResetPutsTheProxyOnTheMasterSoNoForceSpikes) {
  EngineParams params;
  const GuidanceField field(LineSegment(Vec3::Zero(), Vec3::UnitX()), ConstantSpeed{0.1},
                            GuidanceParams{});
  EngineState state;
  EngineInput input;
  input.master_position = Vec3(0.2, 0.0, 0.0);
  StepEngine(params, field, {}, state, input);
  // The master reappears far away: after a reset the first force is tiny.
  ResetEngine(state, Vec3(0.8, 0.1, 0.0), {});
  input.master_position = Vec3(0.8, 0.1, 0.0);
  const EngineOutput out = StepEngine(params, field, {}, state, input);
  EXPECT_LT(out.force_on_master.norm(), 1e-3);
}

TEST(Engine, LongGapsAreIntegratedAsMaxStep) {
  EngineParams params;
  params.max_step = 0.005;
  const GuidanceField field(LineSegment(Vec3::Zero(), Vec3::UnitX()), ConstantSpeed{0.0},
                            GuidanceParams{});
  const FixtureSelection freehand{FixtureKind::kFreehand, false};
  EngineState a, b;
  ResetEngine(a, Vec3::Zero(), freehand);
  ResetEngine(b, Vec3::Zero(), freehand);
  EngineInput input;
  input.master_position = Vec3(0.5, 0, 0);
  input.dt = 10.0;
  StepEngine(params, field, freehand, a, input);
  input.dt = 0.005;
  StepEngine(params, field, freehand, b, input);
  EXPECT_EQ(a.proxy_position, b.proxy_position);
}

// The speed filter's blend is kept in the workspace per (cutoff, dt): v_p must follow the filter
// of eq. 22 recomputed every step, through changes of dt and of the cutoff.
TEST(Engine, CachedSpeedFilterBlendEqualsTheRecomputedFilter) {
  EngineParams params;
  params.admittance.speed_filter_cutoff = 20.0;
  const GuidanceField field(Circle(Vec3::Zero(), Vec3::UnitZ(), 0.05), CosineSpeed{0.21, 0.2},
                            GuidanceParams{});
  EngineState state;
  EngineWorkspace workspace;
  double reference = 0.0;  // v_p, m/s.
  MasterPlantState master;
  master.position = Vec3(0.05, 0.001, 0.0);
  for (int i = 0; i < 600; ++i) {
    if (i == 300) params.admittance.speed_filter_cutoff = 5.0;
    EngineInput input;
    input.master_position = master.position;
    input.master_velocity = master.velocity;
    input.dt = i % 50 < 25 ? 0.001 : 0.0025;
    const EngineOutput out =
        StepEngine(params, field, {FixtureKind::kPassive, true}, state, input, workspace);
    const double blend = -std::expm1(-2.0 * kPi * params.admittance.speed_filter_cutoff * input.dt);
    reference += blend * (state.proxy_velocity.norm() - reference);
    ASSERT_EQ(state.proxy_speed_estimate, reference) << "step " << i;
    StepMasterPlant(MasterPlantParams{}, master, out.force_on_master + Vec3(0.0, 0.3, 0.0),
                    input.dt);
  }
  EXPECT_GT(reference, 0.0);
}

// The proxy law's expm1 are kept per rate in the workspace (ClosedFractionCache): each step must
// equal AdvanceProxy recomputed from the step's law, through forward / backward switches of the
// passive law, eq. 22's changing k_S, the active and freehand laws and changes of dt.
TEST(Engine, CachedProxyLawEqualsTheRecomputedLaw) {
  EngineParams params;
  params.coupling.stiffness = 200.0;
  params.coupling.damping = 0.5;
  const GuidanceField field(Circle(Vec3::Zero(), Vec3::UnitZ(), 0.05), CosineSpeed{0.21, 0.2},
                            GuidanceParams{});
  const FixtureSelection selections[] = {{FixtureKind::kPassive, false},
                                         {FixtureKind::kPassive, true},
                                         {FixtureKind::kActive, true},
                                         {FixtureKind::kActive, false},
                                         {FixtureKind::kFreehand, false}};
  EngineState state;
  EngineWorkspace workspace;
  ResetEngine(state, Vec3(0.05, 0.0, 0.0), selections[0]);
  int backward_steps = 0;
  for (int i = 0; i < 1000; ++i) {
    const FixtureSelection selection = selections[(i / 200) % 5];
    EngineInput input;
    const double angle = 0.3 * std::sin(0.02 * i);  // Back and forth along the circle.
    input.master_position = Vec3(0.05 * std::cos(angle), 0.05 * std::sin(angle), 0.001);
    input.dt = i % 50 < 25 ? 0.001 : 0.0025;
    const Vec3 previous = state.proxy_position;
    const bool switching = selection != state.selection;
    const EngineOutput out = StepEngine(params, field, selection, state, input, workspace);
    if (switching) continue;  // The proxy may be re-placed (eq. 9) before the law.
    const GuidanceSample& g = out.guidance;
    ProxyLaw law;
    Vec3 direction = g.direction;
    if (selection.kind == FixtureKind::kPassive) {
      law = PassiveLaw(params.coupling, params.passive, out.k_S, out.forward);
      backward_steps += out.forward ? 0 : 1;
    } else if (selection.kind == FixtureKind::kActive) {
      law = ActiveLaw(params.coupling, params.active, out.k_S, selection.speed_guidance, g.speed);
    } else {
      law = FreehandLaw(params.coupling, out.k_S);
      direction.setZero();
    }
    ASSERT_EQ(state.proxy_position,
              AdvanceProxy(law, direction, input.master_position, previous, input.dt))
        << "step " << i;
  }
  EXPECT_GT(backward_steps, 10);
}

}  // namespace
void ExpectSameState(const EngineState& a, const EngineState& b, int step) {
  ASSERT_EQ(a.initialised, b.initialised) << "step " << step;
  ASSERT_EQ(a.proxy_position, b.proxy_position) << "step " << step;
  ASSERT_EQ(a.proxy_velocity, b.proxy_velocity) << "step " << step;
  ASSERT_EQ(a.proxy_speed_estimate, b.proxy_speed_estimate) << "step " << step;
  ASSERT_EQ(a.s_hint, b.s_hint) << "step " << step;
  ASSERT_EQ(a.search_globally, b.search_globally) << "step " << step;
  ASSERT_EQ(a.selection, b.selection) << "step " << step;
  ASSERT_EQ(a.last_force, b.last_force) << "step " << step;
  ASSERT_EQ(a.force_offset, b.force_offset) << "step " << step;
  ASSERT_EQ(a.ramp_remaining, b.ramp_remaining) << "step " << step;
}

// Model and workspace apart (Pinocchio's Model / Data): the workspace only saves work. Three
// engines take the same inputs: one reuses its workspace, one gets a fresh workspace every step,
// one uses the overload without a workspace. Outputs and states must be bit-identical through
// every fixture, switches, changes of dt, the speed filter and a master fed by the force.
TEST(Engine, ResultsDoNotDependOnTheWorkspace) {
  EngineParams params;
  params.coupling.stiffness = 200.0;
  params.coupling.damping = 0.5;
  params.admittance.speed_filter_cutoff = 20.0;
  GuidanceParams guidance;
  guidance.window_length = 0.01;
  const GuidanceField fields[] = {
      GuidanceField(Circle(Vec3::Zero(), Vec3::UnitZ(), 0.05), CosineSpeed{0.21, 0.2}, guidance),
      GuidanceField(Helix(Vec3::Zero(), Vec3::UnitX(), 0.03, 0.01, 4), ConstantSpeed{0.1},
                    guidance),
  };
  for (const GuidanceField& field : fields) {
    EngineState reused, fresh, plain;
    EngineWorkspace workspace;
    MasterPlantState master;
    master.position = field.curve().Position(0.0) + Vec3(0.0, 0.001, 0.0);
    long workspace_hits = 0;
    for (int i = 0; i < 3000; ++i) {
      const FixtureSelection selection = kAll[(i / 150) % 7];
      EngineInput input;
      input.master_position = master.position;
      input.master_velocity = master.velocity;
      input.dt = i % 40 < 20 ? 0.001 : 0.002;
      input.external_force = Vec3(0.0, 0.0, 0.05 * std::sin(0.01 * i));
      const EngineWorkspace before = workspace;
      const EngineOutput a = StepEngine(params, field, selection, reused, input, workspace);
      EngineWorkspace reset;
      const EngineOutput b = StepEngine(params, field, selection, fresh, input, reset);
      const EngineOutput c = StepEngine(params, field, selection, plain, input);
      // The reused workspace did save work (a speed filter blend for this (cutoff, dt) was kept).
      if (before.speed_filter_dt == std::clamp(input.dt, 0.0, params.max_step)) ++workspace_hits;
      for (const EngineOutput* other : {&b, &c}) {
        ASSERT_EQ(a.valid, other->valid) << "step " << i;
        ASSERT_EQ(a.force_on_master, other->force_on_master) << "step " << i;
        ASSERT_EQ(a.guidance.s, other->guidance.s) << "step " << i;
        ASSERT_EQ(a.guidance.direction, other->guidance.direction) << "step " << i;
        ASSERT_EQ(a.guidance.speed, other->guidance.speed) << "step " << i;
        ASSERT_EQ(a.k_S, other->k_S) << "step " << i;
        ASSERT_EQ(a.forward, other->forward) << "step " << i;
      }
      ExpectSameState(reused, fresh, i);
      ExpectSameState(reused, plain, i);
      StepMasterPlant(MasterPlantParams{}, master,
                      a.force_on_master + Vec3(0.2 * std::cos(0.003 * i), 0.3, 0.0), input.dt);
    }
    EXPECT_GT(workspace_hits, 2000);
  }
}

}  // namespace teleop::core
