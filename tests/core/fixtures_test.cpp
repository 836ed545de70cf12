#include <teleop/core/constants.hpp>
#include <teleop/core/engine.hpp>
#include <teleop/core/master_plant.hpp>

#include <gtest/gtest.h>

#include <cmath>

namespace teleop::core {
namespace {

using teleop::core::kPi;

GuidanceField StraightLine(double speed) {
  GuidanceParams guidance;
  guidance.window_length = 0.0;
  return GuidanceField(LineSegment(Vec3(-100, 0, 0), Vec3(100, 0, 0)), ConstantSpeed{speed},
                       guidance);
}

// One very short engine step from a proxy at the origin and the master displaced by `error`
// gives the proxy velocity per unit coupling force: the admittance the operator feels.
Vec3 ProxyVelocityPerForce(const EngineParams& params, FixtureSelection selection,
                           const Vec3& error) {
  const GuidanceField field = StraightLine(0.0);
  EngineState state;
  ResetEngine(state, Vec3::Zero(), selection);
  EngineInput input;
  input.master_position = error;
  input.dt = 1e-7;
  StepEngine(params, field, selection, state, input);
  return state.proxy_velocity / (params.coupling.stiffness * error.norm());
}

TEST(PassiveFixture, Figure1AttenuationLaw) {
  EngineParams params;
  params.coupling.damping = 0.0;  // Isolate eq. 18-21 from the coupling damping.
  params.passive.preferred_gain = 2.0;
  params.passive.attenuation = 0.25;
  const FixtureSelection passive{FixtureKind::kPassive, false};
  const double k_sv = params.admittance.velocity_scale;
  const double k_delta = params.passive.preferred_gain, k_tau = params.passive.attenuation;
  for (int degrees = -180; degrees <= 180; degrees += 15) {
    const double angle = degrees * kPi / 180.0;
    const Vec3 error(std::cos(angle), std::sin(angle), 0.0);
    const Vec3 velocity = ProxyVelocityPerForce(params, passive, 1e-3 * error);
    Vec3 expected;
    if (std::cos(angle) >= 0.0) {
      // Eq. 20: k_S k_delta (D + k_tau (I - D)) f.
      expected = k_sv * k_delta * Vec3(std::cos(angle), k_tau * std::sin(angle), 0.0);
    } else {
      expected = k_sv * k_delta * k_tau * error;  // Eq. 21: attenuated like the perpendicular.
    }
    EXPECT_NEAR((velocity - expected).norm(), 0.0, 1e-5 * expected.norm() + 1e-12)
        << "angle " << degrees;
  }
}

TEST(PassiveFixture, SpeedGainFollowsEquation22AndIsBounded) {
  AdmittanceParams params;
  params.velocity_scale = 2.0;
  params.k_p = 5.0;
  EXPECT_DOUBLE_EQ(SpeedGain(params, true, 0.3, 0.1), 2.0 * std::exp(5.0 * 0.2));
  EXPECT_DOUBLE_EQ(SpeedGain(params, true, 0.1, 0.3), 2.0 * std::exp(-5.0 * 0.2));
  EXPECT_DOUBLE_EQ(SpeedGain(params, false, 0.3, 0.1), 2.0);
  // Huge errors saturate instead of overflowing or vanishing.
  EXPECT_DOUBLE_EQ(SpeedGain(params, true, 1e300, 0.0), 2.0 * params.max_speed_factor);
  EXPECT_DOUBLE_EQ(SpeedGain(params, true, 0.0, 1e300), 2.0 * params.min_speed_factor);
}

TEST(PassiveFixture, SpeedGuidanceSpeedsUpSlowAndSlowsDownFastMotion) {
  EngineParams params;
  const FixtureSelection passive{FixtureKind::kPassive, true};
  const GuidanceField field = StraightLine(0.2);
  for (double current : {0.05, 0.4}) {
    EngineState state;
    ResetEngine(state, Vec3::Zero(), passive);
    state.proxy_speed_estimate = current;
    EngineInput input;
    input.master_position = Vec3(0.01, 0, 0);
    const EngineOutput out = StepEngine(params, field, passive, state, input);
    if (current < 0.2) {
      EXPECT_GT(out.k_S, params.admittance.velocity_scale);
    } else {
      EXPECT_LT(out.k_S, params.admittance.velocity_scale);
    }
  }
}

double Energy(const MasterPlantParams& plant, const MasterPlantState& master,
              const EngineParams& params, const EngineState& state) {
  const Vec3 stretch = state.proxy_position - master.position;
  return 0.5 * plant.mass * master.velocity.squaredNorm() +
         0.5 * params.coupling.stiffness * stretch.squaredNorm();
}

TEST(PassiveFixture, GeneratesNoEnergyWithZeroInput) {
  // Master moving, no hand: the energy of master and coupling never grows (passivity).
  EngineParams params;
  MasterPlantParams plant;
  GuidanceParams guidance;
  const GuidanceField field(Circle(Vec3::Zero(), Vec3::UnitZ(), 0.05), CosineSpeed{0.21, 0.2},
                            guidance);
  for (bool speed_guidance : {false, true}) {
    const FixtureSelection passive{FixtureKind::kPassive, speed_guidance};
    MasterPlantState master;
    master.position = Vec3(0.05, 0.0, 0.0);
    master.velocity = Vec3(0.1, 0.3, -0.05);
    EngineState state;
    ResetEngine(state, master.position, passive);
    const double initial = Energy(plant, master, params, state);
    double previous = initial;
    double worst_growth = 0.0;
    for (int i = 0; i < 60000; ++i) {
      EngineInput input;
      input.master_position = master.position;
      input.master_velocity = master.velocity;
      const EngineOutput out = StepEngine(params, field, passive, state, input);
      StepMasterPlant(plant, master, out.force_on_master, input.dt);
      const double energy = Energy(plant, master, params, state);
      worst_growth = std::max(worst_growth, energy - previous);
      previous = energy;
    }
    // The 1 kHz zero-order hold may lend the spring a tiny amount per step (a sampled spring is
    // not exactly passive); it must stay far below the energy dissipated.
    EXPECT_LT(worst_growth, 1e-4 * initial) << "speed guidance " << speed_guidance;
    EXPECT_LT(previous, 0.2 * initial) << "speed guidance " << speed_guidance;
  }
}

TEST(ActiveFixture, ProxyLawSolvesEquations14And15) {
  // Along delta_d: xdot = k_S (K_r e - b xdot + k_pf (v_d - xdot)).
  CouplingParams coupling;
  coupling.stiffness = 3.0;
  coupling.damping = 0.5;
  ActiveParams active;
  active.velocity_gain = 2.0;
  const double k_s = 1.5, v_d = 0.2, e = 0.01;
  const ProxyLaw law = ActiveLaw(coupling, active, k_s, true, v_d);
  const double xdot = law.rate_along * e + law.drift_along;
  EXPECT_NEAR(xdot,
              k_s * (coupling.stiffness * e - coupling.damping * xdot +
                     active.velocity_gain * (v_d - xdot)),
              1e-14);
  // Without speed guidance: f_dir = direction_force delta_d.
  const ProxyLaw constant = ActiveLaw(coupling, active, k_s, false, v_d);
  const double xdot_c = constant.rate_along * e + constant.drift_along;
  EXPECT_NEAR(xdot_c,
              k_s * (coupling.stiffness * e - coupling.damping * xdot_c + active.direction_force),
              1e-14);
}

TEST(ActiveFixture, WhenReleasedItDragsTheMasterBelowTheDesiredSpeed) {
  EngineParams params;
  params.active.velocity_gain = 1.0;
  MasterPlantParams plant;
  const double v_d = 0.2;
  const GuidanceField field = StraightLine(v_d);
  const FixtureSelection active{FixtureKind::kActive, true};
  MasterPlantState master;
  EngineState state;
  ResetEngine(state, master.position, active);
  for (int i = 0; i < 200000; ++i) {
    EngineInput input;
    input.master_position = master.position;
    input.master_velocity = master.velocity;
    const EngineOutput out = StepEngine(params, field, active, state, input);
    StepMasterPlant(plant, master, out.force_on_master, input.dt);
  }
  // Steady drag: v = k_sv k_pf v_d / (1 + k_sv (b + k_pf)) (docs/model.md).
  const double k = params.admittance.velocity_scale, k_pf = params.active.velocity_gain;
  const double expected = k * k_pf * v_d / (1.0 + k * (params.coupling.damping + k_pf));
  EXPECT_GT(master.velocity.x(), 0.0);
  EXPECT_LT(master.velocity.x(), v_d);
  EXPECT_NEAR(master.velocity.x(), expected, 1e-3 * expected);
}

// The cache must return exactly ClosedFraction: hits, misses, two rates alternating (the passive
// law forward / backward), a third rate evicting one, and a change of dt at an equal rate.
TEST(Fixtures, ClosedFractionCacheIsBitIdenticalToExpm1) {
  ClosedFractionCache cache;
  const double rates[] = {120.0, 40.0, 120.0, 40.0, 40.0, 7.5, 120.0, 7.5, 0.0, 120.0};
  for (int i = 0; i < 40; ++i) {
    const double rate = rates[i % 10];
    const double dt = i < 20 ? 0.001 : 0.0025;
    ASSERT_EQ(cache.Get(rate, dt), -std::expm1(-rate * dt)) << i;
    ASSERT_EQ(cache.Get(rate, dt), ClosedFraction(rate, dt)) << i;
  }
  const ProxyLaw law{90.0, 30.0, 0.01};
  const Vec3 direction = Vec3(1.0, 2.0, 2.0) / 3.0;
  const Vec3 master(0.01, -0.02, 0.005), proxy(0.0, 0.001, 0.0);
  EXPECT_EQ(AdvanceProxy(law, direction, master, proxy, 0.001, cache),
            AdvanceProxy(law, direction, master, proxy, 0.001));
  EXPECT_EQ(AdvanceProxy(law, Vec3::Zero(), master, proxy, 0.001, cache),
            AdvanceProxy(law, Vec3::Zero(), master, proxy, 0.001));
}

TEST(DirectActiveFixture, Equation13PushesTheMasterTowardTheDesiredVelocity) {
  EngineParams params;
  params.active.velocity_gain = 2.0;
  const GuidanceField field = StraightLine(0.2);
  const FixtureSelection direct{FixtureKind::kDirectActive, true};
  EngineState state;
  EngineInput input;
  input.master_velocity = Vec3(0.05, 0.1, 0.0);
  const EngineOutput out = StepEngine(params, field, direct, state, input);
  EXPECT_NEAR((out.force_on_master - 2.0 * (Vec3(0.2, 0, 0) - input.master_velocity)).norm(), 0.0,
              1e-12);
}

TEST(Fixtures, NamesRoundTrip) {
  for (FixtureKind kind : {FixtureKind::kFreehand, FixtureKind::kDirectActive, FixtureKind::kActive,
                           FixtureKind::kPassive}) {
    FixtureKind parsed = FixtureKind::kFreehand;
    ASSERT_TRUE(ParseFixtureKind(ToString(kind), parsed));
    EXPECT_EQ(parsed, kind);
  }
  FixtureKind parsed;
  EXPECT_FALSE(ParseFixtureKind("magnet", parsed));
}

TEST(Fixtures, ParameterErrorsNameKeyExpectedAndFound) {
  EngineParams params;
  params.coupling.stiffness = -1.0;
  params.passive.attenuation = 1.5;
  params.admittance.max_speed_factor = NAN;
  params.active.velocity_gain = -2.0;
  params.max_step = 0.0;
  const std::vector<std::string> problems = params.Validate().problems();
  auto has = [&](const std::string& text) {
    for (const auto& p : problems)
      if (p == text) return true;
    return false;
  };
  EXPECT_TRUE(has("coupling.stiffness: expected a finite K_r > 0 in N/m, found -1"));
  EXPECT_TRUE(has("passive.attenuation: expected k_tau in (0, 1], found 1.5"));
  EXPECT_TRUE(has("admittance.max_speed_factor: expected a finite value >= 1, found nan"));
  EXPECT_TRUE(has("active.velocity_gain: expected a finite k_pf >= 0 in N s/m, found -2"));
  EXPECT_TRUE(has("max_step: expected a time in (0, 1] s, found 0"));
  EXPECT_EQ(problems.size(), 5u);
}

}  // namespace
}  // namespace teleop::core
