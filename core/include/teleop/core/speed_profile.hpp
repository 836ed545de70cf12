#pragma once
// Speed profiles v(s) associated with a guidance curve (paper eq. 3). Speeds in m/s, never
// negative (validated at construction). Queries never throw and never allocate.

#include <teleop/core/types.hpp>

#include <string>
#include <variant>
#include <vector>

namespace teleop::core {

/// v(s) = speed.
struct ConstantSpeed {
  double speed = 0.0;  ///< m/s, >= 0.
};

/// v(s) = mean + amplitude * cos(2 pi cycles s + phase). On a Circle the angle is theta = 2 pi s,
/// so cycles = 1, phase = 0 gives the paper's v(theta) = a + b cos(theta) (section VI.B:
/// 0.21 + 0.2 cos theta).
struct CosineSpeed {
  double mean = 0.0;       ///< m/s.
  double amplitude = 0.0;  ///< m/s; mean - |amplitude| must be >= 0.
  double cycles = 1.0;     ///< Periods over s in [0, 1].
  double phase = 0.0;      ///< rad.
};

/// Speeds sampled over s (a demonstration), linearly interpolated, held at the ends.
struct SampledSpeed {
  std::vector<double> s;      ///< Strictly increasing, in [0, 1].
  std::vector<double> speed;  ///< m/s, >= 0, same size as s.
};

/// A function of position along an axis, v_d(x), for the 1-D speed-matching test (section VI.A):
/// x = axis . (p - origin) with p the closest point on the curve;
/// v_d(x) = mean + amplitude * cos(2 pi cycles u + phase), u = (x - x_start) / (x_end - x_start)
/// clamped to [0, 1].
struct AxisCosineSpeed {
  Vec3 origin = Vec3::Zero();
  Vec3 axis = Vec3::UnitX();  ///< Normalised at construction.
  double x_start = 0.0;       ///< m.
  double x_end = 1.0;         ///< m, != x_start.
  double mean = 0.0;          ///< m/s.
  double amplitude = 0.0;     ///< m/s; mean - |amplitude| >= 0.
  double cycles = 1.0;
  double phase = 0.0;  ///< rad.
};

/// The checks SpeedProfile's construction applies to each kind (keys named after the members),
/// without building one.
ProblemList CheckSpeed(const ConstantSpeed& profile);
ProblemList CheckSpeed(const CosineSpeed& profile);
ProblemList CheckSpeed(const AxisCosineSpeed& profile);
/// Sampled speeds: parameters `s`, speeds `speed` named `speed_key`[i] in the messages.
ProblemList CheckSampledSpeed(const std::vector<double>& s, const std::vector<double>& speed,
                              const std::string& speed_key = "speed");

class SpeedProfile {
 public:
  using Variant = std::variant<ConstantSpeed, CosineSpeed, SampledSpeed, AxisCosineSpeed>;
  /// Validates; throws ParameterError naming the field, the expected and the found value.
  template <typename T>
  SpeedProfile(T profile) : profile_(std::move(profile)) {  // NOLINT: implicit by design.
    Validate();
  }
  /// v at curve parameter `s` whose curve point is `point` (m). m/s, >= 0.
  double At(double s, const Vec3& point) const;
  /// Smallest and largest value the profile can take, m/s.
  double Minimum() const;
  double Maximum() const;
  const Variant& variant() const { return profile_; }

 private:
  void Validate();
  Variant profile_;
};

}  // namespace teleop::core
