#pragma once
// Guidance curves T(s), s in [0, 1] (paper eq. 1-2) and the closest-point map c(T, x) (eq. 4).
//
// Every curve is parametrised so that s is proportional to arc length (s = arc length / Length()),
// which makes the tangent dT/ds = Length() * unit tangent, never zero (eq. 1). Positions in metres.
// Construction validates the geometry and throws ParameterError; queries never throw, never
// allocate and are safe to call from the 1 kHz loop.

#include <teleop/core/types.hpp>

#include <cstdint>
#include <string>
#include <variant>
#include <vector>

namespace teleop::core {

/// Result of a closest-point query.
struct CurvePoint {
  double s = 0.0;                ///< Curve parameter of the closest point, in [0, 1].
  Vec3 position = Vec3::Zero();  ///< T(s), m.
  Vec3 tangent =
      Vec3::UnitX();      ///< Unit tangent delta_p(s) (eq. 2), in the direction of growing s.
  double distance = 0.0;  ///< |T(s) - x|, m.
};

/// Straight segment from `start` to `end` (open curve).
class LineSegment {
 public:
  LineSegment(const Vec3& start, const Vec3& end);
  /// The constructor's checks (keys "start", "end"), without building.
  static ProblemList Check(const Vec3& start, const Vec3& end);
  Vec3 Position(double s) const;
  Vec3 Tangent(double s) const;
  double Length() const { return length_; }
  bool IsClosed() const { return false; }
  CurvePoint Closest(const Vec3& x) const;
  const Vec3& start() const { return start_; }
  const Vec3& end() const { return end_; }

 private:
  Vec3 start_, end_, unit_;
  double length_;
};

/// Circle of `radius` about `centre` in the plane normal to `normal`; s = 0 at
/// centre + radius * reference (the reference direction projected on the plane; any perpendicular
/// direction when `reference` is zero or parallel to the normal), and s grows counter-clockwise
/// about `normal` (right-hand rule). Closed: T(0) = T(1). The angle is theta = 2 pi s.
class Circle {
 public:
  Circle(const Vec3& centre, const Vec3& normal, double radius,
         const Vec3& reference = Vec3::Zero());
  /// The constructor's checks (keys named after its arguments), without building.
  static ProblemList Check(const Vec3& centre, const Vec3& normal, double radius,
                           const Vec3& reference);
  Vec3 Position(double s) const;
  Vec3 Tangent(double s) const;
  double Length() const;
  bool IsClosed() const { return true; }
  /// At the centre every point is equally close: s = 0 is returned.
  CurvePoint Closest(const Vec3& x) const;
  const Vec3& centre() const { return centre_; }
  const Vec3& normal() const { return normal_; }
  double radius() const { return radius_; }
  /// Unit vectors of the plane: T(s) = centre + radius (cos(2 pi s) u + sin(2 pi s) v).
  const Vec3& u() const { return u_; }
  const Vec3& v() const { return v_; }

 private:
  Vec3 centre_, normal_, u_, v_;
  double radius_;
};

/// Helix (spiral) about the axis through `base` with direction `axis`: radius `radius`, rise
/// `pitch` metres per turn along the axis (may be zero: then a circle traversed `turns` times is
/// refused, use Circle), `turns` > 0 turns. s = 0 at base + radius * reference; the angle is
/// theta = 2 pi turns s, counter-clockwise about `axis`. Open curve. A negative pitch descends
/// along `axis` (a left-handed helix). Length = turns * sqrt((2 pi radius)^2 + pitch^2).
class Helix {
 public:
  Helix(const Vec3& base, const Vec3& axis, double radius, double pitch, double turns,
        const Vec3& reference = Vec3::Zero());
  /// The constructor's checks (keys named after its arguments), without building.
  static ProblemList Check(const Vec3& base, const Vec3& axis, double radius, double pitch,
                           double turns, const Vec3& reference);
  Vec3 Position(double s) const;
  Vec3 Tangent(double s) const;
  double Length() const { return length_; }
  bool IsClosed() const { return false; }
  /// Global minimum of the distance over the whole helix.
  CurvePoint Closest(const Vec3& x) const;
  /// Minimum restricted to parameters within `window_length` metres of arc length of `s_hint`
  /// (clamped to [0, Length()]); window_length <= 0 or non-finite: the global search.
  CurvePoint ClosestInWindow(const Vec3& x, double s_hint, double window_length) const;

 private:
  /// Global minimum of the distance for angles theta in [theta_min, theta_max] (rad); ties go to
  /// the parameter nearest `s_hint` (NaN: no preference).
  CurvePoint ClosestInAngleRange(const Vec3& x, double theta_min, double theta_max,
                                 double s_hint) const;
  Vec3 base_, axis_, u_, v_;
  double radius_, pitch_, turns_, length_;
  double rise_per_radian_;  // pitch / (2 pi), m/rad.
  double total_angle_;      // 2 pi turns, rad.
};

/// Polyline through samples (a demonstrated motion, section VI.C), parametrised by normalised arc
/// length, with exact closest points on the segments (not only on the samples).
/// Global search: a bounding-volume hierarchy over runs of consecutive segments, built once at
/// construction (O(n) memory); queries are sub-linear for trajectories that do not fold onto
/// themselves everywhere. Windowed search: only the segments within `window_length` metres of arc
/// length of a hint, so its cost does not grow with the number of samples and self-intersecting
/// paths keep continuity.
class Polyline {
 public:
  /// `samples`: at least two, finite, no two consecutive ones equal (eq. 1: dT/ds != 0).
  /// `closed`: the last sample joins the first (they must then differ too). A closed polyline
  /// whose last sample equals its first (a recorded loop) is accepted: that repeated last sample
  /// is dropped, and at least three samples must remain.
  explicit Polyline(std::vector<Vec3> samples, bool closed = false);
  /// The constructor's checks, without building; the samples are named `key`[i] ("samples" in
  /// the constructor's messages).
  static ProblemList Check(const std::vector<Vec3>& samples, bool closed,
                           const std::string& key = "samples");
  /// s outside [0, 1] is clamped (open) or wrapped (closed).
  Vec3 Position(double s) const;
  /// Direction of the segment holding s; at a sample, the segment that starts there (the last
  /// segment at s = 1 of an open polyline).
  Vec3 Tangent(double s) const;
  double Length() const { return length_; }
  bool IsClosed() const { return closed_; }
  /// Global closest point over every segment, through the hierarchy; no allocation.
  CurvePoint Closest(const Vec3& x) const;
  /// Closest point over the segments whose arc-length interval meets
  /// [s_hint * Length() - window_length, s_hint * Length() + window_length] (m), across the seam
  /// of a closed polyline. Whole segments are searched, so the answer may lie up to one segment
  /// beyond the window. Equal distances (within 1e-10 m) go to the candidate nearest s_hint.
  /// window_length <= 0 or non-finite: the global search.
  CurvePoint ClosestInWindow(const Vec3& x, double s_hint, double window_length) const;
  /// Brute force over every segment, for tests and as a reference.
  CurvePoint ClosestBruteForce(const Vec3& x) const;
  std::size_t SegmentCount() const { return segment_start_s_.size(); }
  const std::vector<Vec3>& samples() const { return points_; }
  /// Arc-length parameter s of sample i (i in [0, samples().size()), s of the last sample of an
  /// open polyline is 1).
  double SampleParameter(std::size_t i) const;

 private:
  struct Node {
    Eigen::Vector3d lower, upper;  // Axis-aligned box of the node's segments.
    std::uint32_t first_segment, segment_count;
    std::int32_t left = -1, right = -1;  // Children; -1 for a leaf.
  };
  struct Candidate;  // Best segment found so far by a query (defined in curve.cpp).
  std::int32_t Build(std::uint32_t first, std::uint32_t count);
  CurvePoint SegmentClosest(std::size_t segment, const Vec3& x) const;
  std::size_t SegmentAt(double s) const;
  const Vec3& SegmentEnd(std::size_t segment) const;
  void Consider(std::size_t segment, const Vec3& x, double s_hint, Candidate& best) const;
  /// Consider's rare part: a segment at squared distance d2 (m^2), `along` m from its start, that
  /// may beat `best`.
  void Accept(std::size_t segment, double d2, double along, double s_hint, Candidate& best) const;
  CurvePoint ToCurvePoint(const Candidate& best, const Vec3& x) const;
  CurvePoint ClosestGlobal(const Vec3& x, double s_hint) const;
  /// True when the segment's arc-length interval meets [low_arc, high_arc] (m), across the seam
  /// of a closed polyline.
  bool InWindow(std::size_t segment, double low_arc, double high_arc) const;

  std::vector<Vec3> points_;             // Samples (closed: the first is not repeated).
  std::vector<double> segment_start_s_;  // s at the start of each segment.
  std::vector<double> segment_length_;   // m.
  std::vector<Vec3> segment_direction_;  // Unit vector from the start to the end of each segment.
  std::vector<Node> nodes_;
  std::vector<std::int32_t> leaf_nodes_;  // nodes_ index of leaf k: segments [8 k, 8 k + 8).
  bool closed_;
  double length_;
};

/// Any of the curves above, dispatched without virtual calls.
class Curve {
 public:
  using Variant = std::variant<LineSegment, Circle, Helix, Polyline>;
  template <typename T>
  Curve(T curve) : curve_(std::move(curve)) {}  // NOLINT: implicit by design.

  Vec3 Position(double s) const;
  Vec3 Tangent(double s) const;
  double Length() const;
  bool IsClosed() const;
  /// Global closest point c(T, x) (eq. 4).
  CurvePoint Closest(const Vec3& x) const;
  /// Closest point restricted to a sliding window of `window_length` metres of arc length around
  /// `s_hint` (section VI.C); wraps across the seam of closed curves. Curves that cannot
  /// self-intersect (segment, circle) answer with the global closest point.
  CurvePoint ClosestInWindow(const Vec3& x, double s_hint, double window_length) const;
  const Variant& variant() const { return curve_; }

 private:
  Variant curve_;
};

}  // namespace teleop::core
