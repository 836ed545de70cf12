#include <teleop/core/trajectory_spec.hpp>

#include <string>

namespace teleop::core {
namespace {

constexpr CurveKind kCurveKinds[] = {CurveKind::kLine, CurveKind::kCircle, CurveKind::kHelix,
                                     CurveKind::kPolyline, CurveKind::kRecording};
constexpr SpeedKind kSpeedKinds[] = {SpeedKind::kConstant, SpeedKind::kCosine, SpeedKind::kSampled,
                                     SpeedKind::kAxisCosine, SpeedKind::kRecording};

std::string Quoted(std::string_view name) { return "'" + std::string(name) + "'"; }

bool Equal(const DemonstrationParams& a, const DemonstrationParams& b) {
  return a.smoothing_cutoff == b.smoothing_cutoff && a.min_spacing == b.min_spacing &&
         a.bridge_pauses == b.bridge_pauses && a.pause_speed_fraction == b.pause_speed_fraction &&
         a.resume_speed_fraction == b.resume_speed_fraction &&
         a.speed_floor_fraction == b.speed_floor_fraction;
}

bool Equal(const GuidanceParams& a, const GuidanceParams& b) {
  return a.correction_gain == b.correction_gain && a.window_length == b.window_length &&
         a.min_direction_norm == b.min_direction_norm;
}

}  // namespace

std::string_view ToString(CurveKind kind) {
  switch (kind) {
    case CurveKind::kLine:
      return "line";
    case CurveKind::kCircle:
      return "circle";
    case CurveKind::kHelix:
      return "helix";
    case CurveKind::kPolyline:
      return "polyline";
    case CurveKind::kRecording:
      return "recording";
  }
  return "unknown";
}

bool ParseCurveKind(std::string_view name, CurveKind& kind) {
  for (CurveKind candidate : kCurveKinds) {
    if (name == ToString(candidate)) {
      kind = candidate;
      return true;
    }
  }
  return false;
}

std::string_view ToString(SpeedKind kind) {
  switch (kind) {
    case SpeedKind::kConstant:
      return "constant";
    case SpeedKind::kCosine:
      return "cosine";
    case SpeedKind::kSampled:
      return "sampled";
    case SpeedKind::kAxisCosine:
      return "axis_cosine";
    case SpeedKind::kRecording:
      return "recording";
  }
  return "unknown";
}

bool ParseSpeedKind(std::string_view name, SpeedKind& kind) {
  for (SpeedKind candidate : kSpeedKinds) {
    if (name == ToString(candidate)) {
      kind = candidate;
      return true;
    }
  }
  return false;
}

ProblemList CurveSpec::Validate() const {
  switch (kind) {
    case CurveKind::kLine:
      return LineSegment::Check(start, end);
    case CurveKind::kCircle:
      return Circle::Check(centre, normal, radius, reference);
    case CurveKind::kHelix:
      return Helix::Check(base, axis, radius, pitch, turns, reference);
    case CurveKind::kPolyline:
      return Polyline::Check(points, closed, "points");
    case CurveKind::kRecording: {
      ProblemList problems;
      problems.Require(!file.empty(), "file", "the path of a recording (curve type 'recording')",
                       "none");
      return problems;
    }
  }
  ProblemList problems;
  problems.Require(false, "type", "one of line, circle, helix, polyline, recording",
                   std::to_string(static_cast<int>(kind)));
  return problems;
}

ProblemList SpeedSpec::Validate() const {
  switch (kind) {
    case SpeedKind::kConstant:
      return CheckSpeed(ConstantSpeed{speed});
    case SpeedKind::kCosine:
      return CheckSpeed(CosineSpeed{mean, amplitude, cycles, phase});
    case SpeedKind::kSampled:
      return CheckSampledSpeed(s, values, "values");
    case SpeedKind::kAxisCosine:
      return CheckSpeed(
          AxisCosineSpeed{origin, axis, x_start, x_end, mean, amplitude, cycles, phase});
    case SpeedKind::kRecording:
      return {};  // The recording's speeds: checked when it is converted.
  }
  ProblemList problems;
  problems.Require(false, "type", "one of constant, cosine, sampled, axis_cosine, recording",
                   std::to_string(static_cast<int>(kind)));
  return problems;
}

ProblemList TrajectorySpec::Validate() const {
  ProblemList problems;
  problems.Append("curve", curve.Validate());
  const bool recording_curve = curve.kind == CurveKind::kRecording;
  const bool recording_speed = speed.kind == SpeedKind::kRecording;
  if (recording_curve != recording_speed) {
    ProblemList pairing;
    pairing.Require(false, "type",
                    recording_curve
                        ? "'recording' (the curve is a recording, its speeds guide)"
                        : "one of constant, cosine, sampled, axis_cosine (the curve is " +
                              Quoted(ToString(curve.kind)) + ", not a recording)",
                    Quoted(ToString(speed.kind)));
    problems.Append("speed", pairing);
  } else {
    problems.Append("speed", speed.Validate());
  }
  problems.Append("guidance", guidance.Validate());
  problems.Append("demonstration", demonstration.Validate());
  return problems;
}

bool CurveSpec::operator==(const CurveSpec& o) const {
  return kind == o.kind && start == o.start && end == o.end && centre == o.centre &&
         normal == o.normal && base == o.base && axis == o.axis && reference == o.reference &&
         radius == o.radius && pitch == o.pitch && turns == o.turns && points == o.points &&
         closed == o.closed && file == o.file;
}

bool SpeedSpec::operator==(const SpeedSpec& o) const {
  return kind == o.kind && speed == o.speed && mean == o.mean && amplitude == o.amplitude &&
         cycles == o.cycles && phase == o.phase && s == o.s && values == o.values &&
         origin == o.origin && axis == o.axis && x_start == o.x_start && x_end == o.x_end;
}

bool TrajectorySpec::operator==(const TrajectorySpec& o) const {
  return curve == o.curve && speed == o.speed && Equal(guidance, o.guidance) &&
         Equal(demonstration, o.demonstration);
}

namespace {

// The constructors check again (cheaply, O(n) for a polyline); the callers validated first, so
// the messages name the description's keys (`points`, `values`).
Curve MakeCurve(const CurveSpec& c) {
  switch (c.kind) {
    case CurveKind::kLine:
      return LineSegment(c.start, c.end);
    case CurveKind::kCircle:
      return Circle(c.centre, c.normal, c.radius, c.reference);
    case CurveKind::kHelix:
      return Helix(c.base, c.axis, c.radius, c.pitch, c.turns, c.reference);
    case CurveKind::kPolyline:
      return Polyline(c.points, c.closed);
    case CurveKind::kRecording:
      break;
  }
  throw ParameterError(
      {"type: expected one of line, circle, helix, polyline (a recording is "
       "read and converted by recording::BuildGuidanceField), found " +
       Quoted(ToString(c.kind))});
}

SpeedProfile MakeSpeedProfile(const SpeedSpec& v) {
  switch (v.kind) {
    case SpeedKind::kConstant:
      return ConstantSpeed{v.speed};
    case SpeedKind::kCosine:
      return CosineSpeed{v.mean, v.amplitude, v.cycles, v.phase};
    case SpeedKind::kSampled:
      return SampledSpeed{v.s, v.values};
    case SpeedKind::kAxisCosine:
      return AxisCosineSpeed{v.origin, v.axis,      v.x_start, v.x_end,
                             v.mean,   v.amplitude, v.cycles,  v.phase};
    case SpeedKind::kRecording:
      break;
  }
  throw ParameterError(
      {"type: expected one of constant, cosine, sampled, axis_cosine (the "
       "speeds of a recording come with its curve), found " +
       Quoted(ToString(v.kind))});
}

}  // namespace

Curve BuildCurve(const CurveSpec& spec) {
  spec.Validate().ThrowIfAny();
  return MakeCurve(spec);
}

SpeedProfile BuildSpeedProfile(const SpeedSpec& spec) {
  spec.Validate().ThrowIfAny();
  return MakeSpeedProfile(spec);
}

GuidanceField BuildGuidanceField(const TrajectorySpec& spec) {
  ProblemList problems;
  problems.Append("trajectory", spec.Validate());
  if (problems.empty() && spec.curve.kind == CurveKind::kRecording) {
    problems.Require(false, "trajectory.curve.type",
                     "one of line, circle, helix, polyline (a recording is read and converted "
                     "by recording::BuildGuidanceField)",
                     "'recording'");
  }
  problems.ThrowIfAny();
  return GuidanceField(MakeCurve(spec.curve), MakeSpeedProfile(spec.speed), spec.guidance);
}

}  // namespace teleop::core
