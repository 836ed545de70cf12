#pragma once
// A simulated human operator for the experiments of section VI (docs/operator.md gives every
// equation, the parameter values and their sources).
//
// The hand holds the stylus through an arm impedance: f_h = K (x_eq + xi - x_m) +
// B_h (u - xdot_m) + n, where x_eq is the equilibrium point the operator commands, u its
// velocity, xi physiological tremor and n signal-dependent force noise; K is K_h, except across
// the path for an operator told that a fixture guides it, whose arm is relaxed there
// (relaxed_stiffness). The hand's mass moves with the device (HandMass(), add it to the plant).
// The device's force therefore acts on the hand through this impedance. The command u is the
// intention low-passed to the voluntary bandwidth and built from delayed perception:
//   u_raw = v_cmd t_op + [P_op(s_op) + a - x_hat]_perp / T_path,
//   v_cmd = v_source - Y (f_along - D_exp v_along - M_exp a_along) / B_h,
//   da/dt = -Y (f - M_exp a)_perp / (K_perp T_path),
// with x_hat the hand position predicted over the proprioceptive delay, P_op the operator's model
// of the path (with memory errors for a remembered path), D_exp the drag it expects of the bare
// device, M_exp the inertia it expects (device and hand), Y the guidance yield (1: lets unexpected
// forces move the hand as the relaxed arm would) and v_source the intended speed: the displayed
// profile (visual), a learned memory of the speed along the path (haptic, remembered), or a blend.
// The memory learns at a fixed fraction per pass: from the error seen on the display (visual:
// error-based), or towards the executed speed (haptic, remembered: use-dependent);
// docs/operator.md. A remembered path (the haptics-only student) is the demonstration rescaled,
// shifted and displaced; it learns, trial by trial, towards where the hand went. That student
// weighs a felt cue against its memory by reliability (Ernst & Banks 2002) and by plausibility
// (causal inference): across the path its shift a relaxes to w p c, with c = a - f_perp / K_perp
// where the cue says the path is, w = sigma_m^2 / (sigma_m^2 + sigma_h^2) and
// p = exp(-|c|^2 / (2 (sigma_m^2 + sigma_h^2))); along it the yield is scaled by w_v p_v; an
// implausible cue is resisted with a stiffer grip. Everything is sized in BeginTrial(); Step()
// never allocates.

#include <teleop/core/guidance_field.hpp>
#include <teleop/sim/human_operator_params.hpp>

#include <memory>
#include <random>
#include <vector>

namespace teleop::sim {

enum class Intention {
  kVisualProfile,   ///< Follows the displayed v_d along the displayed path (section VI.A).
  kHapticGuidance,  ///< Explores with haptics only, speed unknown (section VI.B).
  kRememberedPath,  ///< Traces a remembered path at a remembered speed (section VI.C).
};

struct OperatorTask {
  Intention intention = Intention::kVisualProfile;
  /// The path and speed shown (visual) or demonstrated (remembered); for haptic guidance only the
  /// path is known (the operator is told to move along it; its speed profile stays unknown).
  std::shared_ptr<const core::GuidanceField> reference;
  /// D_exp: force per speed the operator expects to need on the bare device, N s/m.
  double expected_drag = 0.0;
  /// M_exp: the mass the operator expects its force to accelerate (device and own hand), kg:
  /// its internal model of the tool's inertia (Flanagan & Wing 1997), subtracted with the drag
  /// from the felt force before the rest is read as guidance. 0: no inertial model.
  double expected_mass = 0.0;
  /// The operator knows a fixture guides it and lets it steer across the path: its arm is
  /// relaxed there (stiffness relaxed_stiffness instead of hand_stiffness).
  bool guided = false;
  /// The haptics-only student of section VI.C (kRememberedPath only): its memory of the path is
  /// also shifted and rescaled as a whole and learns over trials; it weighs felt cues against
  /// its memories by reliability and plausibility, and resists what it does not believe
  /// (docs/operator.md, "A haptics-only student"). false: the laws of every other operator.
  bool haptics_only = false;
  /// A scripted pause (the expert of the pause demonstration): on passing s = pause_at the
  /// intended speed is zero for pause_duration seconds. pause_at < 0: none.
  double pause_at = -1.0;
  double pause_duration = 0.0;  ///< s.
};

class HumanOperator {
 public:
  /// Draws the memory errors of this operator from `seed`. Throws core::ParameterError.
  HumanOperator(const HumanOperatorParams& params, OperatorTask task, std::uint64_t seed);

  /// Starts a trial with the hand at rest at `hand_position` (m), stepped every `dt` s.
  /// The speed memory carries over from previous trials.
  void BeginTrial(const core::Vec3& hand_position, double dt);
  /// Force of the hand on the master, N, given the master state now. Never allocates.
  core::Vec3 Step(const core::Vec3& master_position, const core::Vec3& master_velocity) noexcept;
  /// Ends a trial: from the next one on, a visual operator also uses its memory.
  void EndTrial();

  double HandMass() const { return params_.hand_mass; }
  /// Operator's current belief of its progress along its path model, in [0, 1].
  double believed_s() const { return s_predicted_; }
  /// Remembered speed at s (m/s), for plots and tests.
  double RememberedSpeed(double s) const;
  const core::Curve& path_model() const { return path_model_; }
  /// RMS distance across the path between the path model and the reference, m (0 unless the
  /// intention is kRememberedPath): the memory's error, improving over guided trials of a
  /// haptics-only student.
  double PathMemoryError() const;
  /// Weight of the haptic cue across the path against the memory this trial (Ernst & Banks 2002):
  /// sigma_m^2 / (sigma_m^2 + haptic_position_sd^2); 1 unless OperatorTask::haptics_only.
  double cue_weight() const { return cue_weight_; }
  /// How much stiffer than relaxed_stiffness the grip across the path is now, N/m: > 0 while the
  /// operator resists a cue it finds implausible.
  double resisting() const { return resisting_; }
  int trials() const { return trials_; }
  /// The operator believes it reached the end of its (open) path at least `hold` s ago: it has
  /// stopped there and would say it is done.
  bool BelievesDone(double hold) const {
    return end_reached_at_ >= 0.0 && time_ - end_reached_at_ >= hold;
  }

 private:
  std::size_t Bin(double s) const;
  void RebuildPathModel(bool closed);
  const core::Vec3& Delayed(const std::vector<core::Vec3>& ring, std::size_t steps) const;

  HumanOperatorParams params_;
  OperatorTask task_;
  std::mt19937_64 random_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  core::Curve path_model_;
  std::vector<core::Vec3> model_points_;  // The path model's samples, m.
  std::vector<core::Vec3> truth_points_;  // The reference at the same s, m.
  std::vector<double> model_arc_;         // Per sample: its normalised arc length on the model.
  std::vector<core::Vec3> offset_sum_;    // Per sample: sum of the trusted shifts this trial, m.
  std::vector<int> offset_count_;
  double memory_sd_ = 0.0;         // sigma_m this trial, m.
  double cue_weight_ = 1.0;        // Haptic cue weight across the path.
  double speed_cue_weight_ = 1.0;  // Haptic cue weight along it.
  double resisting_ = 0.0;
  std::vector<double> memory_;       // Remembered speed per bin, m/s.
  std::vector<unsigned char> seen_;  // Visual intention: bin visited in a previous trial.
  bool memory_ready_ = false;
  int trials_ = 0;

  // Per-trial state.
  double dt_ = 0.001;
  std::size_t haptic_steps_ = 0, visual_steps_ = 0, head_ = 0;
  std::vector<core::Vec3> ring_position_, ring_velocity_, ring_force_;
  core::Vec3 x_eq_ = core::Vec3::Zero(), u_ = core::Vec3::Zero();
  core::Vec3 offset_ = core::Vec3::Zero();  // a: yielded shift of the intended path, m.
  core::Vec3 tremor_phase_ = core::Vec3::Zero(), noise_ = core::Vec3::Zero();
  core::Vec3 last_force_ = core::Vec3::Zero();
  double unexpected_along_ = 0.0;  // Low-passed unexpected force along the path, N.
  core::Vec3 unexpected_across_ = core::Vec3::Zero();
  double speed_error_state_ = 0.0;
  double stiffness_across_ = 0.0;  // N/m: hand_stiffness, or relaxed_stiffness when guided.
  double s_predicted_ = 0.0, s_delayed_ = 0.0, s_visual_ = 0.0;
  double time_ = 0.0, pause_until_ = -1.0;
  double end_reached_at_ = -1.0;  // s: when s_predicted_ reached the end; < 0: not yet.
  bool paused_once_ = false;
};

}  // namespace teleop::sim
