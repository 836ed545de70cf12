#pragma once
// Error metrics of section VI (eq. 23-25), with the integrands' norms explicit
// (docs/results-experiments.md, "Metrics").

#include <teleop/core/guidance_field.hpp>

#include <functional>
#include <vector>

namespace teleop::sim {

/// One sample of the tool's motion.
struct MotionSample {
  double time = 0.0;                         ///< s.
  core::Vec3 position = core::Vec3::Zero();  ///< x_m, m.
  core::Vec3 velocity = core::Vec3::Zero();  ///< xdot_m, m/s.
};

/// Eq. 23, Err = integral over [x0, xf] of |v_d(x) - v_u(x)| dx, in m^2/s.
/// `x` (m) and `speed` (m/s) are the user's position along the axis and speed, sample by
/// sample; v_u(x) is linear between samples and each step of the path contributes
/// |v_d - v_u| |dx| (Simpson's rule per step; a stretch traversed twice counts twice). The part of
/// [x0, xf] beyond the farthest point reached counts with v_u = 0 (a trial that stops short is
/// not rewarded). Throws std::invalid_argument when sizes differ or x0 >= xf.
double SpeedMatchingError(const std::vector<double>& x, const std::vector<double>& speed,
                          const std::function<double(double)>& desired_speed, double x0, double xf);

struct TrajectoryErrors {
  /// Eq. 24: Err_p = (1/l) integral_0^l |R(c(R, x_m(t))) - x_m(t)|_2 dt, m: the time-mean
  /// Euclidean distance to the matched reference point.
  double position = 0.0;
  /// Eq. 25: Err_s = integral_0^l | v(c(R, x_m(t))) - |xdot_m(t)|_2 | dt, m: the absolute
  /// difference of the reference speed and the user's speed, integrated over the user's time.
  double speed = 0.0;
  double duration = 0.0;  ///< l, s.
  /// Matched s of the last sample; `finished` when it is within 1e-3 of the end of an open R.
  double final_s = 0.0;
  bool finished = true;
  /// Eq. 24-25 with the unfinished rest counted as eq. 23 counts it (v_u = 0 there): the user
  /// stands still at its last position while the reference runs on from final_s to the end at
  /// its speed v(s) (floored at 1 mm/s), for T_rest = integral L ds / v(s). Then
  /// Err_p' = (l Err_p + integral |R(s) - x_last| dt) / (l + T_rest) and Err_s' = Err_s +
  /// L (1 - final_s) (the integral of |v - 0| dt over the rest is its length). Equal to
  /// position / speed for a finished trial or a closed R.
  double position_completed = 0.0;  ///< m.
  double speed_completed = 0.0;     ///< m.
};

/// Eq. 24-25 along `motion` (at least two samples, increasing time), matching c(R, x) with the
/// sliding window (GuidanceField::EvaluateNear) from a global match of the first sample, as the
/// fixtures do; trapezoidal rule in time. Throws std::invalid_argument on fewer than 2 samples.
TrajectoryErrors TrajectoryMatchingErrors(const core::GuidanceField& reference,
                                          const std::vector<MotionSample>& motion);

/// Mean and sample standard deviation (n - 1; 0 for one value).
struct MeanStd {
  double mean = 0.0, std = 0.0;
};
MeanStd Summarise(const std::vector<double>& values);

}  // namespace teleop::sim
