#include <teleop/core/curve.hpp>

#include "curve_common.hpp"

#include <teleop/core/constants.hpp>
#include <teleop/core/small_rotation.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

namespace teleop::core {
using namespace curve_detail;

// ---------------------------------------------------------------------------------------------
// Helix

ProblemList Helix::Check(const Vec3& base, const Vec3& axis, double radius, double pitch,
                         double turns, const Vec3& reference) {
  ProblemList problems;
  RequireFinite(problems, "base", base);
  RequireDirection(problems, "axis", axis);
  RequirePositive(problems, "radius", radius);
  if (!std::isfinite(pitch)) {
    problems.Require(false, "pitch", "a finite value", pitch);
  } else {
    problems.Require(pitch != 0.0, "pitch",
                     "!= 0 (a helix of pitch 0 retraces one circle: use Circle)", pitch);
  }
  RequirePositive(problems, "turns", turns);
  RequireFinite(problems, "reference", reference);
  if (problems.empty()) {
    const double length = turns * std::hypot(kTwoPi * radius, pitch);
    problems.Require(std::isfinite(length), "turns",
                     "a helix of finite length (turns * sqrt((2 pi radius)^2 + pitch^2))", length);
  }
  return problems;
}

Helix::Helix(const Vec3& base, const Vec3& axis, double radius, double pitch, double turns,
             const Vec3& reference)
    : base_(base),
      axis_(Vec3::UnitZ()),
      u_(Vec3::UnitX()),
      v_(Vec3::UnitY()),
      radius_(radius),
      pitch_(pitch),
      turns_(turns),
      length_(0.0),
      rise_per_radian_(0.0),
      total_angle_(0.0) {
  Check(base, axis, radius, pitch, turns, reference).ThrowIfAny();
  length_ = turns * std::hypot(kTwoPi * radius, pitch);
  axis_ = axis.normalized();
  u_ = PerpendicularUnit(axis_, reference);
  v_ = axis_.cross(u_);
  rise_per_radian_ = pitch / kTwoPi;
  total_angle_ = kTwoPi * turns;
}

Vec3 Helix::Position(double s) const {
  const double clamped = ClampUnit(s);
  const double theta = total_angle_ * clamped;
  return base_ + radius_ * (std::cos(theta) * u_ + std::sin(theta) * v_) +
         (pitch_ * turns_ * clamped) * axis_;
}

Vec3 Helix::Tangent(double s) const {
  const double theta = total_angle_ * ClampUnit(s);
  const Vec3 derivative =
      radius_ * (-std::sin(theta) * u_ + std::cos(theta) * v_) + rise_per_radian_ * axis_;
  return derivative.normalized();
}

CurvePoint Helix::Closest(const Vec3& x) const {
  return ClosestInAngleRange(x, 0.0, total_angle_, kNoHint);
}

namespace {
// The helix's one root solver, used by the windowed fast path and by every window of the general
// search. With x in the helix frame (p_u, p_v along u, v; a along the axis; rho = |(p_u, p_v)|,
// azimuth phi) and c = pitch / (2 pi), half the derivative of the squared distance f(theta) from
// x to the helix point at angle theta is
//   h(theta)  = r (p_u sin theta - p_v cos theta) + c (c theta - a)
//             = r rho sin(theta - phi) + c (c theta - a),
//   h'(theta) = r (p_u cos theta + p_v sin theta) + c^2 = r rho cos(theta - phi) + c^2.
struct HelixAngle {
  double theta = 0.0;  // rad.
  double sine = 0.0;
  double cosine = 1.0;
  static HelixAngle At(double theta) { return {theta, std::sin(theta), std::cos(theta)}; }
};
struct HelixSlope {
  double r, c, p_u, p_v, axial, rho;  // m, m/rad, m, m, m, m.
  /// h at `angle` (m^2/rad), and h' in `derivative` (m^2/rad^2).
  double Value(const HelixAngle& angle, double& derivative) const {
    derivative = r * (p_u * angle.cosine + p_v * angle.sine) + c * c;
    return r * (p_u * angle.sine - p_v * angle.cosine) + c * (c * angle.theta - axial);
  }
};

/// Moves `angle` to `theta`: a small step rotates the sine and cosine (RotateBySmallAngle) instead
/// of calling sin and cos again (the windowed query's first Newton step is the proxy's motion since
/// the hint, ~7e-3 rad per 1 ms on the benchmark's helix).
[[gnu::always_inline]] inline void MoveTo(HelixAngle& angle, double theta) {
  const double step = theta - angle.theta;
  angle.theta = theta;
  if (std::abs(step) <= kMaxSmallRotation) {
    RotateBySmallAngle(step, angle.cosine, angle.sine);
  } else {
    angle.sine = std::sin(theta);
    angle.cosine = std::cos(theta);
  }
}

/// The minimum of f over [theta_min, theta_max] (rad) where h increases (f strictly convex there):
/// the root of h, or an end where h does not change sign. Safeguarded Newton from `angle` (inside
/// the range): h(theta) < 0 and > 0 bound a bracket, and a Newton step that leaves it bisects it.
/// `min_negative` / `max_positive`: h(theta_min) < 0 / h(theta_max) > 0 is known. An end not known
/// is evaluated only when Newton heads past it, and is the answer if h keeps its sign up to it.
/// Stop: Newton's error after a step from theta is -h''(xi) e^2 / (2 h'(theta)), e the error at
/// theta; with |e| <= 2 |step| and |h'''| <= r rho, once that bound (or the step) is below theta's
/// rounding the step is applied and the iteration ends (usually after two steps near the curve,
/// where h'' ~ 0). Returns false, `angle` unspecified, when h is not finite, when h'(start) <=
/// `required_slope` (the fast path's convexity test; -infinity: none), or when h' <= 0 with an end
/// not known (the caller's convexity proof failed to rounding). Inlined into both callers (the
/// windowed query's time is mostly this loop).
[[gnu::always_inline]] inline bool MinimiseOnIncreasingSlope(const HelixSlope& h, double theta_min,
                                                             double theta_max, bool min_negative,
                                                             bool max_positive,
                                                             double required_slope,
                                                             HelixAngle& angle) {
  double low = theta_min, high = theta_max;  // h(low) < 0 < h(high) once known.
  for (int iteration = 0; iteration < 100; ++iteration) {
    double derivative = 0.0;
    const double value = h.Value(angle, derivative);
    if (!std::isfinite(value)) return false;
    if (iteration == 0 && !(derivative > required_slope)) return false;
    if (value == 0.0) break;
    if (value < 0.0) {
      low = angle.theta;
      min_negative = true;
    } else {
      high = angle.theta;
      max_positive = true;
    }
    const double theta = angle.theta;
    const double tolerance = 4.0 * std::numeric_limits<double>::epsilon() * (1.0 + std::abs(theta));
    double next = 0.5 * (low + high);
    if (derivative > 0.0) {
      const double step = value / derivative;
      const double error = 2.0 * std::abs(step);
      const double curvature = std::abs(h.r * (h.p_v * angle.cosine - h.p_u * angle.sine)) +
                               h.r * h.rho * error;  // |h''|
      if (std::abs(step) <= tolerance ||
          error * error * curvature <= 2.0 * derivative * tolerance) {
        MoveTo(angle, std::min(std::max(theta - step, low), high));
        break;
      }
      next = theta - step;
    } else if (!(min_negative && max_positive)) {
      return false;
    }
    if (!(next > low && next < high)) {
      // Newton leaves the bracket. Towards an end not known: the minimum is that end if h does
      // not change sign before it.
      if (next <= low && !min_negative) {
        double d = 0.0;
        if (h.Value(HelixAngle::At(theta_min), d) >= 0.0) {
          MoveTo(angle, theta_min);
          break;
        }
        low = theta_min;
        min_negative = true;
      } else if (next >= high && !max_positive) {
        double d = 0.0;
        if (h.Value(HelixAngle::At(theta_max), d) <= 0.0) {
          MoveTo(angle, theta_max);
          break;
        }
        high = theta_max;
        max_positive = true;
      }
      next = 0.5 * (low + high);
    }
    MoveTo(angle, next);
    if (high - low <= tolerance) break;
  }
  return true;
}

// Fast path of Helix::ClosestInWindow (the engine's query after its first step): since
// |d/dtheta cos(theta - phi)| <= 1, h' > 0 on the whole range when h'(theta_0) - r rho w > 0, with
// theta_0 the start (the hint) and w its largest distance to an end of the range; f is then
// strictly convex on the range and MinimiseOnIncreasingSlope finds its minimum with one sin/cos
// pair and no atan2. Returns false (use the general search) when that test fails.
struct HelixFrame {
  const Vec3& base;
  const Vec3& axis;
  const Vec3& u;
  const Vec3& v;
  double radius, rise_per_radian;
};
bool ConvexHelixAngle(const HelixFrame& helix, const Vec3& x, double theta_min, double theta_max,
                      double theta_hint, HelixAngle& angle) {
  const Vec3 offset = x - helix.base;
  const double p_u = offset.dot(helix.u);
  const double p_v = offset.dot(helix.v);
  const double rho = std::sqrt(p_u * p_u + p_v * p_v);
  const HelixSlope h{helix.radius, helix.rise_per_radian, p_u, p_v, offset.dot(helix.axis), rho};
  angle = HelixAngle::At(std::min(std::max(theta_hint, theta_min), theta_max));
  const double reach = std::max(angle.theta - theta_min, theta_max - angle.theta);
  return MinimiseOnIncreasingSlope(h, theta_min, theta_max, false, false, h.r * h.rho * reach,
                                   angle);
}
}  // namespace

CurvePoint Helix::ClosestInWindow(const Vec3& x, double s_hint, double window_length) const {
  if (!(window_length > 0.0) || !std::isfinite(window_length) || !std::isfinite(s_hint)) {
    return Closest(x);
  }
  const double hint = ClampUnit(s_hint);
  const double half_width = window_length / length_;  // In units of s.
  const double s_min = ClampUnit(hint - half_width);
  const double s_max = ClampUnit(hint + half_width);
  HelixAngle angle;
  if (x.allFinite() &&
      ConvexHelixAngle({base_, axis_, u_, v_, radius_, rise_per_radian_}, x, s_min * total_angle_,
                       s_max * total_angle_, hint * total_angle_, angle)) {
    const double sine = angle.sine, cosine = angle.cosine;
    CurvePoint point;
    point.s = ClampUnit(angle.theta / total_angle_);
    // Position(s) and Tangent(s) from the sine and cosine of theta (= total_angle s up to
    // rounding, and within [theta_min, theta_max] inside [0, total_angle]).
    point.position =
        base_ + radius_ * (cosine * u_ + sine * v_) + (pitch_ * turns_ * point.s) * axis_;
    point.tangent = (radius_ * (-sine * u_ + cosine * v_) + rise_per_radian_ * axis_).normalized();
    point.distance = (point.position - x).norm();
    return point;
  }
  return ClosestInAngleRange(x, s_min * total_angle_, s_max * total_angle_, hint);
}

// The squared distance from x to the helix point at angle theta is, with x in the helix frame at
// distance rho from the axis, azimuth phi and axial coordinate a, and c = pitch / (2 pi):
//   f(theta) = (rho - r)^2 + 4 rho r sin^2((theta - phi) / 2) + (c theta - a)^2.
// It is multimodal (one local minimum per turn or so). Split the angle range into windows
// theta in [phi + 2 pi k - pi, phi + 2 pi k + pi]. In window k, h = f' / 2 = rho r sin(psi) +
// c (c theta - a) with psi = theta - phi - 2 pi k has h' = rho r cos(psi) + c^2 > 0 for
// |psi| < psi* = acos(-c^2 / (rho r)) (psi* = pi when c^2 >= rho r) and h' < 0 outside. So f has at
// most one local minimum inside the window (the root of h in |psi| < psi*, found by
// MinimiseOnIncreasingSlope, the fast path's solver) and the window's minimum is that root or one
// of the window's end points.
// Windows are visited outward from the one holding the axial projection of x, in order of the
// lower bound (rho - r)^2 + min (c theta - a)^2 + min 4 rho r sin^2(psi / 2), which does not
// decrease outward; the search stops when the bound exceeds the best distance found.
CurvePoint Helix::ClosestInAngleRange(const Vec3& x, double theta_min, double theta_max,
                                      double s_hint) const {
  const double hint_for_nan = std::isfinite(s_hint) ? ClampUnit(s_hint) : 0.0;
  if (!x.allFinite()) {
    CurvePoint point;
    point.s = hint_for_nan;
    point.position = Position(point.s);
    point.tangent = Tangent(point.s);
    point.distance = (point.position - x).norm();
    return point;
  }
  const Vec3 offset = x - base_;
  const double axial = offset.dot(axis_);  // a, m.
  const double along_u = offset.dot(u_);
  const double along_v = offset.dot(v_);
  const double rho = std::hypot(along_u, along_v);  // m.
  const double phi = (rho > 0.0) ? std::atan2(along_v, along_u) : 0.0;
  const double c = rise_per_radian_;
  const double rho_r = rho * radius_;
  const double radial_squared = (rho - radius_) * (rho - radius_);
  const double theta_axial = axial / c;  // Angle whose height equals the height of x.
  const double half_middle = (rho_r > c * c) ? std::acos(-c * c / rho_r) : kPi;  // psi*.

  auto distance_squared = [&](double theta) {
    const double half_sine = std::sin(0.5 * (theta - phi));
    const double rise = c * theta - axial;
    return radial_squared + 4.0 * rho_r * half_sine * half_sine + rise * rise;
  };
  const HelixSlope slope{radius_, c, along_u, along_v, axial, rho};

  const double k_first = std::ceil((theta_min - phi - kPi) / kTwoPi);
  const double k_last = std::floor((theta_max - phi + kPi) / kTwoPi);

  auto window_of = [&](double k, double& lower, double& upper) {
    const double centre = phi + kTwoPi * k;
    lower = std::max(theta_min, centre - kPi);
    upper = std::min(theta_max, centre + kPi);
    return centre;
  };
  auto window_lower_bound = [&](double k) {
    if (k < k_first || k > k_last) return kInfinity;
    double lower = 0.0;
    double upper = 0.0;
    const double centre = window_of(k, lower, upper);
    if (lower > upper) return kInfinity;
    // Heights c theta over the window span [min, max] (m); the gap to the height of x.
    const double rise_low = std::min(c * lower, c * upper);
    const double rise_high = std::max(c * lower, c * upper);
    const double axial_gap = std::max({rise_low - axial, axial - rise_high, 0.0});  // m.
    const double angle_gap = std::max({lower - centre, centre - upper, 0.0});       // rad.
    const double half_sine = std::sin(0.5 * std::min(angle_gap, kPi));
    return radial_squared + axial_gap * axial_gap + 4.0 * rho_r * half_sine * half_sine;
  };

  double best_d2 = kInfinity;
  double best_theta = theta_min;
  auto consider = [&](double theta) {
    const double d2 = distance_squared(theta);
    if (IsBetter(d2, theta / total_angle_, best_d2, best_theta / total_angle_, s_hint, false)) {
      best_d2 = d2;
      best_theta = theta;
    }
  };
  auto search_window = [&](double k) {
    double lower = 0.0;
    double upper = 0.0;
    const double centre = window_of(k, lower, upper);
    if (lower > upper) return;
    consider(lower);
    consider(upper);
    const double bracket_low = std::max(lower, centre - half_middle);
    const double bracket_high = std::min(upper, centre + half_middle);
    if (!(bracket_low < bracket_high)) return;
    // h' > 0 on the bracket (|psi| < psi*): one root if h changes sign there, else none (the
    // window's minimum is then one of its ends).
    double derivative = 0.0;
    if (!(slope.Value(HelixAngle::At(bracket_low), derivative) < 0.0 &&
          slope.Value(HelixAngle::At(bracket_high), derivative) > 0.0)) {
      return;
    }
    HelixAngle angle = HelixAngle::At(std::min(std::max(centre, bracket_low), bracket_high));
    if (MinimiseOnIncreasingSlope(slope, bracket_low, bracket_high, true, true, -kInfinity,
                                  angle)) {
      consider(angle.theta);
    }
  };

  // Start in the window holding the axial projection of x (clamped to the range).
  const double theta_start = std::isfinite(theta_axial)
                                 ? std::min(std::max(theta_axial, theta_min), theta_max)
                                 : (axial * c > 0.0 ? theta_max : theta_min);
  double k_start = std::round((theta_start - phi) / kTwoPi);
  k_start = std::min(std::max(k_start, k_first), k_last);
  search_window(k_start);
  double k_left = k_start - 1.0;
  double k_right = k_start + 1.0;
  for (;;) {
    const double bound_left = window_lower_bound(k_left);
    const double bound_right = window_lower_bound(k_right);
    // A bound that is infinite (outside the range) or NaN ends that side.
    const bool left_done = !(bound_left < kInfinity) || CannotBeat(bound_left, best_d2);
    const bool right_done = !(bound_right < kInfinity) || CannotBeat(bound_right, best_d2);
    if (left_done && right_done) break;
    if (!left_done && (right_done || bound_left <= bound_right)) {
      search_window(k_left);
      k_left -= 1.0;
    } else {
      search_window(k_right);
      k_right += 1.0;
    }
  }

  CurvePoint point;
  point.s = ClampUnit(best_theta / total_angle_);
  point.position = Position(point.s);
  point.tangent = Tangent(point.s);
  point.distance = (point.position - x).norm();
  return point;
}

}  // namespace teleop::core
