#include <teleop/sim/operator.hpp>

#include <teleop/core/constants.hpp>
#include <teleop/core/small_rotation.hpp>

#include <algorithm>
#include <cmath>
#include <variant>

namespace teleop::sim {
namespace {

using teleop::core::kTwoPi;
// Rotations of a circle's cos/sin pair drift by ~1e-16 per step; recompute after this many.
constexpr int kExactEvery = 64;

/// The pair (c, s) of 2 pi s_old moved to 2 pi s_new (both in [0, 1)): a rotation when the step
/// is small and `exact` is false, else cos and sin of 2 pi s_new.
void MovePair(double s_old, double s_new, bool exact, double& c, double& s) {
  double gap = s_new - s_old;
  gap -= std::nearbyint(gap);  // The short way across the seam s = 0 = 1.
  const double step = kTwoPi * gap;
  if (!exact && std::abs(step) <= core::kMaxSmallRotation) {
    core::RotateBySmallAngle(step, c, s);
  } else {
    const double theta = kTwoPi * s_new;
    c = std::cos(theta);
    s = std::sin(theta);
  }
}

}  // namespace

ScriptedOperator::ScriptedOperator(const OperatorParams& params,
                                   std::shared_ptr<const core::GuidanceField> path)
    : params_(params), path_(std::move(path)) {
  if (params_.type == "tracking") {
    kind_ = Kind::kTracking;
  } else if (params_.type == "step") {
    kind_ = Kind::kStep;
  } else if (params_.type == "zero") {
    kind_ = Kind::kZero;
  } else {
    throw core::ParameterError(
        {"operator.type: expected one of zero, step, tracking, found '" + params_.type + "'"});
  }
  if (kind_ == Kind::kTracking && !path_) {
    throw core::ParameterError({"operator.type: 'tracking' needs a trajectory to follow"});
  }
  if (params_.tremor_direction.norm() > 0.0) {
    tremor_direction_ = params_.tremor_direction.normalized();
  }
  speed_reads_point_ =
      path_ && std::holds_alternative<core::AxisCosineSpeed>(path_->speed().variant());
  if (path_) circle_ = std::get_if<core::Circle>(&path_->curve().variant());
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
    tremor = params_.tremor_amplitude * std::sin(kTwoPi * params_.tremor_frequency * input.time) *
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
  if (circle_ != nullptr) return TrackCircle(input, dt);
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

// IntendedForce on a circle, the same law: theta = 2 pi s, tangent -sin u + cos v, point
// centre + r (cos u + sin v), with the pairs moved by MovePair (equal to sin/cos to ~1e-15).
core::Vec3 ScriptedOperator::TrackCircle(const OperatorInput& input, double dt) noexcept {
  const core::Circle& circle = *circle_;
  const bool exact = steps_since_exact_ == 0;
  if (exact) {
    const double theta = kTwoPi * s_intended_;
    intended_cos_ = std::cos(theta);
    intended_sin_ = std::sin(theta);
  }
  steps_since_exact_ = (steps_since_exact_ + 1) % kExactEvery;
  const double length = circle.Length();
  const core::Vec3 tangent = -intended_sin_ * circle.u() + intended_cos_ * circle.v();
  const core::Vec3 point =
      speed_reads_point_
          ? core::Vec3(circle.centre() +
                       circle.radius() * (intended_cos_ * circle.u() + intended_sin_ * circle.v()))
          : core::Vec3::Zero();
  const double speed = path_->SpeedAt(s_intended_, point, tangent);
  const double s_previous = s_intended_;
  s_intended_ += speed * dt / length;
  s_intended_ -= std::floor(s_intended_);
  MovePair(s_previous, s_intended_, exact, intended_cos_, intended_sin_);
  double s_aim = s_intended_ + speed * params_.lead_time / length;
  s_aim -= std::floor(s_aim);
  MovePair(s_aim_, s_aim, exact, aim_cos_, aim_sin_);
  s_aim_ = s_aim;
  const core::Vec3 target =
      circle.centre() + circle.radius() * (aim_cos_ * circle.u() + aim_sin_ * circle.v());
  const core::Vec3 target_velocity = speed * tangent;
  return params_.hand_stiffness * (target - input.master_position) +
         params_.hand_damping * (target_velocity - input.master_velocity);
}

}  // namespace teleop::sim
