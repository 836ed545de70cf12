#pragma once
// The recording edge of the trajectory description (core/trajectory_spec.hpp): a `recording`
// curve names a demonstration file; here, and only here, it is read (ReadRecording), converted
// (core::BuildDemonstration with the description's demonstration options, section VI.C) and
// turned into the polyline and sampled speed it gives. Whoever builds a guidance field from a
// description (the proxy at start, the simulator, `teleop trajectory`) calls BuildGuidanceField
// below, the one function for every kind. Reads a file and allocates: never in a control loop.

#include <teleop/core/trajectory_spec.hpp>

#include <memory>
#include <vector>

namespace teleop::recording {

/// `spec` with a recording curve replaced by the polyline (open) and the sampled speed of its
/// demonstration; any other description unchanged. `pauses`, when given, receives the pauses
/// found (none for other kinds). Throws core::ParameterError naming `trajectory.curve.file`, the
/// file, the line or sample, the expected and the found value.
core::TrajectorySpec ResolveRecording(const core::TrajectorySpec& spec,
                                      std::vector<core::DemonstrationPause>* pauses = nullptr);

/// The guidance field of `spec`: ResolveRecording, then core::BuildGuidanceField. Throws
/// core::ParameterError (keys prefixed "trajectory.").
std::shared_ptr<const core::GuidanceField> BuildGuidanceField(
    const core::TrajectorySpec& spec, std::vector<core::DemonstrationPause>* pauses = nullptr);

}  // namespace teleop::recording
