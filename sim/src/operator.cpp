#include <teleop/sim/operator.hpp>

#include <algorithm>
#include <cmath>
#include <variant>

namespace teleop::sim {

ScriptedOperator::ScriptedOperator(const config::OperatorConfig& params,
                                   std::shared_ptr<const core::GuidanceField> path)
    : params_(params), path_(std::move(path)) {
  if (params_.type == "tracking" && !path_) {
    throw config::ConfigError("operator.type: 'tracking' needs a trajectory to follow");
  }
}

std::uint32_t ScriptedOperator::Buttons(double time) const noexcept {
  for (const auto& interval : params_.clutch) {
    if (time >= interval[0] && time < interval[1]) return 1u;
  }
  return 0u;
}

core::Vec3 ScriptedOperator::HandForce(const OperatorInput& input) noexcept {
  core::Vec3 tremor = core::Vec3::Zero();
  if (params_.tremor_amplitude > 0.0) {
    tremor = params_.tremor_amplitude *
             std::sin(6.283185307179586 * params_.tremor_frequency * input.time) *
             params_.tremor_direction.normalized();
  }
  return IntendedForce(input) + tremor;
}

core::Vec3 ScriptedOperator::IntendedForce(const OperatorInput& input) noexcept {
  if (params_.type == "zero") return core::Vec3::Zero();
  if (params_.type == "step") {
    const bool released = params_.release_at >= 0.0 && input.time >= params_.release_at;
    const bool before = input.time < params_.step_at;
    return released || before ? core::Vec3::Zero() : params_.step_force;
  }
  // tracking: the hand aims at a point moving along the curve at the profile's speed.
  const core::Curve& curve = path_->curve();
  if (!started_) {
    s_intended_ = path_->Evaluate(input.master_position).s;
    last_time_ = input.time;
    started_ = true;
  }
  const double dt = std::max(0.0, input.time - last_time_);
  last_time_ = input.time;
  const double length = curve.Length();
  // Only a speed given along a spatial axis reads the point (saves a curve evaluation per step).
  const core::SpeedProfile& profile = path_->speed();
  const bool needs_point = std::holds_alternative<core::AxisCosineSpeed>(profile.variant());
  const double speed =
      profile.At(s_intended_, needs_point ? curve.Position(s_intended_) : core::Vec3::Zero());
  s_intended_ += speed * dt / length;
  if (curve.IsClosed()) {
    s_intended_ -= std::floor(s_intended_);
  } else {
    s_intended_ = std::min(s_intended_, 1.0);
  }
  double s_aim = s_intended_ + speed * params_.lead_time / length;
  s_aim = curve.IsClosed() ? s_aim - std::floor(s_aim) : std::min(s_aim, 1.0);
  const core::Vec3 target = curve.Position(s_aim);
  const core::Vec3 target_velocity = speed * curve.Tangent(s_intended_);
  return params_.hand_stiffness * (target - input.master_position) +
         params_.hand_damping * (target_velocity - input.master_velocity);
}

}  // namespace teleop::sim
