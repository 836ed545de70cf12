#include <teleop/recording/trajectory.hpp>

#include <teleop/recording/recording.hpp>

#include <string>

namespace teleop::recording {

core::TrajectorySpec ResolveRecording(const core::TrajectorySpec& spec,
                                      std::vector<core::DemonstrationPause>* pauses) {
  if (pauses) pauses->clear();
  if (spec.curve.kind != core::CurveKind::kRecording) return spec;
  {
    core::ProblemList problems;
    problems.Append("trajectory", spec.Validate());  // An empty file name, a bad option.
    problems.ThrowIfAny();
  }
  const std::string key = "trajectory.curve.file: ";
  const std::string& path = spec.curve.file;
  Recording rec;
  try {
    rec = ReadRecording(path);
  } catch (const RecordingError& error) {
    throw core::ParameterError({key + error.what()});
  }
  core::Demonstration demo = [&] {
    try {
      return core::BuildDemonstration(rec.samples, spec.demonstration);
    } catch (const core::ParameterError& error) {
      std::vector<std::string> problems;
      for (const auto& p : error.problems()) problems.push_back(key + path + ": " + p);
      throw core::ParameterError(problems);
    }
  }();
  core::TrajectorySpec resolved = spec;
  resolved.curve = core::CurveSpec{};
  resolved.curve.kind = core::CurveKind::kPolyline;
  resolved.curve.closed = false;
  resolved.curve.points = demo.path.samples();
  resolved.speed = core::SpeedSpec{};
  resolved.speed.kind = core::SpeedKind::kSampled;
  resolved.speed.s = std::move(demo.speed.s);
  resolved.speed.values = std::move(demo.speed.speed);
  if (pauses) *pauses = std::move(demo.pauses);
  return resolved;
}

std::shared_ptr<const core::GuidanceField> BuildGuidanceField(
    const core::TrajectorySpec& spec, std::vector<core::DemonstrationPause>* pauses) {
  if (spec.curve.kind != core::CurveKind::kRecording) {  // No copy of a large polyline.
    if (pauses) pauses->clear();
    return std::make_shared<const core::GuidanceField>(core::BuildGuidanceField(spec));
  }
  return std::make_shared<const core::GuidanceField>(
      core::BuildGuidanceField(ResolveRecording(spec, pauses)));
}

}  // namespace teleop::recording
