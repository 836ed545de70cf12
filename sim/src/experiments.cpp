// The three experiments of section VI and the pause demonstration (sim/experiments.hpp). One file
// of ~500 lines on purpose: the experiments share one loop (RunLoop), one device task and one way
// of building fields from demonstrations, and splitting them would scatter that shared core.
#include <teleop/sim/experiments.hpp>

#include <teleop/core/constants.hpp>
#include <teleop/recording/recording.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <stdexcept>

namespace teleop::sim {
namespace {
using teleop::core::kTwoPi;
constexpr double kDoneHold = 0.5;  // s a student stands at its path's end before it is done.

// splitmix64: independent seeds for conditions and trials from one experiment seed.
std::uint64_t Mix(std::uint64_t seed, std::uint64_t a, std::uint64_t b = 0) {
  std::uint64_t z = seed + 0x9e3779b97f4a7c15ULL * (a + 1) + 0xbf58476d1ce4e5b9ULL * (b + 1);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

/// The operator's task with the drag it expects of the bare device (the freehand proxy, eq. 8-9
/// with k_sv, and the plant), N s/m, and the inertia its force accelerates (the plant's and its
/// own hand's mass), kg.
OperatorTask DeviceTask(Intention intention, std::shared_ptr<const core::GuidanceField> field,
                        const ExperimentSetup& setup) {
  const ExperimentDevice& device = setup.device;
  OperatorTask task{intention, std::move(field)};
  task.expected_drag = 1.0 / device.engine.admittance.velocity_scale +
                       device.engine.coupling.damping + device.master_plant.damping;
  task.expected_mass =
      setup.inertia_model ? device.master_plant.mass + device.human_operator.hand_mass : 0.0;
  return task;
}

struct Loop {
  std::vector<TraceRow> trace;
  bool reached = false;
  double time = 0.0;
  double final_s = 0.0;
};

/// Master plant (with the hand's mass), engine and operator stepped together at sim.rate_hz.
Loop RunLoop(const ExperimentDevice& device, const core::GuidanceField& field,
             core::FixtureSelection selection, HumanOperator* human, const core::Vec3& start,
             double max_time, const std::function<bool(const TraceRow&)>& done) {
  core::MasterPlantParams plant = device.master_plant;
  if (human) plant.mass += human->HandMass();
  core::MasterPlantState state;
  state.position = start;
  core::EngineState engine;
  core::EngineWorkspace workspace;  // Reused every step (identical results, less work).
  const double dt = 1.0 / device.rate_hz;
  if (human) human->BeginTrial(start, dt);
  const long steps = static_cast<long>(std::ceil(max_time / dt));
  Loop loop;
  loop.trace.reserve(static_cast<std::size_t>(steps) + 1);
  for (long i = 0; i <= steps; ++i) {
    core::EngineInput input;
    input.master_position = state.position;
    input.master_velocity = state.velocity;
    input.dt = dt;
    const core::EngineOutput out =
        core::StepEngine(device.engine, field, selection, engine, input, workspace);
    // What the device renders: the coupling force, saturated at the device's limit.
    core::Vec3 rendered = out.force_on_master;
    const double magnitude = rendered.norm();
    if (magnitude > device.force_limit) rendered *= device.force_limit / magnitude;
    const core::Vec3 hand =
        human ? human->Step(state.position, state.velocity) : core::Vec3::Zero();
    TraceRow row;
    row.time = static_cast<double>(i) * dt;
    row.master_position = state.position;
    row.master_velocity = state.velocity;
    row.proxy_position = engine.proxy_position;
    row.desired_speed = out.guidance.speed;
    row.s = out.guidance.s;
    row.hand_force = hand;
    row.coupling_force = rendered;
    loop.trace.push_back(row);
    loop.time = row.time;
    loop.final_s = row.s;
    if (done(row)) {
      loop.reached = true;
      break;
    }
    core::StepMasterPlant(plant, state, rendered + hand, dt);
  }
  if (human) human->EndTrial();
  return loop;
}

std::vector<MotionSample> Motion(const std::vector<TraceRow>& trace) {
  std::vector<MotionSample> motion;
  motion.reserve(trace.size());
  for (const auto& r : trace) motion.push_back({r.time, r.master_position, r.master_velocity});
  return motion;
}

void MakeDirectory(const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw std::runtime_error("cannot create folder '" + dir + "': " + ec.message());
}

std::ofstream OpenOut(const std::string& path) {
  std::ofstream out(path);
  if (!out) throw std::runtime_error("cannot write '" + path + "'");
  return out;
}

std::string Format(const char* format, double a, double b) {
  char text[64];
  std::snprintf(text, sizeof text, format, a, b);
  return text;
}

core::GuidanceField DemonstrationField(const core::Demonstration& demo,
                                       const ExperimentDevice& device) {
  return core::GuidanceField(demo.path, demo.speed, device.guidance);
}

/// Records `trace` at `rate` Hz from `from` s on, through the file format when `path` is set.
std::vector<core::DemonstrationSample> Record(const std::vector<TraceRow>& trace, double rate,
                                              double from, const std::string& path,
                                              const std::string& source) {
  recording::Recording recording;
  recording.metadata.rate_hz = rate;
  recording.metadata.source = source;
  const double period = 1.0 / rate;
  double next = from;
  for (const auto& r : trace) {
    if (r.time + 1e-9 < next) continue;
    recording.samples.push_back({r.time, r.master_position});
    next += period;
  }
  if (path.empty()) return recording.samples;
  recording::WriteRecording(path, recording);
  return recording::ReadRecording(path).samples;
}
}  // namespace

std::vector<Condition> TableConditions() {
  using K = core::FixtureKind;
  return {{{K::kFreehand, false}, "freehand"},
          {{K::kPassive, true}, "passive_sg"},
          {{K::kPassive, false}, "passive"},
          {{K::kActive, true}, "active_sg"},
          {{K::kActive, false}, "active"}};
}

// ---------------------------------------------------------------- VI.A speed matching
std::vector<ConditionResult> RunSpeedMatching(const ExperimentSetup& setup,
                                              const SpeedMatchingTask& task) {
  core::AxisCosineSpeed profile;
  profile.x_start = task.x0;
  profile.x_end = task.xf;
  profile.mean = task.mean;
  profile.amplitude = task.amplitude;
  profile.cycles = task.cycles;
  auto field = std::make_shared<const core::GuidanceField>(
      core::LineSegment(core::Vec3(task.x0 - task.run_up - 0.01, 0, 0),
                        core::Vec3(task.xf + 0.03, 0, 0)),
      profile, setup.device.guidance);
  auto desired = [&](double x) {
    const double u = std::clamp((x - task.x0) / (task.xf - task.x0), 0.0, 1.0);
    return task.mean + task.amplitude * std::cos(kTwoPi * task.cycles * u);
  };
  const double nominal = (task.xf - task.x0 + task.run_up) / task.mean;
  std::vector<ConditionResult> results;
  const auto conditions = TableConditions();
  for (std::size_t c = 0; c < conditions.size(); ++c) {
    ConditionResult result{conditions[c], {}, {}, {}, {}, {}, {}};
    // One operator per condition, learning across its consecutive trials (section VI.A).
    HumanOperator human(setup.device.human_operator,
                        DeviceTask(Intention::kVisualProfile, field, setup), Mix(setup.seed, 1, c));
    for (int k = 0; k < setup.trials; ++k) {
      const Loop loop =
          RunLoop(setup.device, *field, conditions[c].selection, &human,
                  core::Vec3(task.x0 - task.run_up, 0, 0), 4.0 * nominal,
                  [&](const TraceRow& r) { return r.master_position.x() >= task.xf + 0.005; });
      std::vector<double> x, v;
      x.reserve(loop.trace.size());
      v.reserve(loop.trace.size());
      for (const auto& r : loop.trace) {
        x.push_back(r.master_position.x());
        v.push_back(r.master_velocity.x());
      }
      result.errors.push_back(SpeedMatchingError(x, v, desired, task.x0, task.xf));
      if (setup.keep_traces) result.traces.push_back(loop.trace);
    }
    results.push_back(std::move(result));
  }
  return results;
}

void WriteTrace(const std::string& path, const std::vector<TraceRow>& trace, int every) {
  std::ofstream out = OpenOut(path);
  out << "t,x,y,z,vx,vy,vz,speed,v_d,s,px,py,pz,fhx,fhy,fhz,fcx,fcy,fcz\n";
  char line[512];
  for (std::size_t i = 0; i < trace.size(); i += static_cast<std::size_t>(std::max(1, every))) {
    const TraceRow& r = trace[i];
    std::snprintf(line, sizeof line,
                  "%.3f,%.7g,%.7g,%.7g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.7g,%.7g,%.7g,%.5g,%.5g,"
                  "%.5g,%.5g,%.5g,%.5g\n",
                  r.time, r.master_position.x(), r.master_position.y(), r.master_position.z(),
                  r.master_velocity.x(), r.master_velocity.y(), r.master_velocity.z(),
                  r.master_velocity.norm(), r.desired_speed, r.s, r.proxy_position.x(),
                  r.proxy_position.y(), r.proxy_position.z(), r.hand_force.x(), r.hand_force.y(),
                  r.hand_force.z(), r.coupling_force.x(), r.coupling_force.y(),
                  r.coupling_force.z());
    out << line;
  }
  if (!out) throw std::runtime_error("writing '" + path + "' failed");
}

namespace {
void WriteConditionTraces(const ConditionResult& result, const std::string& dir) {
  for (std::size_t k = 0; k < result.traces.size(); ++k) {
    WriteTrace(dir + "/" + result.condition.name + "_trial" + std::to_string(k + 1) + ".csv",
               result.traces[k], 10);
  }
}
std::string Guidance(const Condition& c) { return c.selection.speed_guidance ? "yes" : "no"; }
std::string Fixture(const Condition& c) { return std::string(core::ToString(c.selection.kind)); }
}  // namespace

void WriteSpeedMatching(const std::vector<ConditionResult>& results, const SpeedMatchingTask& task,
                        const std::string& dir) {
  MakeDirectory(dir);
  std::ofstream errors = OpenOut(dir + "/errors.csv");
  errors << "condition,fixture,speed_guidance,trial,error_m2_per_s\n";
  std::ofstream table = OpenOut(dir + "/table2.md");
  table << "Speed matching (VI.A, table II): Err of eq. 23 in cm^2/s (1e-4 m^2/s), v_d(x) = "
        << task.mean << " + " << task.amplitude << " cos(2 pi " << task.cycles
        << " (x - x0)/(xf - x0)) m/s over [" << task.x0 << ", " << task.xf << "] m, "
        << (results.empty() ? 0 : results[0].errors.size()) << " trials per condition.\n\n"
        << "| Fixture | Speed guidance | Mean | Std. dev. | first 3 trials | last 3 trials |\n"
        << "|---|---|---|---|---|---|\n";
  for (const auto& r : results) {
    for (std::size_t k = 0; k < r.errors.size(); ++k) {
      errors << r.condition.name << "," << Fixture(r.condition) << "," << Guidance(r.condition)
             << "," << k + 1 << "," << r.errors[k] << "\n";
    }
    std::vector<double> cm;
    for (double e : r.errors) cm.push_back(e * 1e4);
    const MeanStd s = Summarise(cm);
    const std::size_t n = std::min<std::size_t>(3, cm.size());
    const MeanStd first = Summarise(std::vector<double>(cm.begin(), cm.begin() + n));
    const MeanStd last = Summarise(std::vector<double>(cm.end() - n, cm.end()));
    table << "| " << Fixture(r.condition) << " | " << Guidance(r.condition) << " | "
          << Format("%.2f | %.2f", s.mean, s.std) << " | "
          << Format("%.2f | %.2f", first.mean, last.mean) << " |\n";
    WriteConditionTraces(r, dir);
  }
}

// ---------------------------------------------------------------- VI.B speed discovery
std::vector<SpeedDiscoveryProfile> SpeedDiscoveryProfiles() {
  return {{"constant_0.06", core::ConstantSpeed{0.06}, false},
          {"constant_0.12", core::ConstantSpeed{0.12}, false},
          {"cosine_0.09+0.05cos", core::CosineSpeed{0.09, 0.05, 1.0, 0.0}, true},
          {"cosine_0.09+0.05cos2", core::CosineSpeed{0.09, 0.05, 2.0, 0.0}, true}};
}

std::vector<SpeedDiscoveryTrial> RunSpeedDiscovery(const ExperimentSetup& setup, double duration,
                                                   double transient) {
  const auto profiles = SpeedDiscoveryProfiles();
  std::mt19937_64 draw(Mix(setup.seed, 2));
  std::uniform_int_distribution<int> pick(0, static_cast<int>(profiles.size()) - 1);
  std::vector<SpeedDiscoveryTrial> trials;
  const double radius = 0.05;
  for (int k = 0; k < setup.trials; ++k) {
    SpeedDiscoveryTrial trial;
    // Every profile at least once when there are enough trials, then at random.
    trial.profile = k < static_cast<int>(profiles.size()) && setup.trials >= 4 ? k : pick(draw);
    auto field = std::make_shared<const core::GuidanceField>(
        core::Circle(core::Vec3::Zero(), core::Vec3::UnitZ(), radius, core::Vec3::UnitX()),
        profiles[static_cast<std::size_t>(trial.profile)].profile, setup.device.guidance);
    HumanOperator human(setup.device.human_operator,
                        DeviceTask(Intention::kHapticGuidance, field, setup),
                        Mix(setup.seed, 3, static_cast<std::uint64_t>(k)));
    Loop loop = RunLoop(setup.device, *field, {core::FixtureKind::kPassive, true}, &human,
                        core::Vec3(radius, 0, 0), duration, [](const TraceRow&) { return false; });
    double early = 0, late = 0, settled = 0;
    int n_early = 0, n_late = 0, n_settled = 0;
    for (const auto& r : loop.trace) {
      const double e = std::abs(r.desired_speed - r.master_velocity.norm());
      if (r.time <= 0.25 * duration) {
        early += e;
        ++n_early;
      } else if (r.time >= 0.75 * duration) {
        late += e;
        ++n_late;
      }
      if (r.time >= transient && r.time <= transient + 0.25 * duration) {
        settled += e;
        ++n_settled;
      }
    }
    trial.early_error = early / std::max(1, n_early);
    trial.late_error = late / std::max(1, n_late);
    trial.settled_error = settled / std::max(1, n_settled);
    if (setup.keep_traces) trial.trace = std::move(loop.trace);
    trials.push_back(std::move(trial));
  }
  return trials;
}

void WriteSpeedDiscovery(const std::vector<SpeedDiscoveryTrial>& trials, const std::string& dir) {
  MakeDirectory(dir);
  const auto profiles = SpeedDiscoveryProfiles();
  std::ofstream errors = OpenOut(dir + "/errors.csv");
  errors << "trial,profile,sinusoidal,early_error_m_per_s,late_error_m_per_s,"
            "settled_error_m_per_s\n";
  for (std::size_t k = 0; k < trials.size(); ++k) {
    const auto& p = profiles[static_cast<std::size_t>(trials[k].profile)];
    errors << k + 1 << "," << p.name << "," << (p.sinusoidal ? 1 : 0) << ","
           << trials[k].early_error << "," << trials[k].late_error << "," << trials[k].settled_error
           << "\n";
    if (!trials[k].trace.empty()) {
      WriteTrace(dir + "/trial" + std::to_string(k + 1) + "_" + p.name + ".csv", trials[k].trace,
                 10);
    }
  }
  std::ofstream table = OpenOut(dir + "/table.md");
  table << "Speed discovery (VI.B, figure 5): passive fixture with speed guidance, haptics only, "
           "circle of radius 0.05 m. Mean |v_d - |xdot_m|| in mm/s over the first and the last "
           "quarter of each trial.\n\n| Profile kind | Trials | First quarter | Last quarter |\n"
           "|---|---|---|---|\n";
  for (bool sinusoidal : {false, true}) {
    std::vector<double> early, late;
    for (const auto& t : trials) {
      if (profiles[static_cast<std::size_t>(t.profile)].sinusoidal != sinusoidal) continue;
      early.push_back(t.early_error * 1e3);
      late.push_back(t.late_error * 1e3);
    }
    const MeanStd e = Summarise(early), l = Summarise(late);
    table << "| " << (sinusoidal ? "sinusoidal" : "constant") << " | " << early.size() << " | "
          << Format("%.1f +- %.1f", e.mean, e.std) << " | " << Format("%.1f +- %.1f", l.mean, l.std)
          << " |\n";
  }
}

// ---------------------------------------------------------------- VI.C trajectory matching
TrajectoryResult RunTrajectoryMatching(const ExperimentSetup& setup, const TrajectoryTask& task,
                                       const std::string& recording_path) {
  const core::Helix helix(core::Vec3::Zero(), core::Vec3::UnitX(), task.radius, task.pitch,
                          task.turns, core::Vec3::UnitY());
  auto expert_field = std::make_shared<const core::GuidanceField>(
      helix, core::CosineSpeed{task.mean, task.amplitude, task.turns, 0.0}, setup.device.guidance);
  // The expert: knows the spiral and its speed exactly, no learning; demonstrates freehand.
  HumanOperatorParams expert_params = setup.device.human_operator;
  expert_params.path_memory_error = 0.0;
  expert_params.path_memory_shift = 0.0;
  expert_params.path_memory_scale = 0.0;
  expert_params.speed_memory_error = 0.0;
  expert_params.learning_rate = 0.0;
  HumanOperator expert(expert_params, DeviceTask(Intention::kRememberedPath, expert_field, setup),
                       Mix(setup.seed, 4));
  const core::Vec3 start = helix.Position(0.0);
  const double nominal = helix.Length() / task.mean;
  const Loop demo_loop =
      RunLoop(setup.device, *expert_field, {core::FixtureKind::kFreehand, false}, &expert, start,
              3.0 * nominal, [](const TraceRow& r) { return r.s >= 0.999; });
  auto recorded = Record(demo_loop.trace, task.record_rate, 0.0, recording_path,
                         "simulated expert, seed " + std::to_string(setup.seed));
  TrajectoryResult result{{}, recorded, core::BuildDemonstration(recorded, task.demonstration)};
  auto reference = std::make_shared<const core::GuidanceField>(
      DemonstrationField(result.reference, setup.device));
  const double max_time = 3.0 * result.reference.duration;
  for (const auto& condition : TableConditions()) {
    result.conditions.push_back({condition, {}, {}, {}, {}, {}, {}});
  }
  for (auto& c : result.conditions) {
    // The same student (the same first memory) starts every condition's series; within a series
    // its path memory carries over and learns from trial to trial (its speed memory is kept,
    // docs/operator.md). It is told whether a fixture guides it (the conditions are announced).
    OperatorTask student_task = DeviceTask(Intention::kRememberedPath, reference, setup);
    student_task.guided = c.condition.selection.kind != core::FixtureKind::kFreehand;
    student_task.haptics_only = true;
    HumanOperator student(setup.device.human_operator, std::move(student_task), Mix(setup.seed, 5));
    for (int k = 0; k < setup.trials; ++k) {
      c.memory_errors.push_back(student.PathMemoryError());
      // The trial ends at the end of the reference, or when the student has stopped where it
      // believes the path ends (the user's trajectory ends there: eq. 24's l).
      const Loop loop =
          RunLoop(setup.device, *reference, c.condition.selection, &student,
                  result.demonstration.front().position, max_time, [&student](const TraceRow& r) {
                    return r.s >= 0.999 || student.BelievesDone(kDoneHold);
                  });
      const TrajectoryErrors e = TrajectoryMatchingErrors(*reference, Motion(loop.trace));
      // Unfinished trials pay for the rest as eq. 23 does (metrics.hpp).
      c.errors.push_back(e.position_completed);
      c.speed_errors.push_back(e.speed_completed);
      c.finished.push_back(e.finished);
      c.final_s.push_back(e.final_s);
      if (setup.keep_traces) c.traces.push_back(loop.trace);
    }
  }
  return result;
}

void WriteTrajectoryMatching(const TrajectoryResult& result, const std::string& dir) {
  MakeDirectory(dir);
  {
    std::ofstream ref = OpenOut(dir + "/reference.csv");
    ref << "s,x,y,z,v,v_raw\n";
    const auto& samples = result.reference.path.samples();
    for (std::size_t i = 0; i < samples.size(); ++i) {
      ref << result.reference.speed.s[i] << "," << samples[i].x() << "," << samples[i].y() << ","
          << samples[i].z() << "," << result.reference.speed.speed[i] << ","
          << result.reference.raw_speed.speed[i] << "\n";
    }
  }
  std::ofstream errors = OpenOut(dir + "/errors.csv");
  errors << "condition,fixture,speed_guidance,trial,err_p_m,err_s_m,finished,memory_error_m\n";
  std::ofstream table = OpenOut(dir + "/table3.md");
  table << "Trajectory matching (VI.C, table III): Err_p (eq. 24, time-mean distance) and "
           "Err_s (eq. 25, integrated speed difference), both in mm; demonstration: spiral about "
           "x recorded at 100 Hz, "
        << result.demonstration.size() << " samples over " << result.reference.duration
        << " s.\n\n| Fixture | Speed guidance | Err_p mean | Err_p std | Err_s mean | Err_s std |\n"
           "|---|---|---|---|---|---|\n";
  for (const auto& c : result.conditions) {
    std::vector<double> p, s;
    for (std::size_t k = 0; k < c.errors.size(); ++k) {
      errors << c.condition.name << "," << Fixture(c.condition) << "," << Guidance(c.condition)
             << "," << k + 1 << "," << c.errors[k] << "," << c.speed_errors[k] << ","
             << (k < c.finished.size() && !c.finished[k] ? 0 : 1) << ","
             << (k < c.memory_errors.size() ? c.memory_errors[k] : 0.0) << "\n";
      p.push_back(c.errors[k] * 1e3);
      s.push_back(c.speed_errors[k] * 1e3);
    }
    const MeanStd mp = Summarise(p), ms = Summarise(s);
    table << "| " << Fixture(c.condition) << " | " << Guidance(c.condition) << " | "
          << Format("%.2f | %.2f", mp.mean, mp.std) << " | "
          << Format("%.1f | %.1f", ms.mean, ms.std) << " |\n";
    WriteConditionTraces(c, dir);
  }
}

// ---------------------------------------------------------------- pause demonstration
PauseResult RunPauseDemonstration(const ExperimentSetup& setup, double pause_duration) {
  const core::LineSegment line(core::Vec3::Zero(), core::Vec3(0.2, 0, 0));
  auto expert_field = std::make_shared<const core::GuidanceField>(line, core::ConstantSpeed{0.08},
                                                                  setup.device.guidance);
  HumanOperatorParams expert_params = setup.device.human_operator;
  expert_params.path_memory_error = 0.0;
  expert_params.path_memory_shift = 0.0;
  expert_params.path_memory_scale = 0.0;
  expert_params.speed_memory_error = 0.0;
  expert_params.learning_rate = 0.0;
  OperatorTask expert_task = DeviceTask(Intention::kRememberedPath, expert_field, setup);
  expert_task.pause_at = 0.5;
  expert_task.pause_duration = pause_duration;
  HumanOperator expert(expert_params, expert_task, Mix(setup.seed, 6));
  const Loop demo =
      RunLoop(setup.device, *expert_field, {core::FixtureKind::kFreehand, false}, &expert,
              line.start(), 20.0, [](const TraceRow& r) { return r.s >= 0.999; });
  // Recorded from 0.5 s on: the demonstration starts in motion, so the pause is its only stop.
  const auto samples = Record(demo.trace, 100.0, 0.5, "", "");
  core::DemonstrationParams paper_params;
  paper_params.bridge_pauses = false;
  PauseResult result{core::BuildDemonstration(samples, paper_params),
                     core::BuildDemonstration(samples, core::DemonstrationParams{}),
                     {}};
  const double max_time = 3.0 * result.ours.duration;
  for (bool bridged : {false, true}) {
    auto field = std::make_shared<const core::GuidanceField>(
        DemonstrationField(bridged ? result.ours : result.paper, setup.device));
    for (bool with_operator : {false, true}) {
      PauseRun run;
      run.bridged = bridged;
      run.with_operator = with_operator;
      run.name =
          std::string(bridged ? "ours" : "paper") + (with_operator ? "_student" : "_zero_input");
      std::unique_ptr<HumanOperator> student;
      if (with_operator) {
        student = std::make_unique<HumanOperator>(
            setup.device.human_operator, DeviceTask(Intention::kHapticGuidance, field, setup),
            Mix(setup.seed, 7));
      }
      Loop loop = RunLoop(setup.device, *field, {core::FixtureKind::kActive, true}, student.get(),
                          samples.front().position, max_time,
                          [](const TraceRow& r) { return r.s >= 0.98; });
      run.reached_end = loop.reached;
      run.time_to_end = loop.time;
      run.final_s = loop.final_s;
      if (setup.keep_traces) run.trace = std::move(loop.trace);
      result.runs.push_back(std::move(run));
    }
  }
  return result;
}

void WritePauseDemonstration(const PauseResult& result, const std::string& dir) {
  MakeDirectory(dir);
  {
    std::ofstream profile = OpenOut(dir + "/profiles.csv");
    profile << "s,v_paper,v_ours\n";
    for (std::size_t i = 0; i < result.ours.speed.s.size(); ++i) {
      profile << result.ours.speed.s[i] << "," << result.paper.speed.speed[i] << ","
              << result.ours.speed.speed[i] << "\n";
    }
  }
  std::ofstream table = OpenOut(dir + "/table.md");
  table << "Pause demonstration: a 0.2 m line at 0.08 m/s with a pause half way, replayed by the "
           "active fixture with speed guidance.\n\nPauses found:";
  for (const auto& p : result.ours.pauses) {
    table << " s in [" << p.s_begin << ", " << p.s_end << "], " << p.duration() << " s;";
  }
  table << "\n\n| Conversion | Operator | Reached s = 0.98 | Time (s) | Final s |\n"
           "|---|---|---|---|---|\n";
  for (const auto& run : result.runs) {
    table << "| " << (run.bridged ? "ours (bridged)" : "paper") << " | "
          << (run.with_operator ? "simulated student" : "none (hand released)") << " | "
          << (run.reached_end ? "yes" : "no") << " | "
          << Format("%.2f | %.3f", run.time_to_end, run.final_s) << " |\n";
    if (!run.trace.empty()) WriteTrace(dir + "/" + run.name + ".csv", run.trace, 10);
  }
}

}  // namespace teleop::sim
