#include <teleop/sim/operator.hpp>

#include <algorithm>
#include <cmath>
#include <variant>

namespace teleop::sim {

ScriptedOperator::ScriptedOperator(const config::OperatorConfig& params,
                                   std::shared_ptr<const core::GuidanceField> path)
    : params_(params), path_(std::move(path)) {
  if (params_.type == "tracking") {
    kind_ = Kind::kTracking;
  } else if (params_.type == "step") {
    kind_ = Kind::kStep;
  } else if (params_.type == "zero") {
    kind_ = Kind::kZero;
  } else {
    throw config::ConfigError("operator.type: expected one of zero, step, tracking, found '" +
                              params_.type + "'");
  }
  if (kind_ == Kind::kTracking && !path_) {
    throw config::ConfigError("operator.type: 'tracking' needs a trajectory to follow");
  }
  if (params_.tremor_direction.norm() > 0.0) {
    tremor_direction_ = params_.tremor_direction.normalized();
  }
  speed_reads_point_ =
      path_ && std::holds_alternative<core::AxisCosineSpeed>(path_->speed().variant());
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
             tremor_direction_;
  }
  return IntendedForce(input) + tremor;
}

core::Vec3 ScriptedOperator::IntendedForce(const OperatorInput& input) noexcept {
  if (kind_ == Kind::kZero) return core::Vec3::Zero();
  if (kind_ == Kind::kStep) {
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
  // Speed and direction of the intended point at the start of this period.
  const core::Vec3 tangent = curve.Tangent(s_intended_);
  const double speed = path_->SpeedAt(
      s_intended_, speed_reads_point_ ? curve.Position(s_intended_) : core::Vec3::Zero(), tangent);
  s_intended_ += speed * dt / length;
  if (curve.IsClosed()) {
    s_intended_ -= std::floor(s_intended_);
  } else {
    s_intended_ = std::min(s_intended_, 1.0);
  }
  double s_aim = s_intended_ + speed * params_.lead_time / length;
  s_aim = curve.IsClosed() ? s_aim - std::floor(s_aim) : std::min(s_aim, 1.0);
  const core::Vec3 target = curve.Position(s_aim);
  const core::Vec3 target_velocity = speed * tangent;
  return params_.hand_stiffness * (target - input.master_position) +
         params_.hand_damping * (target_velocity - input.master_velocity);
}

}  // namespace teleop::sim
