#pragma once
// The one description of a trajectory (a guidance curve T(s), eq. 1-2, and its speed profile
// v(s), eq. 3): plain data, converted at each edge in exactly one place (YAML:
// config_loader/src/sections.hpp; IDL: dds/src/convert.cpp; recording: recording/trajectory.hpp)
// and built into a GuidanceField by BuildGuidanceField below, the one builder. SI units.
//
// A new curve or speed kind is: its enum value and fields here, its checks in Validate() and its
// case in the builder (trajectory_spec.cpp), then one converter per edge (docs/architecture.md).

#include <teleop/core/demonstration.hpp>
#include <teleop/core/guidance_field.hpp>

#include <string>
#include <string_view>
#include <vector>

namespace teleop::core {

enum class CurveKind {
  kLine,      ///< LineSegment(start, end).
  kCircle,    ///< Circle(centre, normal, radius, reference).
  kHelix,     ///< Helix(base, axis, radius, pitch, turns, reference).
  kPolyline,  ///< Polyline(points, closed).
  /// A demonstration recorded in `file` (docs/recording.md): the core never reads it; the
  /// recording layer (recording/trajectory.hpp) turns it into a polyline and a sampled speed.
  kRecording,
};
/// "line", "circle", "helix", "polyline", "recording".
std::string_view ToString(CurveKind kind);
/// Parses the names above; false when `name` is none of them.
bool ParseCurveKind(std::string_view name, CurveKind& kind);

enum class SpeedKind {
  kConstant,    ///< ConstantSpeed{speed}.
  kCosine,      ///< CosineSpeed{mean, amplitude, cycles, phase}.
  kSampled,     ///< SampledSpeed{s, values}.
  kAxisCosine,  ///< AxisCosineSpeed{origin, axis, x_start, x_end, mean, amplitude, cycles, phase}.
  kRecording,   ///< The speeds of a recording curve (its only speed kind).
};
/// "constant", "cosine", "sampled", "axis_cosine", "recording".
std::string_view ToString(SpeedKind kind);
bool ParseSpeedKind(std::string_view name, SpeedKind& kind);

/// The curve T(s). Only the members of `kind` are read; the others keep their defaults.
struct CurveSpec {
  CurveKind kind = CurveKind::kCircle;
  Vec3 start = Vec3::Zero();      ///< line: first end, m.
  Vec3 end = Vec3::UnitX();       ///< line: second end, m.
  Vec3 centre = Vec3::Zero();     ///< circle: centre, m.
  Vec3 normal = Vec3::UnitZ();    ///< circle: normal of its plane (any non-zero length).
  Vec3 base = Vec3::Zero();       ///< helix: point of its axis at s = 0, m.
  Vec3 axis = Vec3::UnitX();      ///< helix: direction of its axis (any non-zero length).
  Vec3 reference = Vec3::Zero();  ///< circle, helix: direction of s = 0 from the axis (zero: any).
  double radius = 0.05;           ///< circle, helix, m.
  double pitch = 0.02;            ///< helix: rise per turn, m (!= 0).
  double turns = 3.0;             ///< helix (> 0).
  std::vector<Vec3> points;       ///< polyline: vertices, m.
  bool closed = false;            ///< polyline: the last vertex joins the first.
  std::string file;               ///< recording: path of the demonstration file.

  /// The checks the curve's constructor applies, keys named after the members above.
  ProblemList Validate() const;
  bool operator==(const CurveSpec& other) const;
  bool operator!=(const CurveSpec& other) const { return !(*this == other); }
};

/// The speed profile v(s), m/s. Only the members of `kind` are read.
struct SpeedSpec {
  SpeedKind kind = SpeedKind::kCosine;
  double speed = 0.0;          ///< constant, m/s.
  double mean = 0.21;          ///< cosine, axis_cosine, m/s.
  double amplitude = 0.2;      ///< cosine, axis_cosine, m/s (|amplitude| <= mean).
  double cycles = 1.0;         ///< cosine, axis_cosine: periods over s (or the span).
  double phase = 0.0;          ///< cosine, axis_cosine, rad.
  std::vector<double> s;       ///< sampled: curve parameters, increasing in [0, 1].
  std::vector<double> values;  ///< sampled: v at those s, m/s.
  Vec3 origin = Vec3::Zero();  ///< axis_cosine: origin of the axis, m.
  Vec3 axis = Vec3::UnitX();   ///< axis_cosine: direction of the axis.
  double x_start = 0.0;        ///< axis_cosine: start of the span, m.
  double x_end = 0.1;          ///< axis_cosine: end of the span, m.

  ProblemList Validate() const;
  bool operator==(const SpeedSpec& other) const;
  bool operator!=(const SpeedSpec& other) const { return !(*this == other); }
};

/// A whole trajectory: curve, speed profile, guidance gains, and for a recording curve the
/// conversion of the demonstration (section VI.C).
struct TrajectorySpec {
  CurveSpec curve;
  SpeedSpec speed;
  GuidanceParams guidance;
  DemonstrationParams demonstration;  ///< Read for a recording curve only.

  /// Every problem, keys "curve.*", "speed.*", "guidance.*", "demonstration.*". A recording
  /// curve goes with a recording speed and a recording speed with a recording curve.
  ProblemList Validate() const;
  bool operator==(const TrajectorySpec& other) const;
  bool operator!=(const TrajectorySpec& other) const { return !(*this == other); }
};

/// The curve of `spec` (not kRecording). Throws ParameterError (keys as in Validate()).
Curve BuildCurve(const CurveSpec& spec);
/// The speed profile of `spec` (not kRecording). Throws ParameterError.
SpeedProfile BuildSpeedProfile(const SpeedSpec& spec);
/// The one builder of a guidance field (eq. 1-6) from a description whose curve is not a
/// recording (those go through recording::BuildGuidanceField, which reads the file first).
/// Allocates: not for the control loop. Throws ParameterError listing every problem of
/// spec.Validate(), keys prefixed "trajectory.".
GuidanceField BuildGuidanceField(const TrajectorySpec& spec);

}  // namespace teleop::core
