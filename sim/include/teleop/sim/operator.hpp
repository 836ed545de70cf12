#pragma once
// Scripted operators for headless runs: the hand that pushes the simulated master.

#include <teleop/core/guidance_field.hpp>
#include <teleop/sim/operator_params.hpp>

#include <cstdint>
#include <memory>

namespace teleop::sim {

struct OperatorInput {
  double time = 0.0;                                ///< s since start.
  core::Vec3 master_position = core::Vec3::Zero();  ///< m.
  core::Vec3 master_velocity = core::Vec3::Zero();  ///< m/s.
};

/// step: a constant force (section V), optionally released; zero: no hand; tracking: a hand that
/// follows the guidance curve at its speed profile through a spring-damper (a simple intention).
class ScriptedOperator {
 public:
  /// `path` is needed by `tracking` only (may be null otherwise). Throws core::ParameterError if
  /// it is missing or the type is unknown.
  ScriptedOperator(const OperatorParams& params, std::shared_ptr<const core::GuidanceField> path);
  /// Force of the hand on the master, N, tremor included. Never allocates.
  core::Vec3 HandForce(const OperatorInput& input) noexcept;
  /// Buttons held at `time` s (bit 0: clutch, from operator.clutch).
  std::uint32_t Buttons(double time) const noexcept;

 private:
  core::Vec3 IntendedForce(const OperatorInput& input) noexcept;
  /// Tracking on a circle: the curve's points from cos/sin pairs advanced by rotations.
  core::Vec3 TrackCircle(const OperatorInput& input, double dt) noexcept;
  enum class Kind { kZero, kStep, kTracking };
  OperatorParams params_;
  Kind kind_ = Kind::kZero;  // params_.type, parsed once (the step runs at 1 kHz).
  core::Vec3 tremor_direction_ = core::Vec3::Zero();  // Unit vector.
  bool speed_reads_point_ = false;  // The profile is v_d(x): it needs the curve's point.
  std::shared_ptr<const core::GuidanceField> path_;
  double s_intended_ = 0.0;
  // Tracking a circle: cos and sin of 2 pi s at s_intended_ and at the aim point s_aim_, rotated
  // by each step's small increment instead of a sincos each; exact every kExactEvery steps.
  const core::Circle* circle_ = nullptr;
  double s_aim_ = 0.0;
  double intended_cos_ = 1.0, intended_sin_ = 0.0;
  double aim_cos_ = 1.0, aim_sin_ = 0.0;
  int steps_since_exact_ = 0;  // 0: the next step computes both pairs with sin and cos.
  double last_time_ = 0.0;
  bool started_ = false;
};

}  // namespace teleop::sim
