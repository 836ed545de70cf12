#pragma once
// The guidance field of section II: at any point near the curve, the desired direction delta_d and
// speed v_d (eq. 3-6).

#include <teleop/core/curve.hpp>
#include <teleop/core/speed_profile.hpp>

namespace teleop::core {

struct GuidanceParams {
  /// k_e of eq. 5, 1/m: weight of the correction delta_c (m) against the unit tangent. At a
  /// deviation of 1/k_e the desired direction points 45 degrees back toward the curve.
  double correction_gain = 200.0;
  /// Half-width of the sliding window of closest-point matching (section VI.C), m of arc length.
  /// <= 0 selects the global search every step.
  double window_length = 0.05;
  /// Below this |delta_f| (eq. 6 undefined) delta_d falls back to the tangent delta_p.
  double min_direction_norm = 1e-9;

  ProblemList Validate() const;
};

/// The field evaluated at one point.
struct GuidanceSample {
  double s = 0.0;                  ///< c(T, x), in [0, 1].
  Vec3 closest = Vec3::Zero();     ///< T(c(T, x)), m.
  Vec3 tangent = Vec3::UnitX();    ///< delta_p (eq. 2), unit.
  Vec3 correction = Vec3::Zero();  ///< delta_c = T(c) - x (eq. 4), m.
  Vec3 direction = Vec3::UnitX();  ///< delta_d (eq. 6): unit, or zero past the end of the curve.
  double speed = 0.0;              ///< v_d = v(c(T, x)), m/s (zero past the end).
  double distance = 0.0;           ///< |delta_c|, m.
  bool past_end = false;           ///< Beyond the end of an open curve: the field stops there.
};

/// Curve + speed profile + gains. Immutable once built; building allocates (polylines), so build
/// it outside the control loop and hand it over whole.
class GuidanceField {
 public:
  GuidanceField(Curve curve, SpeedProfile speed, GuidanceParams params);

  /// Field at `x` with the global closest point.
  GuidanceSample Evaluate(const Vec3& x) const;
  /// Field at `x` with the closest point searched in the sliding window around `s_hint`
  /// (continuity on self-intersecting curves). Never allocates.
  GuidanceSample EvaluateNear(const Vec3& x, double s_hint) const;

  /// v(s) at the curve's point (s, position in m), m/s: speed().At(s, position). `tangent` is not
  /// read (it served a circle-only shortcut, now gone); callers may use speed().At directly.
  double SpeedAt(double s, const Vec3& position, const Vec3& tangent) const noexcept;

  const Curve& curve() const { return curve_; }
  const SpeedProfile& speed() const { return speed_; }
  const GuidanceParams& params() const { return params_; }

 private:
  GuidanceSample FromClosest(const Vec3& x, const CurvePoint& closest) const;
  Curve curve_;
  SpeedProfile speed_;
  GuidanceParams params_;
};

}  // namespace teleop::core
