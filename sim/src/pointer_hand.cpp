#include <teleop/sim/pointer_hand.hpp>

#include <algorithm>
#include <cmath>

namespace teleop::sim {

core::ProblemList PointerHandParams::Validate() const {
  core::ProblemList p;
  p.Require(max_age_ns > 0, "pointer.max_age_ns", "> 0", static_cast<double>(max_age_ns));
  p.Require(std::isfinite(max_stiffness) && max_stiffness >= 0.0, "pointer.max_stiffness",
            "finite, >= 0 N/m", max_stiffness);
  p.Require(std::isfinite(max_damping) && max_damping >= 0.0, "pointer.max_damping",
            "finite, >= 0 N s/m", max_damping);
  p.Require(std::isfinite(force_limit) && force_limit > 0.0, "pointer.force_limit", "finite, > 0 N",
            force_limit);
  return p;
}

PointerHandOutput PointerHandForce(const PointerHandParams& params, const PointerSample& sample,
                                   std::int64_t now_ns, const core::Vec3& position,
                                   const core::Vec3& velocity) noexcept {
  PointerHandOutput out;
  if (!sample.received) return out;
  const std::int64_t age = now_ns - sample.stamp_ns;
  if (age > params.max_age_ns || age < -params.max_age_ns) {
    out.verdict = PointerVerdict::kStale;
    return out;
  }
  if (!sample.active) {
    out.verdict = PointerVerdict::kReleased;
    return out;
  }
  if (!sample.target.allFinite() || !std::isfinite(sample.stiffness) ||
      !std::isfinite(sample.damping) || !position.allFinite() || !velocity.allFinite()) {
    out.verdict = PointerVerdict::kNonFinite;
    return out;
  }
  const double k = std::clamp(sample.stiffness, 0.0, params.max_stiffness);
  const double b = std::clamp(sample.damping, 0.0, params.max_damping);
  out.clamped = k != sample.stiffness || b != sample.damping;
  out.force = k * (sample.target - position) - b * velocity;
  const double norm = out.force.norm();
  if (norm > params.force_limit) {
    out.force *= params.force_limit / norm;
    out.clamped = true;
  }
  out.verdict = PointerVerdict::kDriving;
  return out;
}

bool PointerClutch(const PointerHandParams& params, const PointerSample& sample,
                   std::int64_t now_ns) noexcept {
  const std::int64_t age = now_ns - sample.stamp_ns;
  return sample.received && sample.clutch && age <= params.max_age_ns && age >= -params.max_age_ns;
}

}  // namespace teleop::sim
