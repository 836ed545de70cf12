#include <teleop/core/curve.hpp>

#include "curve_common.hpp"

#include <teleop/core/constants.hpp>

#include <cmath>
#include <string>
#include <type_traits>
#include <utility>

// One file per curve family (each under ~500 lines): this one holds the segment, the circle and
// the dispatch of Curve; curve_helix.cpp the helix, curve_polyline.cpp the polyline.

namespace teleop::core {
using namespace curve_detail;

// ---------------------------------------------------------------------------------------------
// LineSegment

ProblemList LineSegment::Check(const Vec3& start, const Vec3& end) {
  ProblemList problems;
  RequireFinite(problems, "start", start);
  RequireFinite(problems, "end", end);
  if (problems.empty()) {
    const double length = (end - start).norm();
    problems.Require(length > 0.0, "end", "a point different from start (dT/ds != 0, eq. 1)",
                     FormatVector(end));
    problems.Require(std::isfinite(length), "end", "a finite distance from start in metres",
                     length);
  }
  return problems;
}

LineSegment::LineSegment(const Vec3& start, const Vec3& end)
    : start_(start), end_(end), unit_(Vec3::UnitX()), length_(0.0) {
  Check(start, end).ThrowIfAny();
  length_ = (end - start).norm();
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

ProblemList Circle::Check(const Vec3& centre, const Vec3& normal, double radius,
                          const Vec3& reference) {
  ProblemList problems;
  RequireFinite(problems, "centre", centre);
  RequireDirection(problems, "normal", normal);
  RequirePositive(problems, "radius", radius);
  RequireFinite(problems, "reference", reference);
  return problems;
}

Circle::Circle(const Vec3& centre, const Vec3& normal, double radius, const Vec3& reference)
    : centre_(centre),
      normal_(Vec3::UnitZ()),
      u_(Vec3::UnitX()),
      v_(Vec3::UnitY()),
      radius_(radius) {
  Check(centre, normal, radius, reference).ThrowIfAny();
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
