// The haptics-only student's mechanisms (issue 16, item 3; docs/operator.md, "A haptics-only
// student"): its memory of the path (shifted, rescaled, displaced; learning from where its hand
// went), the reliability weight of the haptic cue (Ernst & Banks 2002), yielding to a plausible
// cue and resisting an implausible one; and the device's force limit in the experiments.
#include <teleop/config/sim_params.hpp>
#include <teleop/core/master_plant.hpp>
#include <teleop/sim/experiments.hpp>
#include <teleop/sim/human_operator.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <memory>

namespace teleop::sim {
namespace {

/// A student without noise or tremor, whose memory errors are only the ones given.
HumanOperatorParams Quiet(double displacement, double shift, double scale) {
  HumanOperatorParams p;
  p.tremor_amplitude = 0.0;
  p.force_noise_floor = 0.0;
  p.force_noise_fraction = 0.0;
  p.speed_error = 0.0;
  p.path_memory_error = displacement;
  p.path_memory_shift = shift;
  p.path_memory_scale = scale;
  return p;
}

std::shared_ptr<const core::GuidanceField> HelixField() {
  return std::make_shared<const core::GuidanceField>(
      core::Helix(core::Vec3::Zero(), core::Vec3::UnitX(), 0.03, 0.025, 2.5, core::Vec3::UnitY()),
      core::ConstantSpeed{0.08}, core::GuidanceParams{});
}

std::shared_ptr<const core::GuidanceField> LineField(double speed = 0.05) {
  return std::make_shared<const core::GuidanceField>(
      core::LineSegment(core::Vec3::Zero(), core::Vec3(0.2, 0, 0)), core::ConstantSpeed{speed},
      core::GuidanceParams{});
}

HumanOperator Student(const HumanOperatorParams& params,
                      std::shared_ptr<const core::GuidanceField> field, std::uint64_t seed,
                      bool guided = true) {
  OperatorTask task{Intention::kRememberedPath, std::move(field), 1.45};
  task.guided = guided;
  task.haptics_only = true;
  return HumanOperator(params, std::move(task), seed);
}

TEST(PathMemory, WithoutErrorsIsTheReference) {
  const auto field = HelixField();
  const HumanOperator h = Student(Quiet(0.0, 0.0, 0.0), field, 3);
  EXPECT_LT(h.PathMemoryError(), 1e-12);
  for (double s : {0.0, 0.3, 0.77, 1.0}) {
    EXPECT_LT((h.path_model().Position(s) - field->curve().Position(s)).norm(), 1e-6) << s;
  }
}

TEST(PathMemory, AShiftMovesEveryPointByTheSameVector) {
  const auto field = HelixField();
  const HumanOperator h = Student(Quiet(0.0, 0.02, 0.0), field, 5);
  const core::Vec3 shift = h.path_model().Position(0.0) - field->curve().Position(0.0);
  EXPECT_GT(shift.norm(), 1e-4);
  for (double s : {0.1, 0.5, 0.9, 1.0}) {
    const core::Vec3 d = h.path_model().Position(s) - field->curve().Position(s);
    EXPECT_LT((d - shift).norm(), 1e-6) << s;
  }
}

TEST(PathMemory, AScaleErrorRescalesAboutTheCentroid) {
  const auto field = HelixField();
  const HumanOperator h = Student(Quiet(0.0, 0.0, 0.2), field, 11);
  // Every chord from the start scales by one factor, the length's.
  const core::Curve& truth = field->curve();
  const core::Curve& model = h.path_model();
  const double length_ratio = model.Length() / truth.Length();
  EXPECT_GT(std::abs(length_ratio - 1.0), 1e-3);
  for (double s : {0.2, 0.45, 0.8}) {
    const core::Vec3 a = model.Position(s) - model.Position(0.0);
    const core::Vec3 b = truth.Position(s) - truth.Position(0.0);
    EXPECT_LT((a - length_ratio * b).norm(), 1e-5) << s;
  }
}

/// One trial on the line: the master (the experiment device's mass and friction) is held by the
/// student and pulled by a 50 N/m spring towards `path(s)`, s moving at 0.05 m/s; then EndTrial.
template <typename Path>
void LeadAlong(HumanOperator& h, const Path& path) {
  const double dt = 0.001, speed = 0.05, length = 0.2;
  core::MasterPlantParams plant;
  plant.mass = 0.06 + h.HandMass();
  plant.damping = 0.1;
  core::MasterPlantState state;
  state.position = path(0.0);
  h.BeginTrial(state.position, dt);
  const int steps = static_cast<int>(length / speed / dt);
  for (int i = 0; i <= steps; ++i) {
    const core::Vec3 hand = h.Step(state.position, state.velocity);
    const core::Vec3 spring = 50.0 * (path(static_cast<double>(i) / steps) - state.position);
    core::StepMasterPlant(plant, state, hand + spring, dt);
  }
  h.EndTrial();
}

TEST(PathMemory, LearnsTheTruthWhereTheHandIsLedAlongItTheMoreTheMoreItTrustsTheCue) {
  const auto field = LineField();
  // Memory error after trials led along the true line, relative to the first, for a student
  // whose proprioception is sharp (trusts the cue: w = 0.8) or blunt (w = 0.06).
  auto learnt = [&](double haptic_sd, int trials) {
    HumanOperatorParams params = Quiet(0.01, 0.0, 0.0);
    params.learning_rate = 0.3;
    params.haptic_position_sd = haptic_sd;
    HumanOperator h = Student(params, field, 21);
    const double before = h.PathMemoryError();
    for (int k = 0; k < trials; ++k)
      LeadAlong(h, [](double s) { return core::Vec3(0.2 * s, 0, 0); });
    return h.PathMemoryError() / before;
  };
  const double sharp1 = learnt(0.005, 1), sharp3 = learnt(0.005, 3), blunt3 = learnt(0.04, 3);
  EXPECT_LT(sharp1, 0.97);
  EXPECT_LT(sharp3, sharp1 - 0.05) << "it goes on learning";
  EXPECT_LT(sharp3, blunt3 - 0.05) << "a trusted cue teaches more";
  EXPECT_LT(blunt3, 1.0);
}

TEST(PathMemory, DoesNotMoveWhenTheHandGoesWhereTheMemorySays) {
  const auto field = LineField();
  HumanOperatorParams params = Quiet(0.01, 0.0, 0.0);
  params.learning_rate = 0.3;
  HumanOperator h = Student(params, field, 21);
  const double before = h.PathMemoryError();
  const core::Curve remembered = h.path_model();
  LeadAlong(h, [&](double s) { return remembered.Position(s); });
  EXPECT_NEAR(h.PathMemoryError() / before, 1.0, 0.02);
}

TEST(CueCombination, TheHapticCueIsWeighedByTheMemorysReliability) {
  const auto field = HelixField();
  for (double sd_h : {0.005, 0.01, 0.04}) {
    HumanOperatorParams params = Quiet(0.015, 0.01, 0.1);
    params.haptic_position_sd = sd_h;
    HumanOperator h = Student(params, field, 9);
    h.BeginTrial(field->curve().Position(0.0), 0.001);
    const double m = h.PathMemoryError();
    EXPECT_NEAR(h.cue_weight(), m * m / (m * m + sd_h * sd_h), 1e-12) << sd_h;
  }
  // A better memory trusts the cue less.
  HumanOperator good = Student(Quiet(0.002, 0.0, 0.0), field, 9);
  HumanOperator poor = Student(Quiet(0.03, 0.0, 0.0), field, 9);
  good.BeginTrial(field->curve().Position(0.0), 0.001);
  poor.BeginTrial(field->curve().Position(0.0), 0.001);
  EXPECT_LT(good.cue_weight(), 0.1);
  EXPECT_GT(poor.cue_weight(), 0.85);
  // An operator who sees or is told the path has no memory to weigh against.
  HumanOperator visual(Quiet(0.03, 0.0, 0.0), {Intention::kVisualProfile, field, 1.45}, 9);
  visual.BeginTrial(field->curve().Position(0.0), 0.001);
  EXPECT_EQ(visual.cue_weight(), 1.0);
}

TEST(CueCombination, OnlyTheHapticsOnlyStudentWeighsCuesOrIsShiftedAndRescaled) {
  const auto field = HelixField();
  // An operator who remembers the path (the expert, the pause demonstration) but is no
  // haptics-only student: the laws of the other operators, a memory with only its displacement.
  HumanOperator remembering(Quiet(0.01, 0.03, 0.2), {Intention::kRememberedPath, field, 1.45}, 9);
  remembering.BeginTrial(field->curve().Position(0.0), 0.001);
  EXPECT_EQ(remembering.cue_weight(), 1.0);
  EXPECT_LT(remembering.PathMemoryError(), 0.0105);
  HumanOperator student = Student(Quiet(0.01, 0.03, 0.2), field, 9);
  EXPECT_GT(student.PathMemoryError(), remembering.PathMemoryError() + 1e-3);
  OperatorTask wrong{Intention::kVisualProfile, field, 1.45};
  wrong.haptics_only = true;
  try {
    HumanOperator h(HumanOperatorParams{}, wrong, 1);
    FAIL() << "a haptics-only operator that sees the profile was accepted";
  } catch (const core::ParameterError& e) {
    EXPECT_NE(std::string(e.what()).find("task.haptics_only: expected only with the "
                                         "remembered-path intention"),
              std::string::npos)
        << e.what();
  }
}

/// A master (mass and friction of the experiment device) held by the student and pulled by a
/// spring of 50 N/m towards a point `across` m beside the start of its remembered line, for 3 s.
/// The line's speed is 0: the student intends to stay where its memory says the path starts.
struct Pulled {
  double moved;      ///< Fraction of the way to the spring's anchor the master went at the end.
  double weight;     ///< HumanOperator::cue_weight().
  double resisting;  ///< HumanOperator::resisting() at the end, N/m.
};
constexpr double kPull = 50.0;  // N/m.
Pulled PullBeside(double across, double haptic_sd) {
  HumanOperatorParams params = Quiet(0.01, 0.0, 0.0);
  params.speed_memory_error = 0.0;
  params.haptic_position_sd = haptic_sd;
  HumanOperator h = Student(params, LineField(0.0), 4);
  const core::Vec3 start = h.path_model().Position(0.0);
  const core::Vec3 anchor = start + core::Vec3(0, across, 0);
  core::MasterPlantParams plant;
  plant.mass = 0.06 + h.HandMass();
  plant.damping = 0.1;
  core::MasterPlantState state;
  state.position = start;
  const double dt = 0.001;
  h.BeginTrial(start, dt);
  for (int i = 0; i < 4000; ++i) {
    const core::Vec3 hand = h.Step(state.position, state.velocity);
    const core::Vec3 spring = kPull * (anchor - state.position);
    core::StepMasterPlant(plant, state, hand + spring, dt);
  }
  return {(state.position - start).y() / across, h.cue_weight(), h.resisting()};
}

// At rest the hand is where it intends to be (the correction has integral action), so the master
// sits at the fused offset o, and o = w p c with the cue c = o + kPull (a - o) / K_relaxed:
// o / a = q w p / (1 + (q - 1) w p), q = kPull / K_relaxed.
double FusedFraction(double wp) {
  const double q = kPull / HumanOperatorParams{}.relaxed_stiffness;
  return q * wp / (1.0 + (q - 1.0) * wp);
}

TEST(YieldOrResist, APlausiblePullIsFollowedAsFarAsTheCueIsTrusted) {
  const HumanOperatorParams defaults;
  const double full = defaults.hand_stiffness - defaults.relaxed_stiffness;
  // 4 mm off the remembered path: well within what a 10 mm memory and the sense explain
  // (p > 0.9). A sharp sense (1 mm, w = 0.99) follows the pull; a 10 mm one (w = 0.5) half way.
  const Pulled sharp = PullBeside(0.004, 0.001);
  EXPECT_GT(sharp.moved, FusedFraction(0.9 * sharp.weight));
  EXPECT_LT(sharp.resisting, 0.1 * full);
  const Pulled even = PullBeside(0.004, 0.01);
  EXPECT_NEAR(even.weight, 0.5, 0.05);
  EXPECT_GT(even.moved, FusedFraction(0.9 * even.weight));
  EXPECT_LT(even.moved, FusedFraction(even.weight));
  EXPECT_LT(even.moved, sharp.moved - 0.2);
}

TEST(YieldOrResist, AnImplausiblePullIsResisted) {
  const HumanOperatorParams defaults;
  const double full = defaults.hand_stiffness - defaults.relaxed_stiffness;
  // 60 mm off: the student knows the path is not there; it holds its memory, grip stiffened.
  const Pulled far = PullBeside(0.06, 0.01);
  EXPECT_LT(far.moved, 0.05);
  EXPECT_GT(far.resisting, 0.9 * full);
}

TEST(ExperimentDevice, TheCouplingForceIsClippedAtTheDevicesLimit) {
  ExperimentSetup setup;
  setup.device = config::ExperimentDeviceFor(config::LoadConfigFile(
      std::string(std::getenv("TELEOP_SOURCE_DIR")) + "/config/experiment_omni.yaml"));
  EXPECT_DOUBLE_EQ(setup.device.force_limit, 3.3);  // master.force_limit's default.
  setup.trials = 1;
  setup.seed = 2;
  auto largest = [&](double limit) {
    setup.device.force_limit = limit;
    double most = 0.0;
    for (const auto& c : RunSpeedMatching(setup)) {
      for (const auto& trace : c.traces) {
        for (const auto& row : trace) most = std::max(most, row.coupling_force.norm());
      }
    }
    return most;
  };
  const double free = largest(3.3);
  ASSERT_GT(free, 0.05);  // The limit below is reached, so the check can fail.
  EXPECT_LE(largest(0.05), 0.05 + 1e-12);
}

}  // namespace
}  // namespace teleop::sim
