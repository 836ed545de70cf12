// The orderings the paper reports (tables II, III, figure 5) for fixed seeds, with the full
// 10 trials per condition (about 1 s per seed), and the pause demonstration.
#include <teleop/config/sim_params.hpp>
#include <teleop/sim/experiments.hpp>

#include <gtest/gtest.h>

#include <cstdlib>
#include <utility>

namespace teleop::sim {
namespace {

ExperimentSetup MakeSetup(std::uint64_t seed, int trials) {
  ExperimentSetup setup;
  setup.device = config::ExperimentDeviceFor(config::LoadConfigFile(
      std::string(std::getenv("TELEOP_SOURCE_DIR")) + "/config/experiment_omni.yaml"));
  setup.seed = seed;
  setup.trials = trials;
  setup.keep_traces = false;
  return setup;
}

double Mean(const std::vector<double>& v) { return Summarise(v).mean; }

class Seeded : public ::testing::TestWithParam<std::uint64_t> {};

TEST_P(Seeded, TableTwoSpeedGuidanceBeatsFreehandAndNoGuidance) {
  const auto r = RunSpeedMatching(MakeSetup(GetParam(), 10));
  ASSERT_EQ(r.size(), 5u);  // freehand, passive_sg, passive, active_sg, active
  const double freehand = Mean(r[0].errors);
  EXPECT_LT(Mean(r[1].errors), freehand);
  EXPECT_LT(Mean(r[1].errors), Mean(r[2].errors));
  EXPECT_LT(Mean(r[3].errors), freehand);
  EXPECT_LT(Mean(r[3].errors), Mean(r[4].errors));
}

// Table III with the haptics-only student: every fixture lowers Err_p against freehand, and the
// student's path memory improves over a guided series while it stays put in freehand (nothing
// teaches it there). Err_s is not asserted: speed guidance lowers it for a minority of the
// population (docs/results-experiments.md, "Table III Err_s").
TEST_P(Seeded, TableThreeFixturesHelpPositionAndTeachThePath) {
  TrajectoryTask task;
  const auto r = RunTrajectoryMatching(MakeSetup(GetParam(), 10), task, "");
  const auto& c = r.conditions;
  ASSERT_EQ(c.size(), 5u);
  EXPECT_GT(r.demonstration.size(), 500u);  // ~7 s at 100 Hz.
  EXPECT_LT(Mean(c[1].errors), Mean(c[0].errors)) << "passive with speed guidance, Err_p";
  EXPECT_LT(Mean(c[2].errors), Mean(c[0].errors)) << "passive, Err_p";
  EXPECT_LT(Mean(c[3].errors), Mean(c[0].errors)) << "active with speed guidance, Err_p";
  EXPECT_LT(Mean(c[4].errors), Mean(c[0].errors)) << "active, Err_p";
  ASSERT_EQ(c[0].memory_errors.size(), 10u);
  for (const auto& condition : c) {
    ASSERT_EQ(condition.final_s.size(), condition.finished.size());
    for (std::size_t k = 0; k < condition.final_s.size(); ++k) {
      EXPECT_EQ(condition.finished[k], condition.final_s[k] >= 0.999) << condition.condition.name;
    }
  }
  EXPECT_NEAR(c[0].memory_errors.back() / c[0].memory_errors.front(), 1.0, 0.02) << "freehand";
  for (std::size_t k = 1; k < c.size(); ++k) {
    EXPECT_EQ(c[k].memory_errors.front(), c[0].memory_errors.front()) << "one first memory";
    EXPECT_LT(c[k].memory_errors.back(), 0.9 * c[k].memory_errors.front()) << c[k].condition.name;
  }
}

TEST_P(Seeded, FigureFiveErrorDecreasesOverTheTrialForBothKinds) {
  const auto trials = RunSpeedDiscovery(MakeSetup(GetParam(), 4), 20.0);
  const auto profiles = SpeedDiscoveryProfiles();
  for (bool sinusoidal : {false, true}) {
    double early = 0, late = 0;
    for (const auto& t : trials) {
      if (profiles[static_cast<std::size_t>(t.profile)].sinusoidal != sinusoidal) continue;
      early += t.early_error;
      late += t.late_error;
    }
    EXPECT_LT(late, 0.8 * early) << (sinusoidal ? "sinusoidal" : "constant");
  }
}

INSTANTIATE_TEST_SUITE_P(Seeds, Seeded, ::testing::Values(1u, 4u));

// Table II's trend (section VI.A): with speed guidance the error decreases over the series of
// 10 trials. Pooled over seeds 1-5 for both fixtures, and on every seed for the active fixture
// (the passive one rises on seed 4: docs/results-experiments.md, "Trend over trials").
TEST(SpeedMatchingTrend, ErrorDecreasesOverTheSeriesWithSpeedGuidance) {
  auto first_and_last = [](const std::vector<double>& e) {
    return std::pair<double, double>{(e[0] + e[1] + e[2]) / 3.0, (e[7] + e[8] + e[9]) / 3.0};
  };
  double first[2] = {0, 0}, last[2] = {0, 0};
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    const auto r = RunSpeedMatching(MakeSetup(seed, 10));
    ASSERT_EQ(r[1].condition.name, "passive_sg");
    ASSERT_EQ(r[3].condition.name, "active_sg");
    for (int k = 0; k < 2; ++k) {
      const auto [f, l] = first_and_last(r[k == 0 ? 1 : 3].errors);
      first[k] += f;
      last[k] += l;
      if (k == 1) {
        EXPECT_LT(l, f) << "active with speed guidance, seed " << seed;
      }
    }
  }
  EXPECT_LT(last[0], 0.95 * first[0]) << "passive with speed guidance, pooled";
  EXPECT_LT(last[1], 0.95 * first[1]) << "active with speed guidance, pooled";
}

// Figure 5 after the start-up transient, against the same operator without learning: learning
// must explain the decrease (issue 16). The settled window starts at 2 s.
TEST(SpeedDiscovery, LearningExplainsTheDecreaseAfterTheTransient) {
  for (std::uint64_t seed : {1u, 4u}) {
    ExperimentSetup setup = MakeSetup(seed, 4);
    const auto learner = RunSpeedDiscovery(setup, 20.0, 2.0);
    setup.device.human_operator.learning_rate = 0.0;
    const auto control = RunSpeedDiscovery(setup, 20.0, 2.0);
    double learned = 0.0, unlearned = 0.0;
    for (std::size_t k = 0; k < learner.size(); ++k) {
      learned += learner[k].settled_error - learner[k].late_error;
      unlearned += control[k].settled_error - control[k].late_error;
    }
    EXPECT_GT(learned, 0.0) << "seed " << seed;
    EXPECT_GT(learned, unlearned + 0.004) << "seed " << seed;  // m/s over 4 trials.
  }
}

// A heavy, lightly damped hand (within the population's ranges) whose internal model of the tool
// knows only its drag reads the tool's inertial force as guidance and oscillates freehand; with
// the inertia in its model it does not (docs/operator.md, "Internal model of the tool").
TEST(HumanOperator, AnInertialInternalModelKeepsALightlyDampedHandStable) {
  ExperimentSetup setup = MakeSetup(1, 3);
  setup.device.human_operator.hand_damping = 1.5;
  setup.device.human_operator.hand_stiffness = 136.0;
  setup.device.human_operator.hand_mass = 0.184;
  const double drag_only = Mean(RunSpeedMatching(setup)[0].errors);
  setup.inertia_model = true;
  const double inertial = Mean(RunSpeedMatching(setup)[0].errors);
  EXPECT_GT(drag_only, 5e-3);  // 50 cm^2/s: several times the shipped operator's ~8.
  EXPECT_LT(inertial, 1.5e-3);
}

TEST(PauseDemonstration, OursIsFollowableToTheEndAndFasterThanThePapers) {
  const PauseResult r = RunPauseDemonstration(MakeSetup(1, 1));
  ASSERT_EQ(r.ours.pauses.size(), 1u);
  EXPECT_NEAR(r.ours.pauses[0].duration(), 1.5, 0.4);
  ASSERT_EQ(r.runs.size(), 4u);  // paper zero input, paper student, ours zero input, ours student
  for (const auto& run : r.runs) {
    if (run.bridged) {
      EXPECT_TRUE(run.reached_end) << run.name;
    }
  }
  // With the hand released, the paper's v(s) makes the device crawl through the pause.
  EXPECT_GT(r.runs[0].time_to_end, 1.3 * r.runs[2].time_to_end);
  double paper_min = 1e9, ours_min = 1e9;
  for (std::size_t i = 1; i + 1 < r.ours.speed.speed.size(); ++i) {
    paper_min = std::min(paper_min, r.paper.speed.speed[i]);
    ours_min = std::min(ours_min, r.ours.speed.speed[i]);
  }
  EXPECT_LT(paper_min, 0.05 * r.paper.median_speed);
  EXPECT_GE(ours_min, 0.25 * r.ours.median_speed - 1e-12);
}

TEST(HumanOperator, RejectsInvalidParameters) {
  HumanOperatorParams p;
  p.bandwidth = 0.0;
  p.learning_rate = 2.0;
  try {
    p.Validate();
    FAIL();
  } catch (const core::ParameterError& e) {
    EXPECT_EQ(e.problems().size(), 2u);
    EXPECT_NE(std::string(e.what()).find("bandwidth: expected a finite value > 0 Hz, found 0"),
              std::string::npos);
  }
}

TEST(HumanOperator, SameSeedSameForceDifferentSeedDifferentForce) {
  auto field = std::make_shared<const core::GuidanceField>(
      core::LineSegment(core::Vec3::Zero(), core::Vec3(0.2, 0, 0)), core::ConstantSpeed{0.05},
      core::GuidanceParams{});
  auto force = [&](std::uint64_t seed) {
    HumanOperator h({}, {Intention::kHapticGuidance, field, 1.45}, seed);
    h.BeginTrial(core::Vec3::Zero(), 0.001);
    core::Vec3 f = core::Vec3::Zero();
    for (int i = 0; i < 500; ++i) f = h.Step(core::Vec3::Zero(), core::Vec3::Zero());
    return f;
  };
  EXPECT_EQ(force(3), force(3));
  EXPECT_NE(force(3), force(4));
  // Held still, the hand pushes forward along the path (it intends to move at ~0.1 m/s).
  EXPECT_GT(force(3).x(), 0.05);
}

TEST(HumanOperator, AGuidedArmIsRelaxedAcrossThePathOnly) {
  auto field = std::make_shared<const core::GuidanceField>(
      core::LineSegment(core::Vec3::Zero(), core::Vec3(0.2, 0, 0)), core::ConstantSpeed{0.05},
      core::GuidanceParams{});
  HumanOperatorParams params;
  params.tremor_amplitude = 0.0;
  params.force_noise_floor = 0.0;
  params.force_noise_fraction = 0.0;
  // First step after the hand rests at the origin: the master is pushed 5 mm behind and 5 mm
  // across the path; the arm answers with its stiffness times the stretch (plus the forward push).
  auto first_force = [&](bool guided) {
    OperatorTask task{Intention::kHapticGuidance, field, 1.45};
    task.guided = guided;
    HumanOperator h(params, task, 7);
    h.BeginTrial(core::Vec3::Zero(), 0.001);
    return h.Step(core::Vec3(-0.005, 0.005, 0.0), core::Vec3::Zero());
  };
  const core::Vec3 held = first_force(false), relaxed = first_force(true);
  EXPECT_NEAR(held.y(), -params.hand_stiffness * 0.005, 1e-3);
  EXPECT_NEAR(relaxed.y(), -params.relaxed_stiffness * 0.005, 1e-3);
  EXPECT_NEAR(relaxed.x(), held.x(), 1e-12);  // Along the path the grip is the same.
  EXPECT_NEAR(held.x(), params.hand_stiffness * 0.005, 1e-2);  // + the forward push.
}

}  // namespace
}  // namespace teleop::sim
