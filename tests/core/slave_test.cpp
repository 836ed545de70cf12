#include <teleop/core/constants.hpp>
#include <teleop/core/engine.hpp>
#include <teleop/core/master_plant.hpp>
#include <teleop/core/slave.hpp>

#include <gtest/gtest.h>

#include <cmath>

namespace teleop::core {
namespace {

using teleop::core::kPi;

double Decibels(double magnitude) { return 20.0 * std::log10(magnitude); }

TEST(TremorFilter, AttenuatesTremorAndPassesVoluntaryMotion) {
  const TremorFilterDesign design = DesignTremorFilter(TremorFilterParams{});
  EXPECT_LT(Decibels(design.Magnitude(10.0)), -20.0);
  for (double f = 0.05; f <= 2.0; f += 0.05) {
    EXPECT_GT(Decibels(design.Magnitude(f)), -1.0) << f << " Hz";
    EXPECT_LT(Decibels(design.Magnitude(f)), 1.0) << f << " Hz";
  }
  // The delay at 1 Hz that docs/slave.md states.
  EXPECT_NEAR(design.Delay(1.0), 0.066, 0.004);
}

// Steady amplitude of the filtered sine, measured by running the filter sample by sample.
double MeasuredGain(const TremorFilterDesign& design, double frequency) {
  TremorFilterState state;
  double peak = 0.0;
  const int n = 20000;
  for (int i = 0; i < n; ++i) {
    const double t = i / design.sample_rate;
    const Vec3 y = FilterSample(design, state, Vec3(std::sin(2 * kPi * frequency * t), 0, 0));
    if (i > n / 2) peak = std::max(peak, std::abs(y.x()));
  }
  return peak;
}

TEST(TremorFilter, SampleBySampleMatchesTheDesignedResponse) {
  for (int order : {2, 4}) {
    TremorFilterParams params;
    params.lowpass_order = order;
    const TremorFilterDesign design = DesignTremorFilter(params);
    for (double f : {0.5, 2.0, 6.0, 10.0, 15.0}) {
      EXPECT_NEAR(MeasuredGain(design, f), design.Magnitude(f), 2e-3) << f << " Hz";
    }
  }
}

TEST(TremorFilter, StartsAtSteadyStateWithoutATransient) {
  const TremorFilterDesign design = DesignTremorFilter(TremorFilterParams{});
  TremorFilterState state;
  const Vec3 held(0.1, -0.2, 0.3);
  for (int i = 0; i < 100; ++i) {
    EXPECT_NEAR((FilterSample(design, state, held) - held).norm(), 0.0, 1e-12);
  }
}

SlaveChannelParams Unfiltered() {
  SlaveChannelParams params;
  params.tremor.enabled = false;
  params.limits.max_speed = 100.0;
  return params;
}

TEST(SlaveChannel, TargetIsScaledProxyMotionAboutTheAnchor) {
  const SlaveChannelParams params = Unfiltered();
  const TremorFilterDesign filter = DesignTremorFilter(params.tremor);
  for (double scale : {0.2, 1.0, 3.0}) {
    SlaveChannelState state;
    SlaveChannelInput input;
    input.proxy_position = Vec3(0.1, 0.2, 0.0);
    input.slave_position = Vec3(-0.05, 0.0, 0.01);
    StepSlaveChannel(params, filter, Vec3::Constant(scale), state, input);
    input.proxy_position += Vec3(0.01, -0.02, 0.005);
    const SlaveChannelOutput out =
        StepSlaveChannel(params, filter, Vec3::Constant(scale), state, input);
    EXPECT_NEAR((out.target - (Vec3(-0.05, 0.0, 0.01) + scale * Vec3(0.01, -0.02, 0.005))).norm(),
                0.0, 1e-12);
  }
}

TEST(SlaveChannel, ClutchHoldsTheSlaveAndReleaseReanchorsWithoutAJump) {
  const SlaveChannelParams params = Unfiltered();
  const TremorFilterDesign filter = DesignTremorFilter(params.tremor);
  SlaveChannelState state;
  SlaveChannelInput input;
  const Vec3 scale = Vec3::Constant(0.5);
  StepSlaveChannel(params, filter, scale, state, input);
  input.proxy_position = Vec3(0.02, 0, 0);
  const Vec3 before = StepSlaveChannel(params, filter, scale, state, input).target;
  input.clutch = true;
  for (int i = 0; i < 100; ++i) {  // The master moves freely while clutched.
    input.proxy_position += Vec3(0.001, 0.0005, 0);
    const SlaveChannelOutput held = StepSlaveChannel(params, filter, scale, state, input);
    EXPECT_EQ(held.target, before);
    EXPECT_TRUE(held.holding);
    EXPECT_EQ(held.force_on_proxy, Vec3::Zero());
  }
  input.clutch = false;
  const Vec3 released = StepSlaveChannel(params, filter, Vec3::Constant(2.0), state, input).target;
  EXPECT_NEAR((released - before).norm(), 0.0, 1e-12);  // Scale changed while clutched: allowed.
  input.proxy_position += Vec3(0.001, 0, 0);
  const Vec3 moved = StepSlaveChannel(params, filter, Vec3::Constant(2.0), state, input).target;
  EXPECT_NEAR((moved - before - Vec3(0.002, 0, 0)).norm(), 0.0, 1e-12);
}

TEST(SlaveChannel, LimitsBoxSpeedAndForce) {
  SlaveChannelParams params = Unfiltered();
  params.limits.box_min = Vec3::Constant(-0.1);
  params.limits.box_max = Vec3::Constant(0.1);
  params.limits.max_speed = 0.5;
  params.limits.max_force = 2.0;
  const TremorFilterDesign filter = DesignTremorFilter(params.tremor);
  SlaveChannelState state;
  SlaveChannelInput input;
  StepSlaveChannel(params, filter, Vec3::Ones(), state, input);
  input.proxy_position = Vec3(0.3, 0, 0);  // A jump of 0.3 m in one period.
  SlaveChannelOutput out = StepSlaveChannel(params, filter, Vec3::Ones(), state, input);
  EXPECT_TRUE(out.speed_limited);
  EXPECT_NEAR(out.target.x(), 0.5 * input.dt, 1e-12);
  for (int i = 0; i < 1000; ++i) out = StepSlaveChannel(params, filter, Vec3::Ones(), state, input);
  EXPECT_TRUE(out.position_limited);
  EXPECT_DOUBLE_EQ(out.target.x(), 0.1);
  EXPECT_TRUE(out.force_limited);  // K_2 * 0.1 m = 30 N > 2 N.
  EXPECT_NEAR(out.coupling_force.norm(), 2.0, 1e-12);
}

TEST(SlaveChannel, LostProxyHoldsPosition) {
  const SlaveChannelParams params = Unfiltered();
  const TremorFilterDesign filter = DesignTremorFilter(params.tremor);
  SlaveChannelState state;
  SlaveChannelInput input;
  input.proxy_position = Vec3(0.01, 0, 0);
  StepSlaveChannel(params, filter, Vec3::Ones(), state, input);
  input.proxy_position = Vec3(0.02, 0, 0);
  const Vec3 last = StepSlaveChannel(params, filter, Vec3::Ones(), state, input).target;
  input.proxy_alive = false;
  input.proxy_position = Vec3(0.5, 0, 0);
  const SlaveChannelOutput out = StepSlaveChannel(params, filter, Vec3::Ones(), state, input);
  EXPECT_EQ(out.target, last);
  EXPECT_TRUE(out.holding);
}

TEST(SlaveChannel, RejectsBadParameters) {
  SlaveChannelParams params;
  params.coupling.stiffness = -1;
  params.scaling.scale = Vec3(0.2, 0.0, 1.0);
  params.tremor.lowpass_order = 3;
  const std::vector<std::string> problems = params.Validate().problems();
  ASSERT_EQ(problems.size(), 3u);
  EXPECT_EQ(problems[0], "coupling.stiffness: expected a finite K_2 > 0 in N/m, found -1");
  EXPECT_EQ(problems[1],
            "scaling.scale: expected finite factors > 0 per axis (0.2: microsurgery, 1: 1:1), "
            "found [0.2, 0, 1]");
  EXPECT_EQ(problems[2], "tremor.lowpass_order: expected 2 or 4, found 3");
}

// The whole chain in one process: hand -> master -> proxy (passive fixture off: freehand) ->
// filtered channel -> slave plant, with a wall. Bilateral: the wall reaches the master.
struct Chain {
  EngineParams engine;
  MasterPlantParams master_plant;
  SlaveChannelParams channel;
  SlavePlantParams slave_plant;
  WallParams wall;
  TremorFilterDesign filter;
  GuidanceField field{LineSegment(Vec3(-1, 0, 0), Vec3(1, 0, 0)), ConstantSpeed{0.0},
                      GuidanceParams{}};
  MasterPlantState master;
  EngineState proxy;
  SlaveChannelState channel_state;
  SlavePlantState slave;
  Vec3 force_on_proxy = Vec3::Zero();
  Vec3 force_on_master = Vec3::Zero();

  Chain() {
    engine.coupling.stiffness = 200.0;
    engine.coupling.damping = 2.0;
    engine.admittance.velocity_scale = 0.5;
    master_plant.damping = 1.0;
  }
  void Prepare() { filter = DesignTremorFilter(channel.tremor); }
  void Step(const Vec3& hand, double scale) {
    EngineInput in;
    in.master_position = master.position;
    in.master_velocity = master.velocity;
    in.external_force = force_on_proxy;
    const EngineOutput out = StepEngine(engine, field, {FixtureKind::kFreehand, false}, proxy, in);
    force_on_master = out.force_on_master;
    SlaveChannelInput ch;
    ch.proxy_position = proxy.proxy_position;
    ch.slave_position = slave.position;
    ch.slave_velocity = slave.velocity;
    const SlaveChannelOutput o =
        StepSlaveChannel(channel, filter, Vec3::Constant(scale), channel_state, ch);
    force_on_proxy = o.force_on_proxy;
    StepSlavePlant(slave_plant, wall, slave, o.coupling_force, 0.001);
    StepMasterPlant(master_plant, master, out.force_on_master + hand, 0.001);
  }
};

TEST(SlaveChain, WallForceReachesTheMasterTimesTheForceScale) {
  // Inside the stable region of docs/slave.md (loop gain k_sv force_scale).
  for (double force_scale : {0.25, 0.5, 1.0}) {
    Chain chain;
    chain.engine.admittance.velocity_scale = 0.1;
    chain.channel.coupling.damping = 10.0;
    chain.channel.coupling.force_scale = force_scale;
    chain.wall.enabled = true;
    chain.wall.point = Vec3(0.01, 0, 0);
    chain.wall.normal = Vec3(-1, 0, 0);  // Free space at x < 0.01.
    chain.Prepare();
    const Vec3 hand(0.8, 0, 0);
    for (int i = 0; i < 20000; ++i) chain.Step(hand, 1.0);
    const double contact = chain.slave.contact_force.x();
    EXPECT_LT(contact, -0.1) << "the slave presses on the wall";
    // Steady state: the master is at rest, so the coupling force balances the hand; and it is
    // force_scale times the contact force on the tool.
    EXPECT_NEAR(chain.force_on_master.x(), force_scale * contact, 2e-3 * std::abs(contact));
    EXPECT_NEAR(chain.force_on_master.x(), -0.8, 1e-3);
    // Depth: the wall holds hand / force_scale.
    const double depth = chain.slave.position.x() - 0.01;
    EXPECT_LT(depth, 0.8 / force_scale / chain.wall.stiffness * 1.05);
  }
}

double SlaveAmplitudeAt(bool filtered, double frequency) {
  Chain chain;
  chain.channel.tremor.enabled = filtered;
  chain.Prepare();
  double low = 1e9, high = -1e9;
  for (int i = 0; i < 8000; ++i) {
    const double t = i * 0.001;
    chain.Step(Vec3(0.2 * std::sin(2 * kPi * frequency * t), 0, 0), 1.0);
    if (i > 4000) {
      low = std::min(low, chain.slave.position.x());
      high = std::max(high, chain.slave.position.x());
    }
  }
  return 0.5 * (high - low);
}

TEST(SlaveChain, TremorIsRemovedAlongTheWholeChain) {
  // Amplitude at the slave per unit amplitude of hand force, for voluntary (1 Hz) and tremor
  // (10 Hz) components, with and without the filter (docs/slave.md has the measured numbers).
  const double voluntary_off = SlaveAmplitudeAt(false, 1.0);
  const double voluntary_on = SlaveAmplitudeAt(true, 1.0);
  const double tremor_off = SlaveAmplitudeAt(false, 10.0);
  const double tremor_on = SlaveAmplitudeAt(true, 10.0);
  EXPECT_NEAR(voluntary_on / voluntary_off, 1.0, 0.12);  // within 1 dB
  EXPECT_LT(Decibels(tremor_on / tremor_off), -20.0);    // the filter's own share
  EXPECT_LT(tremor_on / voluntary_on, 0.1 * tremor_off / voluntary_off);
}

}  // namespace
}  // namespace teleop::core
