#pragma once
// Advancing a (cos, sin) pair by a small angle without calling sin and cos: angle addition with
// the Taylor series of the step's sine and cosine. Used where an angle moves a little per step
// (the helix's Newton iteration, a scripted operator on a circle).

namespace teleop::core {

/// Largest |step| (rad) RotateBySmallAngle is exact for: the series' truncation,
/// |step|^11 / 11! < 1e-21 |step|, is below double rounding.
constexpr double kMaxSmallRotation = 0.05;

/// (cosine, sine) of an angle a -> of a + step, for |step| <= kMaxSmallRotation; equal to
/// std::cos / std::sin of a + step to a few ulp. Series to step^9 / step^10, or to step^3 /
/// step^4 for |step| < 1e-3 (truncation < 1e-17 there).
inline void RotateBySmallAngle(double step, double& cosine, double& sine) noexcept {
  const double step2 = step * step;
  double sin_step, cos_step;
  if (step2 < 1e-6) {
    sin_step = step * (1.0 - step2 * (1.0 / 6.0));
    cos_step = 1.0 - step2 * (0.5 - step2 * (1.0 / 24.0));
  } else {
    sin_step =
        step * (1.0 - step2 * (1.0 / 6.0) *
                          (1.0 - step2 * (1.0 / 20.0) *
                                     (1.0 - step2 * (1.0 / 42.0) * (1.0 - step2 * (1.0 / 72.0)))));
    cos_step =
        1.0 -
        step2 * 0.5 *
            (1.0 - step2 * (1.0 / 12.0) *
                       (1.0 - step2 * (1.0 / 30.0) *
                                  (1.0 - step2 * (1.0 / 56.0) * (1.0 - step2 * (1.0 / 90.0)))));
  }
  const double rotated_sine = sine * cos_step + cosine * sin_step;
  cosine = cosine * cos_step - sine * sin_step;
  sine = rotated_sine;
}

}  // namespace teleop::core
