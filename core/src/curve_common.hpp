#pragma once
// Helpers shared by the curve families (curve.cpp: segment, circle, dispatch; curve_helix.cpp;
// curve_polyline.cpp). Private to core/src.

#include <teleop/core/curve.hpp>

#include <Eigen/Geometry>  // cross

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>

namespace teleop::core::curve_detail {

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
inline double ClampUnit(double s) { return s > 0.0 ? (s < 1.0 ? s : 1.0) : 0.0; }

/// s wrapped to [0, 1); non-finite gives 0.
inline double WrapUnit(double s) {
  if (!std::isfinite(s)) return 0.0;
  const double wrapped = s - std::floor(s);
  return wrapped < 1.0 ? wrapped : 0.0;
}

inline double UnitParameter(double s, bool closed) { return closed ? WrapUnit(s) : ClampUnit(s); }

/// |a - b| in parameter units, the short way across the seam of a closed curve. NaN if either is.
inline double ParameterGap(double a, double b, bool closed) {
  const double gap = std::abs(a - b);
  return (closed && gap > 0.5) ? 1.0 - gap : gap;
}

inline double TieMargin(double best_distance_squared) {
  return kTieRelative * best_distance_squared + kTieAbsoluteSquared;
}

/// True when a candidate (squared distance d2 in m^2, parameter s) beats the best so far: clearly
/// closer, or tied and nearer the hint. A NaN hint keeps the first of tied candidates.
inline bool IsBetter(double d2, double s, double best_d2, double best_s, double s_hint,
                     bool closed) {
  if (best_d2 == kInfinity) return d2 < kInfinity;
  const double margin = TieMargin(best_d2);
  if (!(d2 <= best_d2 + margin)) return false;  // Also rejects NaN.
  if (d2 < best_d2 - margin) return true;
  return ParameterGap(s, s_hint, closed) < ParameterGap(best_s, s_hint, closed);
}

/// True when nothing at squared distance >= lower_bound (m^2) can beat best_d2.
inline bool CannotBeat(double lower_bound, double best_d2) {
  return best_d2 < kInfinity && lower_bound > best_d2 + TieMargin(best_d2);
}

/// Squared distance (m^2) from x to an axis-aligned box; 0 inside.
inline double BoxDistanceSquared(const Eigen::Vector3d& lower, const Eigen::Vector3d& upper,
                                 const Vec3& x) {
  const Vec3 outside = (lower - x).cwiseMax(x - upper).cwiseMax(0.0);
  return outside.squaredNorm();
}

/// Unit vector normal to `unit_axis`: `reference` projected on the plane normal to the axis, or
/// any perpendicular when that projection vanishes.
inline Vec3 PerpendicularUnit(const Vec3& unit_axis, const Vec3& reference) {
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

inline void RequireFinite(ProblemList& problems, const std::string& key, const Vec3& v) {
  problems.Require(v.allFinite(), key, "finite coordinates", FormatVector(v));
}

inline void RequireDirection(ProblemList& problems, const std::string& key, const Vec3& v) {
  problems.Require(v.allFinite() && v.norm() > 0.0 && std::isfinite(v.norm()), key,
                   "a finite non-zero direction vector", FormatVector(v));
}

/// Requires a finite value > 0 (two messages so each says exactly what is wrong).
inline void RequirePositive(ProblemList& problems, const std::string& key, double value) {
  if (!std::isfinite(value)) {
    problems.Require(false, key, "a finite value", value);
  } else {
    problems.Require(value > 0.0, key, "> 0", value);
  }
}

}  // namespace teleop::core::curve_detail
