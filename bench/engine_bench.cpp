// The fixture engine's step in nanoseconds, and the lockstep simulator's real-time factor.
// Run: build/bench/engine_bench (Release). Goals (docs/benchmarks.md): a fixture step on an
// analytic curve <= 200 ns; the lockstep simulator >= 5,000x real time.
#include <teleop/config/sim_params.hpp>
#include <teleop/core/constants.hpp>
#include <teleop/core/engine.hpp>
#include <teleop/core/master_plant.hpp>
#include <teleop/recording/trajectory.hpp>
#include <teleop/sim/lockstep.hpp>

#include <benchmark/benchmark.h>

#include <cmath>
#include <memory>
#include <vector>

namespace {

using teleop::core::Vec3;
namespace core = teleop::core;

using teleop::core::kPi;

const core::FixtureSelection kSelections[] = {
    {core::FixtureKind::kFreehand, false}, {core::FixtureKind::kDirectActive, true},
    {core::FixtureKind::kActive, true},    {core::FixtureKind::kActive, false},
    {core::FixtureKind::kPassive, true},   {core::FixtureKind::kPassive, false},
};

std::shared_ptr<core::GuidanceField> MakeField(int curve, int samples) {
  core::GuidanceParams guidance;
  guidance.window_length = 0.01;
  switch (curve) {
    case 0:
      return std::make_shared<core::GuidanceField>(core::LineSegment(Vec3::Zero(), Vec3(0.2, 0, 0)),
                                                   core::ConstantSpeed{0.1}, guidance);
    case 1:
      return std::make_shared<core::GuidanceField>(core::Circle(Vec3::Zero(), Vec3::UnitZ(), 0.05),
                                                   core::CosineSpeed{0.21, 0.2}, guidance);
    case 2:
      return std::make_shared<core::GuidanceField>(
          core::Helix(Vec3::Zero(), Vec3::UnitX(), 0.03, 0.01, 5.0), core::ConstantSpeed{0.1},
          guidance);
    default: {
      // A spiral about x sampled at constant spacing (a demonstration).
      std::vector<Vec3> points;
      for (int i = 0; i < samples; ++i) {
        const double theta = 0.02 * i;
        points.emplace_back(0.0005 * i / (2 * kPi) * 0.02, 0.03 * std::cos(theta),
                            0.03 * std::sin(theta));
      }
      return std::make_shared<core::GuidanceField>(core::Polyline(points), core::ConstantSpeed{0.1},
                                                   guidance);
    }
  }
}

const char* kCurveNames[] = {"line", "circle", "helix", "polyline"};

// The master moves along the curve slightly off it at 0.2 m/s, as a hand would (0.2 mm per 1 ms
// step, wrapping after 4096 steps); each iteration is one step. Where the path jumps back to the
// curve's start (its end, or the wrap), the engine resumes from its state after the first step: a
// hand cannot jump, and the windowed match (section VI.C) rightly does not follow a jump, so the
// proxy would be timed trailing off the curve (before: 3.5 cm off the helix, half the steps past
// its end).
void BM_FixtureStep(benchmark::State& bench) {
  const int curve = static_cast<int>(bench.range(0));
  const core::FixtureSelection selection = kSelections[bench.range(1)];
  const int samples = static_cast<int>(bench.range(2));
  const auto field = MakeField(curve, samples);
  core::EngineParams params;
  params.coupling.stiffness = 200.0;
  params.coupling.damping = 0.5;
  params.active.velocity_gain = 1.0;
  const int path_points = 4096;
  std::vector<Vec3> path(path_points);
  std::vector<char> restart(path_points, 0);  // The path jumps back to the start here.
  double s_previous = 1.0;
  for (int i = 0; i < path_points; ++i) {
    const double s = std::fmod(0.0002 * i / field->curve().Length(), 0.999);
    path[i] = field->curve().Position(s) + Vec3(0.0005 * std::sin(0.1 * i), 0.0003, 0.0);
    restart[i] = s < s_previous;
    s_previous = s;
  }
  core::EngineState state;
  core::EngineWorkspace workspace;  // Kept across steps, as the proxy node keeps it.
  core::EngineInput input;
  input.master_position = path[0];
  core::StepEngine(params, *field, selection, state, input, workspace);
  const core::EngineState start = state;
  int i = 1;
  for (auto _ : bench) {
    if (restart[i]) state = start;
    input.master_position = path[i];
    i = (i + 1) & (path_points - 1);
    const core::EngineOutput out =
        core::StepEngine(params, *field, selection, state, input, workspace);
    benchmark::DoNotOptimize(out.force_on_master);
  }
  bench.SetLabel(std::string(kCurveNames[curve]) + "/" +
                 std::string(core::ToString(selection.kind)) +
                 (selection.speed_guidance ? "+speed" : ""));
}

void FixtureArguments(benchmark::internal::Benchmark* b) {
  for (int curve = 0; curve < 3; ++curve)
    for (int selection = 0; selection < 6; ++selection) b->Args({curve, selection, 0});
  for (int samples : {100, 10000, 1000000})
    for (int selection : {2, 4}) b->Args({3, selection, samples});
}
BENCHMARK(BM_FixtureStep)->Apply(FixtureArguments);

// Simulated seconds per wall second of the lockstep simulator at 1 kHz (passive fixture on the
// paper's circle, tracking operator): items_per_second / 1000.
void BM_LockstepSimulator(benchmark::State& bench) {
  teleop::config::TeleopConfig config;
  config.engine.coupling.stiffness = 200.0;
  config.initial_master_position = Vec3(0.05, 0, 0);
  teleop::sim::SimParams params = teleop::config::SimParamsFor(config);
  params.slaves.clear();  // Master and proxy, as before the slaves joined the simulator.
  teleop::sim::LockstepSimulation simulation(
      params, teleop::recording::BuildGuidanceField(config.trajectory));
  for (auto _ : bench) {
    const teleop::sim::SimSample sample = simulation.Step();
    benchmark::DoNotOptimize(sample.coupling_force);
  }
  bench.SetItemsProcessed(bench.iterations());
  bench.counters["real_time_factor"] = benchmark::Counter(
      static_cast<double>(bench.iterations()) * simulation.period(), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_LockstepSimulator);

// Machine references, no project code: read the state of the (shared, virtual) machine in the
// same run. One `exp` and one `sin` per iteration (table-driven, throughput-bound, like the
// engine's eq. 22 and exact integration) ...
void BM_MachineReferenceLibm(benchmark::State& bench) {
  double x = 0.0, sum = 0.0;
  for (auto _ : bench) {
    sum += std::exp(-x) + std::sin(x);
    x += 1e-7;
    benchmark::DoNotOptimize(sum);
  }
}
BENCHMARK(BM_MachineReferenceLibm);

// ... and 16 dependent multiply-adds per iteration (latency-bound: the core's clock).
void BM_MachineReferenceChain(benchmark::State& bench) {
  double x = 1.0;
  for (auto _ : bench) {
    for (int k = 0; k < 16; ++k) x = x * 0.9999999 + 1e-9;
    benchmark::DoNotOptimize(x);
  }
}
BENCHMARK(BM_MachineReferenceChain);

}  // namespace

BENCHMARK_MAIN();
