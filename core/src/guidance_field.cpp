#include <teleop/core/guidance_field.hpp>

#include <algorithm>
#include <cmath>

namespace teleop::core {

ProblemList GuidanceParams::Validate() const {
  ProblemList problems;
  problems.Require(std::isfinite(correction_gain) && correction_gain >= 0.0, "correction_gain",
                   "a finite k_e >= 0 in 1/m", correction_gain);
  problems.Require(std::isfinite(window_length), "window_length",
                   "a finite length in m (<= 0: global search)", window_length);
  problems.Require(std::isfinite(min_direction_norm) && min_direction_norm > 0.0,
                   "min_direction_norm", "a finite value > 0", min_direction_norm);
  return problems;
}

GuidanceField::GuidanceField(Curve curve, SpeedProfile speed, GuidanceParams params)
    : curve_(std::move(curve)), speed_(std::move(speed)), params_(params) {
  params_.Validate().ThrowIfAny();
}

double GuidanceField::SpeedAt(double s, const Vec3& position,
                              const Vec3& /*tangent*/) const noexcept {
  return speed_.At(s, position);
}

GuidanceSample GuidanceField::Evaluate(const Vec3& x) const {
  return FromClosest(x, curve_.Closest(x));
}

GuidanceSample GuidanceField::EvaluateNear(const Vec3& x, double s_hint) const {
  if (params_.window_length <= 0.0) return Evaluate(x);
  return FromClosest(x, curve_.ClosestInWindow(x, s_hint, params_.window_length));
}

GuidanceSample GuidanceField::FromClosest(const Vec3& x, const CurvePoint& closest) const {
  GuidanceSample sample;
  sample.s = closest.s;
  sample.closest = closest.position;
  sample.tangent = closest.tangent;
  sample.correction = closest.position - x;  // eq. 4
  sample.distance = sample.correction.norm();
  sample.speed = speed_.At(closest.s, closest.position);  // eq. 3
  // Past the end of an open curve the closest point is the end point and x lies beyond the plane
  // normal to the tangent there: the field stops, pulling back to the end with zero speed.
  sample.past_end =
      !curve_.IsClosed() && closest.s >= 1.0 && closest.tangent.dot(x - closest.position) > 0.0;
  Vec3 along = sample.tangent;
  if (sample.past_end) {
    along.setZero();
    sample.speed = 0.0;
  }
  const Vec3 combined = along + params_.correction_gain * sample.correction;  // eq. 5
  const double norm = combined.norm();
  if (norm > params_.min_direction_norm) {
    sample.direction = combined / norm;  // eq. 6
  } else if (sample.past_end) {
    sample.direction.setZero();  // Exactly at the end point: no preferred direction.
  } else {
    sample.direction = sample.tangent;
  }
  return sample;
}

}  // namespace teleop::core
