#pragma once
// The three experiments of section VI, headless and reproducible, with the simulated operator of
// human_operator.hpp, plus the pause demonstration (docs/results-experiments.md).
// Compute functions return numbers (for tests); Write* functions put CSVs and Markdown in a folder.

#include <teleop/core/demonstration.hpp>
#include <teleop/sim/experiment_device.hpp>
#include <teleop/sim/human_operator.hpp>
#include <teleop/sim/metrics.hpp>

#include <cstdint>
#include <string>
#include <vector>

namespace teleop::sim {

struct ExperimentSetup {
  ExperimentDevice device;
  int trials = 10;
  std::uint64_t seed = 1;
  bool keep_traces = true;  ///< false: only the errors (tests).
  /// The operator's internal model of the tool includes its inertia (OperatorTask::
  /// expected_mass), not only its drag. Off by default: the shipped operator's results stay as
  /// measured (docs/results-experiments.md gives the population with and without it).
  bool inertia_model = false;
};

/// One row of a trial trace.
struct TraceRow {
  double time = 0.0;                                ///< s.
  core::Vec3 master_position = core::Vec3::Zero();  ///< m.
  core::Vec3 master_velocity = core::Vec3::Zero();  ///< m/s.
  core::Vec3 proxy_position = core::Vec3::Zero();   ///< m.
  double desired_speed = 0.0;                  ///< v_d the fixture aims at now (at the proxy), m/s.
  double s = 0.0;                              ///< Matched curve parameter of the proxy.
  core::Vec3 hand_force = core::Vec3::Zero();  ///< f_h, N.
  core::Vec3 coupling_force = core::Vec3::Zero();  ///< f_cm, N.
};

struct Condition {
  core::FixtureSelection selection;
  std::string name;  ///< e.g. "passive_sg".
};
/// Table II / III order: freehand, passive with and without speed guidance, active with and
/// without.
std::vector<Condition> TableConditions();

struct ConditionResult {
  Condition condition;
  std::vector<double> errors;        ///< Per trial: eq. 23 (m^2/s) or Err_p (m).
  std::vector<double> speed_errors;  ///< Per trial: Err_s (m), trajectory matching only.
  /// Per trial, trajectory matching only: the student reached the end of the reference (an
  /// unfinished trial's Err_p and Err_s include the rest, metrics.hpp).
  std::vector<bool> finished;
  /// Per trial, trajectory matching only: the matched s of the trial's last sample
  /// (TrajectoryErrors
  /// ::final_s); a finished trial has final_s >= 0.999.
  std::vector<double> final_s;
  /// Per trial, trajectory matching only: the student's path memory error across the path at the
  /// trial's start (HumanOperator::PathMemoryError), m.
  std::vector<double> memory_errors;
  std::vector<std::vector<TraceRow>> traces;
};

// --- VI.A speed matching (table II) ---
struct SpeedMatchingTask {
  double x0 = 0.0, xf = 0.15;                          ///< m.
  double mean = 0.06, amplitude = 0.03, cycles = 2.0;  ///< v_d(x), m/s.
  double run_up = 0.02;                                ///< Start this far before x0, at rest, m.
};
std::vector<ConditionResult> RunSpeedMatching(const ExperimentSetup& setup,
                                              const SpeedMatchingTask& task = {});
void WriteSpeedMatching(const std::vector<ConditionResult>& results, const SpeedMatchingTask& task,
                        const std::string& dir);

// --- VI.B speed discovery (figure 5) ---
struct SpeedDiscoveryTrial {
  int profile = 0;  ///< Index into SpeedDiscoveryProfiles().
  std::vector<TraceRow> trace;
  double early_error = 0.0,
         late_error = 0.0;  ///< Mean |v_d - |xdot_m||, first / last quarter, m/s.
  /// Mean |v_d - |xdot_m|| over [transient, transient + duration / 4], after the start from rest,
  /// m/s: the early error figure 5's decrease is measured from.
  double settled_error = 0.0;
};
struct SpeedDiscoveryProfile {
  std::string name;
  core::SpeedProfile profile;
  bool sinusoidal;
};
std::vector<SpeedDiscoveryProfile> SpeedDiscoveryProfiles();
/// `transient`: the start from rest left out of settled_error, s (2 s: 25 time constants of a
/// 2 Hz command bandwidth, 20 haptic delays of 0.1 s; chosen before measuring).
std::vector<SpeedDiscoveryTrial> RunSpeedDiscovery(const ExperimentSetup& setup,
                                                   double duration = 20.0, double transient = 2.0);
void WriteSpeedDiscovery(const std::vector<SpeedDiscoveryTrial>& trials, const std::string& dir);

// --- VI.C trajectory matching (table III) ---
struct TrajectoryTask {
  double radius = 0.03, pitch = 0.025, turns = 2.5;  ///< Spiral about the x axis, m.
  double mean = 0.08, amplitude = 0.03;              ///< Expert's speed, m/s, one cycle per turn.
  double record_rate = 100.0;                        ///< Hz.
  core::DemonstrationParams demonstration;
};
struct TrajectoryResult {
  std::vector<ConditionResult> conditions;
  std::vector<core::DemonstrationSample> demonstration;  ///< As recorded (read back).
  core::Demonstration reference;
};
/// `recording_path`: where the expert's recording is written and read back from (empty: kept in
/// memory only).
TrajectoryResult RunTrajectoryMatching(const ExperimentSetup& setup, const TrajectoryTask& task,
                                       const std::string& recording_path);
void WriteTrajectoryMatching(const TrajectoryResult& result, const std::string& dir);

// --- Pause demonstration (issue: the paper's method fails at a pause) ---
struct PauseRun {
  std::string name;            ///< e.g. "paper_zero_input".
  bool bridged = false;        ///< Our conversion (true) or the paper's (false).
  bool with_operator = false;  ///< Simulated student, or the device alone (zero input).
  bool reached_end = false;
  double time_to_end = 0.0;  ///< s (the time-out when not reached).
  double final_s = 0.0;
  std::vector<TraceRow> trace;
};
struct PauseResult {
  core::Demonstration paper, ours;
  std::vector<PauseRun> runs;
};
/// An expert demonstrates a 0.2 m line at 0.08 m/s with a `pause_duration` s pause half way;
/// the active fixture with speed guidance replays it with both conversions, with the hand
/// released and with a simulated student.
PauseResult RunPauseDemonstration(const ExperimentSetup& setup, double pause_duration = 1.5);
void WritePauseDemonstration(const PauseResult& result, const std::string& dir);

/// Writes a trace as CSV: t,x,y,z,vx,vy,vz,speed,v_d,s,px,py,pz,fhx,fhy,fhz,fcx,fcy,fcz.
void WriteTrace(const std::string& path, const std::vector<TraceRow>& trace, int every = 1);

}  // namespace teleop::sim
