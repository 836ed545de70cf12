#include <teleop/core/curve.hpp>

#include <teleop/core/constants.hpp>
#include <teleop/core/small_rotation.hpp>
#include <teleop/core/sorted_search.hpp>

#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <string>
#include <type_traits>
#include <utility>

namespace teleop::core {
namespace {

using teleop::core::kPi;
using teleop::core::kTwoPi;
constexpr double kInfinity = std::numeric_limits<double>::infinity();
constexpr double kNoHint = std::numeric_limits<double>::quiet_NaN();

// Two squared distances closer than kTieRelative * d^2 + kTieAbsoluteSquared are a tie: the
// candidate nearest the hint wins (continuity, section VI.C). (1e-10 m)^2 absolute.
constexpr double kTieRelative = 1e-12;
constexpr double kTieAbsoluteSquared = 1e-20;  // m^2

// A reference direction whose component normal to the axis is below this fraction of its norm is
// treated as parallel to the axis.
constexpr double kParallelTolerance = 1e-9;

// Segments per leaf of the polyline's bounding-volume hierarchy.
constexpr std::uint32_t kLeafSegments = 8;
// Halving from at most kMaxSamples segments gives a depth <= 30; a depth-first traversal that
// pushes both children holds at most depth + 1 entries.
constexpr std::size_t kMaxSamples = std::size_t{1} << 30;
constexpr std::size_t kTraversalStackSize = 64;

/// s clamped to [0, 1]; NaN gives 0.
double ClampUnit(double s) { return s > 0.0 ? (s < 1.0 ? s : 1.0) : 0.0; }

/// s wrapped to [0, 1); non-finite gives 0.
double WrapUnit(double s) {
  if (!std::isfinite(s)) return 0.0;
  const double wrapped = s - std::floor(s);
  return wrapped < 1.0 ? wrapped : 0.0;
}

double UnitParameter(double s, bool closed) { return closed ? WrapUnit(s) : ClampUnit(s); }

/// |a - b| in parameter units, the short way across the seam of a closed curve. NaN if either is.
double ParameterGap(double a, double b, bool closed) {
  const double gap = std::abs(a - b);
  return (closed && gap > 0.5) ? 1.0 - gap : gap;
}

double TieMargin(double best_distance_squared) {
  return kTieRelative * best_distance_squared + kTieAbsoluteSquared;
}

/// True when a candidate (squared distance d2 in m^2, parameter s) beats the best so far: clearly
/// closer, or tied and nearer the hint. A NaN hint keeps the first of tied candidates.
bool IsBetter(double d2, double s, double best_d2, double best_s, double s_hint, bool closed) {
  if (best_d2 == kInfinity) return d2 < kInfinity;
  const double margin = TieMargin(best_d2);
  if (!(d2 <= best_d2 + margin)) return false;  // Also rejects NaN.
  if (d2 < best_d2 - margin) return true;
  return ParameterGap(s, s_hint, closed) < ParameterGap(best_s, s_hint, closed);
}

/// True when nothing at squared distance >= lower_bound (m^2) can beat best_d2.
bool CannotBeat(double lower_bound, double best_d2) {
  return best_d2 < kInfinity && lower_bound > best_d2 + TieMargin(best_d2);
}

/// Squared distance (m^2) from x to an axis-aligned box; 0 inside.
double BoxDistanceSquared(const Eigen::Vector3d& lower, const Eigen::Vector3d& upper,
                          const Vec3& x) {
  const Vec3 outside = (lower - x).cwiseMax(x - upper).cwiseMax(0.0);
  return outside.squaredNorm();
}

/// Unit vector normal to `unit_axis`: `reference` projected on the plane normal to the axis, or
/// any perpendicular when that projection vanishes.
Vec3 PerpendicularUnit(const Vec3& unit_axis, const Vec3& reference) {
  const Vec3 projected = reference - unit_axis * unit_axis.dot(reference);
  const double projected_norm = projected.norm();
  if (projected_norm > 0.0 && projected_norm > kParallelTolerance * reference.norm()) {
    return projected / projected_norm;
  }
  Eigen::Index least_aligned = 0;
  unit_axis.cwiseAbs().minCoeff(&least_aligned);
  const Vec3 other = unit_axis.cross(Vec3::Unit(least_aligned));
  return other.normalized();
}

void RequireFinite(ProblemList& problems, const std::string& key, const Vec3& v) {
  problems.Require(v.allFinite(), key, "finite coordinates", FormatVector(v));
}

void RequireDirection(ProblemList& problems, const std::string& key, const Vec3& v) {
  problems.Require(v.allFinite() && v.norm() > 0.0 && std::isfinite(v.norm()), key,
                   "a finite non-zero direction vector", FormatVector(v));
}

/// Requires a finite value > 0 (two messages so each says exactly what is wrong).
void RequirePositive(ProblemList& problems, const std::string& key, double value) {
  if (!std::isfinite(value)) {
    problems.Require(false, key, "a finite value", value);
  } else {
    problems.Require(value > 0.0, key, "> 0", value);
  }
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// LineSegment

LineSegment::LineSegment(const Vec3& start, const Vec3& end)
    : start_(start), end_(end), unit_(Vec3::UnitX()), length_(0.0) {
  ProblemList problems;
  RequireFinite(problems, "start", start);
  RequireFinite(problems, "end", end);
  if (problems.empty()) {
    length_ = (end - start).norm();
    problems.Require(length_ > 0.0, "end", "a point different from start (dT/ds != 0, eq. 1)",
                     FormatVector(end));
    problems.Require(std::isfinite(length_), "end", "a finite distance from start in metres",
                     length_);
  }
  problems.ThrowIfAny();
  unit_ = (end - start) / length_;
}

Vec3 LineSegment::Position(double s) const { return start_ + (ClampUnit(s) * length_) * unit_; }

Vec3 LineSegment::Tangent(double /*s*/) const { return unit_; }

CurvePoint LineSegment::Closest(const Vec3& x) const {
  CurvePoint point;
  const double along = (x - start_).dot(unit_);  // m; NaN for a non-finite x.
  point.s = ClampUnit(along / length_);
  point.position = Position(point.s);
  point.tangent = unit_;
  point.distance = (point.position - x).norm();
  return point;
}

// ---------------------------------------------------------------------------------------------
// Circle

Circle::Circle(const Vec3& centre, const Vec3& normal, double radius, const Vec3& reference)
    : centre_(centre),
      normal_(Vec3::UnitZ()),
      u_(Vec3::UnitX()),
      v_(Vec3::UnitY()),
      radius_(radius) {
  ProblemList problems;
  RequireFinite(problems, "centre", centre);
  RequireDirection(problems, "normal", normal);
  RequirePositive(problems, "radius", radius);
  RequireFinite(problems, "reference", reference);
  problems.ThrowIfAny();
  normal_ = normal.normalized();
  u_ = PerpendicularUnit(normal_, reference);
  v_ = normal_.cross(u_);
}

Vec3 Circle::Position(double s) const {
  const double theta = kTwoPi * WrapUnit(s);
  return centre_ + radius_ * (std::cos(theta) * u_ + std::sin(theta) * v_);
}

Vec3 Circle::Tangent(double s) const {
  const double theta = kTwoPi * WrapUnit(s);
  return -std::sin(theta) * u_ + std::cos(theta) * v_;
}

double Circle::Length() const { return kTwoPi * radius_; }

CurvePoint Circle::Closest(const Vec3& x) const {
  const Vec3 offset = x - centre_;
  const double along_u = offset.dot(u_);
  const double along_v = offset.dot(v_);
  CurvePoint point;
  // m from the axis; sqrt instead of hypot (3x faster), hypot only where squares over/underflow.
  double in_plane = std::sqrt(along_u * along_u + along_v * along_v);
  if (!(in_plane > 1e-150 && in_plane < 1e150)) in_plane = std::hypot(along_u, along_v);
  // On the axis every point of the circle is equally close: keep s = 0.
  if (in_plane > 0.0 && std::isfinite(in_plane)) {
    point.s = WrapUnit(std::atan2(along_v, along_u) / kTwoPi);
    const double cosine = along_u / in_plane;
    const double sine = along_v / in_plane;
    point.position = centre_ + radius_ * (cosine * u_ + sine * v_);
    point.tangent = -sine * u_ + cosine * v_;
  } else {
    point.s = 0.0;
    point.position = Position(0.0);
    point.tangent = Tangent(0.0);
  }
  point.distance = (point.position - x).norm();
  return point;
}

// ---------------------------------------------------------------------------------------------
// Helix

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
    length_ = turns * std::hypot(kTwoPi * radius, pitch);
    problems.Require(std::isfinite(length_), "turns",
                     "a helix of finite length (turns * sqrt((2 pi radius)^2 + pitch^2))", length_);
  }
  problems.ThrowIfAny();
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
    point.position = base_ + radius_ * (cosine * u_ + sine * v_) + (pitch_ * turns_ * point.s) * axis_;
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

// ---------------------------------------------------------------------------------------------
// Polyline

struct Polyline::Candidate {
  double distance_squared = kInfinity;  // m^2.
  double s = 0.0;
  std::size_t segment = 0;
  double fraction = 0.0;  // Position along the segment, in [0, 1].
};

Polyline::Polyline(std::vector<Vec3> samples, bool closed)
    : points_(std::move(samples)), closed_(closed), length_(0.0) {
  ProblemList problems;
  bool all_finite = true;
  for (std::size_t i = 0; i < points_.size(); ++i) {
    const std::string key = "samples[" + std::to_string(i) + "]";
    RequireFinite(problems, key, points_[i]);
    all_finite = all_finite && points_[i].allFinite();
    if (i > 0 && points_[i].allFinite() && points_[i - 1].allFinite()) {
      problems.Require(
          (points_[i] - points_[i - 1]).norm() > 0.0, key,
          "a point different from samples[" + std::to_string(i - 1) + "] (dT/ds != 0, eq. 1)",
          FormatVector(points_[i]));
    }
  }
  problems.Require(points_.size() <= kMaxSamples, "samples",
                   "at most " + std::to_string(kMaxSamples) + " points",
                   static_cast<double>(points_.size()));
  if (!closed_) {
    problems.Require(points_.size() >= 2, "samples", "at least 2 distinct points",
                     static_cast<double>(points_.size()));
  } else {
    // A closed polyline may repeat its first sample at the end: that duplicate is dropped.
    const std::size_t given = points_.size();
    if (given >= 2 && all_finite && points_.back() == points_.front()) points_.pop_back();
    problems.Require(points_.size() >= 3, "samples",
                     "at least 3 distinct points for a closed polyline (a last sample equal to "
                     "the first is dropped)",
                     static_cast<double>(points_.size()));
    if (points_.size() >= 3 && all_finite) {
      problems.Require((points_.front() - points_.back()).norm() > 0.0, "samples[0]",
                       "a point different from samples[" + std::to_string(points_.size() - 1) +
                           "] (closing segment, dT/ds != 0, eq. 1)",
                       FormatVector(points_.front()));
    }
  }
  problems.ThrowIfAny();

  const std::size_t segment_count = closed_ ? points_.size() : points_.size() - 1;
  segment_length_.resize(segment_count);
  segment_start_s_.resize(segment_count);
  segment_direction_.resize(segment_count);
  double arc = 0.0;
  for (std::size_t i = 0; i < segment_count; ++i) {
    segment_start_s_[i] = arc;  // Arc length for now, normalised below.
    segment_length_[i] = (SegmentEnd(i) - points_[i]).norm();
    segment_direction_[i] = (SegmentEnd(i) - points_[i]) / segment_length_[i];
    arc += segment_length_[i];
  }
  length_ = arc;
  problems.Require(std::isfinite(length_), "samples", "a finite total length in metres", length_);
  problems.ThrowIfAny();
  for (double& start : segment_start_s_) start /= length_;

  nodes_.reserve(2 * (segment_count / kLeafSegments + 1));
  leaf_nodes_.reserve(segment_count / kLeafSegments + 1);
  Build(0, static_cast<std::uint32_t>(segment_count));
}

std::int32_t Polyline::Build(std::uint32_t first, std::uint32_t count) {
  const auto index = static_cast<std::int32_t>(nodes_.size());
  Node placeholder;
  placeholder.lower = Vec3::Zero();
  placeholder.upper = Vec3::Zero();
  placeholder.first_segment = first;
  placeholder.segment_count = count;
  nodes_.push_back(placeholder);
  if (count <= kLeafSegments) {
    Vec3 lower = points_[first];
    Vec3 upper = points_[first];
    for (std::uint32_t segment = first; segment < first + count; ++segment) {
      lower = lower.cwiseMin(SegmentEnd(segment));
      upper = upper.cwiseMax(SegmentEnd(segment));
    }
    Node& node = nodes_[static_cast<std::size_t>(index)];
    node.lower = lower;
    node.upper = upper;
    node.first_segment = first;
    node.segment_count = count;
    leaf_nodes_.push_back(index);  // Leaves are built in segment order.
    return index;
  }
  // Split at a multiple of kLeafSegments: every leaf but the last holds exactly kLeafSegments
  // segments, so segment i lies in leaf i / kLeafSegments.
  const std::uint32_t leaf_count = (count + kLeafSegments - 1) / kLeafSegments;
  const std::uint32_t left_count = leaf_count / 2 * kLeafSegments;
  const std::int32_t left = Build(first, left_count);
  const std::int32_t right = Build(first + left_count, count - left_count);
  Node& node = nodes_[static_cast<std::size_t>(index)];
  const Node& left_node = nodes_[static_cast<std::size_t>(left)];
  const Node& right_node = nodes_[static_cast<std::size_t>(right)];
  node.lower = left_node.lower.cwiseMin(right_node.lower);
  node.upper = left_node.upper.cwiseMax(right_node.upper);
  node.first_segment = first;
  node.segment_count = count;
  node.left = left;
  node.right = right;
  return index;
}

const Vec3& Polyline::SegmentEnd(std::size_t segment) const {
  return segment + 1 < points_.size() ? points_[segment + 1] : points_[0];
}

std::size_t Polyline::SegmentAt(double s) const {
  // O(1) for evenly spaced samples instead of a binary search over every segment.
  const std::size_t index =
      UpperBoundInterpolated(segment_start_s_.data(), segment_start_s_.size(), s);
  return index == 0 ? 0 : index - 1;
}

double Polyline::SampleParameter(std::size_t i) const {
  return i < segment_start_s_.size() ? segment_start_s_[i] : 1.0;
}

Vec3 Polyline::Position(double s) const {
  const double unit = UnitParameter(s, closed_);
  const std::size_t segment = SegmentAt(unit);
  const double fraction =
      ClampUnit((unit - segment_start_s_[segment]) * length_ / segment_length_[segment]);
  const Vec3& start = points_[segment];
  return start + fraction * (SegmentEnd(segment) - start);
}

Vec3 Polyline::Tangent(double s) const {
  return segment_direction_[SegmentAt(UnitParameter(s, closed_))];
}

inline void Polyline::Consider(std::size_t segment, const Vec3& x, double s_hint,
                               Candidate& best) const {
  const Vec3& direction = segment_direction_[segment];
  const Vec3 offset = x - points_[segment];
  const double length = segment_length_[segment];
  const double along = std::min(std::max(offset.dot(direction), 0.0), length);  // m.
  const Vec3 gap = offset - along * direction;
  const double d2 = gap.squaredNorm();
  if (best.distance_squared < kInfinity &&
      d2 > best.distance_squared + TieMargin(best.distance_squared)) {
    return;  // Fast exit: clearly farther (most segments; kept small so that it inlines).
  }
  Accept(segment, d2, along, s_hint, best);
}

[[gnu::noinline]] void Polyline::Accept(std::size_t segment, double d2, double along,
                                        double s_hint, Candidate& best) const {
  const double length = segment_length_[segment];
  const double fraction = along / length;
  double s = segment_start_s_[segment] + along / length_;
  if (s >= 1.0) s = closed_ ? 0.0 : 1.0;
  if (IsBetter(d2, s, best.distance_squared, best.s, s_hint, closed_)) {
    best.distance_squared = d2;
    best.s = s;
    best.segment = segment;
    best.fraction = fraction;
  }
}

CurvePoint Polyline::ToCurvePoint(const Candidate& best, const Vec3& x) const {
  CurvePoint point;
  const std::size_t segment = best.segment;
  const Vec3& start = points_[segment];
  const Vec3 chord = SegmentEnd(segment) - start;
  point.s = best.s;
  point.position = start + best.fraction * chord;
  // The tangent of the segment that Tangent(s) reports: at the end vertex of a segment, s may
  // belong to the next one.
  const std::size_t segment_count = segment_start_s_.size();
  std::size_t tangent_segment = segment;
  if (segment + 1 < segment_count && point.s >= segment_start_s_[segment + 1]) {
    tangent_segment = segment + 1;
  } else if (closed_ && segment + 1 == segment_count && point.s == 0.0) {
    tangent_segment = 0;  // The end of the closing segment is s = 0.
  }
  point.tangent = segment_direction_[tangent_segment];
  point.distance = (point.position - x).norm();
  return point;
}

CurvePoint Polyline::SegmentClosest(std::size_t segment, const Vec3& x) const {
  Candidate candidate;
  Consider(segment, x, kNoHint, candidate);
  candidate.segment = segment;
  return ToCurvePoint(candidate, x);
}

CurvePoint Polyline::ClosestBruteForce(const Vec3& x) const {
  Candidate best;
  for (std::size_t segment = 0; segment < segment_start_s_.size(); ++segment) {
    Consider(segment, x, kNoHint, best);
  }
  return ToCurvePoint(best, x);
}

CurvePoint Polyline::Closest(const Vec3& x) const { return ClosestGlobal(x, kNoHint); }

CurvePoint Polyline::ClosestGlobal(const Vec3& x, double s_hint) const {
  Candidate best;
  if (!x.allFinite()) {
    best.s = std::isfinite(s_hint) ? UnitParameter(s_hint, closed_) : 0.0;
    best.segment = SegmentAt(best.s);
    best.fraction = ClampUnit((best.s - segment_start_s_[best.segment]) * length_ /
                              segment_length_[best.segment]);
    return ToCurvePoint(best, x);
  }
  struct Pending {
    std::int32_t node;
    double box_distance_squared;  // m^2.
  };
  std::array<Pending, kTraversalStackSize> stack;
  std::size_t top = 0;
  stack[top++] = Pending{0, BoxDistanceSquared(nodes_[0].lower, nodes_[0].upper, x)};
  while (top > 0) {
    const Pending pending = stack[--top];
    if (CannotBeat(pending.box_distance_squared, best.distance_squared)) continue;
    const Node& node = nodes_[static_cast<std::size_t>(pending.node)];
    if (node.left < 0) {
      for (std::uint32_t segment = node.first_segment;
           segment < node.first_segment + node.segment_count; ++segment) {
        Consider(segment, x, s_hint, best);
      }
      continue;
    }
    const Node& left = nodes_[static_cast<std::size_t>(node.left)];
    const Node& right = nodes_[static_cast<std::size_t>(node.right)];
    const Pending left_pending{node.left, BoxDistanceSquared(left.lower, left.upper, x)};
    const Pending right_pending{node.right, BoxDistanceSquared(right.lower, right.upper, x)};
    const bool left_first = left_pending.box_distance_squared <= right_pending.box_distance_squared;
    const Pending& near = left_first ? left_pending : right_pending;
    const Pending& far = left_first ? right_pending : left_pending;
    // Far child below the near one, so the near one is searched first. The depth bound keeps
    // top + 2 <= kTraversalStackSize.
    if (!CannotBeat(far.box_distance_squared, best.distance_squared)) stack[top++] = far;
    if (!CannotBeat(near.box_distance_squared, best.distance_squared)) stack[top++] = near;
  }
  return ToCurvePoint(best, x);
}

bool Polyline::InWindow(std::size_t segment, double low_arc, double high_arc) const {
  const double start = segment_start_s_[segment] * length_;
  const double end =
      (segment + 1 < segment_start_s_.size() ? segment_start_s_[segment + 1] : 1.0) * length_;
  if (start <= high_arc && end >= low_arc) return true;
  // Closed: the window may reach across the seam (one lap either way suffices as 2 w < L).
  return closed_ && ((start + length_ <= high_arc && end + length_ >= low_arc) ||
                     (start - length_ <= high_arc && end - length_ >= low_arc));
}

// Walks outward from the segment holding the hint, one leaf of the hierarchy (kLeafSegments
// consecutive segments) at a time, forward while the leaf starts before hint + w and backward
// while it ends after hint - w (across the seam of closed polylines). A leaf whose box is farther
// than the best candidate is skipped whole. The cost depends on the window and the sample
// spacing, not on the number of samples.
CurvePoint Polyline::ClosestInWindow(const Vec3& x, double s_hint, double window_length) const {
  if (!(window_length > 0.0) || !std::isfinite(window_length) || !std::isfinite(s_hint) ||
      !x.allFinite()) {
    return ClosestGlobal(x, std::isfinite(s_hint) ? UnitParameter(s_hint, closed_) : kNoHint);
  }
  const double hint = UnitParameter(s_hint, closed_);
  const double hint_arc = hint * length_;  // m.
  const double low_arc = hint_arc - window_length;
  const double high_arc = hint_arc + window_length;
  const bool covers_everything =
      closed_ ? 2.0 * window_length >= length_ : (low_arc <= 0.0 && high_arc >= length_);
  if (covers_everything) return ClosestGlobal(x, hint);

  const std::size_t segment_count = segment_start_s_.size();
  const std::size_t leaf_count = leaf_nodes_.size();
  Candidate best;
  auto search_leaf = [&](std::size_t leaf) {
    const Node& node = nodes_[static_cast<std::size_t>(leaf_nodes_[leaf])];
    if (CannotBeat(BoxDistanceSquared(node.lower, node.upper, x), best.distance_squared)) return;
    const std::uint32_t end = node.first_segment + node.segment_count;
    const double leaf_start = segment_start_s_[node.first_segment] * length_;
    const double leaf_end = (end < segment_count ? segment_start_s_[end] : 1.0) * length_;
    if (leaf_start >= low_arc && leaf_end <= high_arc) {
      // The whole leaf lies in the window: every segment passes InWindow.
      for (std::uint32_t segment = node.first_segment; segment < end; ++segment) {
        Consider(segment, x, hint, best);
      }
      return;
    }
    for (std::uint32_t segment = node.first_segment; segment < end; ++segment) {
      if (InWindow(segment, low_arc, high_arc)) Consider(segment, x, hint, best);
    }
  };
  const std::size_t first_leaf = SegmentAt(hint) / kLeafSegments;
  search_leaf(first_leaf);
  std::size_t visited = 1;
  // Forward: leaves whose first segment starts at or before hint + w.
  std::size_t leaf = first_leaf;
  double wrap = 0.0;  // m added to stored arc lengths after crossing the seam.
  while (visited < leaf_count) {
    std::size_t next = leaf + 1;
    if (next == leaf_count) {
      if (!closed_) break;
      next = 0;
      wrap += length_;
    }
    const std::size_t next_first_segment = next * kLeafSegments;
    if (segment_start_s_[next_first_segment] * length_ + wrap > high_arc) break;
    search_leaf(next);
    ++visited;
    leaf = next;
  }
  // Backward: leaves whose last segment ends at or after hint - w.
  leaf = first_leaf;
  wrap = 0.0;
  while (visited < leaf_count) {
    std::size_t previous = 0;
    if (leaf == 0) {
      if (!closed_) break;
      previous = leaf_count - 1;
      wrap -= length_;
    } else {
      previous = leaf - 1;
    }
    const std::size_t end_segment = std::min((previous + 1) * kLeafSegments, segment_count);
    const double end_arc =
        (end_segment < segment_count ? segment_start_s_[end_segment] : 1.0) * length_ + wrap;
    if (end_arc < low_arc) break;
    search_leaf(previous);
    ++visited;
    leaf = previous;
  }
  return ToCurvePoint(best, x);
}

// ---------------------------------------------------------------------------------------------
// Curve

Vec3 Curve::Position(double s) const {
  return std::visit([s](const auto& curve) -> Vec3 { return curve.Position(s); }, curve_);
}

Vec3 Curve::Tangent(double s) const {
  return std::visit([s](const auto& curve) -> Vec3 { return curve.Tangent(s); }, curve_);
}

double Curve::Length() const {
  return std::visit([](const auto& curve) { return curve.Length(); }, curve_);
}

bool Curve::IsClosed() const {
  return std::visit([](const auto& curve) { return curve.IsClosed(); }, curve_);
}

CurvePoint Curve::Closest(const Vec3& x) const {
  return std::visit([&x](const auto& curve) { return curve.Closest(x); }, curve_);
}

CurvePoint Curve::ClosestInWindow(const Vec3& x, double s_hint, double window_length) const {
  return std::visit(
      [&](const auto& curve) -> CurvePoint {
        using Kind = std::decay_t<decltype(curve)>;
        if constexpr (std::is_same_v<Kind, Helix> || std::is_same_v<Kind, Polyline>) {
          return curve.ClosestInWindow(x, s_hint, window_length);
        } else {
          return curve.Closest(x);
        }
      },
      curve_);
}

}  // namespace teleop::core
