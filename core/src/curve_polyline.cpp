#include <teleop/core/curve.hpp>

#include "curve_common.hpp"

#include <teleop/core/constants.hpp>
#include <teleop/core/sorted_search.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <string>

namespace teleop::core {
using namespace curve_detail;

// ---------------------------------------------------------------------------------------------
// Polyline

struct Polyline::Candidate {
  double distance_squared = kInfinity;  // m^2.
  double s = 0.0;
  std::size_t segment = 0;
  double fraction = 0.0;  // Position along the segment, in [0, 1].
};

ProblemList Polyline::Check(const std::vector<Vec3>& samples, bool closed, const std::string& key) {
  ProblemList problems;
  const auto name = [&key](std::size_t i) { return key + "[" + std::to_string(i) + "]"; };
  bool all_finite = true;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    RequireFinite(problems, name(i), samples[i]);
    all_finite = all_finite && samples[i].allFinite();
    if (i > 0 && samples[i].allFinite() && samples[i - 1].allFinite()) {
      problems.Require((samples[i] - samples[i - 1]).norm() > 0.0, name(i),
                       "a point different from " + name(i - 1) + " (dT/ds != 0, eq. 1)",
                       FormatVector(samples[i]));
    }
  }
  problems.Require(samples.size() <= kMaxSamples, key,
                   "at most " + std::to_string(kMaxSamples) + " points",
                   static_cast<double>(samples.size()));
  // A closed polyline may repeat its first sample at the end: that duplicate is dropped.
  std::size_t count = samples.size();
  if (!closed) {
    problems.Require(count >= 2, key, "at least 2 distinct points", static_cast<double>(count));
  } else {
    if (count >= 2 && all_finite && samples.back() == samples.front()) --count;
    problems.Require(count >= 3, key,
                     "at least 3 distinct points for a closed polyline (a last sample equal to "
                     "the first is dropped)",
                     static_cast<double>(count));
    if (count >= 3 && all_finite) {
      problems.Require(
          (samples.front() - samples[count - 1]).norm() > 0.0, name(0),
          "a point different from " + name(count - 1) + " (closing segment, dT/ds != 0, eq. 1)",
          FormatVector(samples.front()));
    }
  }
  if (problems.empty()) {
    // The constructor's arc length, summed in the same order.
    double arc = 0.0;
    const std::size_t segment_count = closed ? count : count - 1;
    for (std::size_t i = 0; i < segment_count; ++i) {
      arc += (samples[i + 1 < count ? i + 1 : 0] - samples[i]).norm();
    }
    problems.Require(std::isfinite(arc), key, "a finite total length in metres", arc);
  }
  return problems;
}

Polyline::Polyline(std::vector<Vec3> samples, bool closed)
    : points_(std::move(samples)), closed_(closed), length_(0.0) {
  Check(points_, closed_).ThrowIfAny();
  if (closed_ && points_.back() == points_.front()) points_.pop_back();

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
  length_ = arc;  // Finite: Check summed the same lengths.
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

[[gnu::noinline]] void Polyline::Accept(std::size_t segment, double d2, double along, double s_hint,
                                        Candidate& best) const {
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

}  // namespace teleop::core
