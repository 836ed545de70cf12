#pragma once
// A demonstrated motion turned into guidance (section VI.C): the samples become the polyline
// T(s) (eq. 1) and the demonstrated speeds become v(s) (eq. 3). Pure: Eigen and the standard
// library only, no I/O; building allocates, so do it before the control loop starts.
//
// The paper's conversion fails where the demonstrated speed goes to zero (a pause): v(s) drops to
// zero there, an active fixture stalls in front of it and the operator cannot tell a pause from a
// stop. Here the time stamps tell them apart: a slow stretch followed by motion is a pause, it is
// reported (where, how long) and bridged in v(s) by the speeds the demonstrator had on entering
// and on leaving it; and v(s) never drops below a floor before the end of the curve
// (docs/recording.md, "Pauses").

#include <teleop/core/curve.hpp>
#include <teleop/core/speed_profile.hpp>

#include <vector>

namespace teleop::core {

/// One recorded sample of the tool.
struct DemonstrationSample {
  double time = 0.0;             ///< s, strictly increasing along a recording.
  Vec3 position = Vec3::Zero();  ///< m.
};

struct DemonstrationParams {
  /// Cut-off of the zero-phase smoothing (a first-order low-pass run forward then backward, so no
  /// lag) of the positions and of the speeds, Hz. 0: no smoothing. Above the voluntary bandwidth
  /// (~2 Hz) and below physiological tremor (8-12 Hz).
  double smoothing_cutoff = 4.0;
  /// Samples closer than this to the last kept one are merged into it (a pause records many
  /// copies of one point; eq. 1 needs dT/ds != 0), m.
  double min_spacing = 2e-4;
  /// false: the paper's conversion (v(s) is the demonstrated speed, zero at pauses).
  bool bridge_pauses = true;
  /// Slower than this fraction of the median speed, inside the recording and followed by motion:
  /// a pause.
  double pause_speed_fraction = 0.2;
  /// A pause extends on both sides until the speed is back above this fraction of the median.
  double resume_speed_fraction = 0.5;
  /// With bridge_pauses: v(s) >= this fraction of the median speed everywhere (the start from
  /// rest included; the stop at the end is the end of the curve).
  double speed_floor_fraction = 0.25;
  ProblemList Validate() const;
};

/// A pause found in a demonstration.
struct DemonstrationPause {
  double s_begin = 0.0, s_end = 0.0;        ///< Stretch of v(s) bridged, curve parameter.
  double time_begin = 0.0, time_end = 0.0;  ///< Time spent below the pause speed, s.
  double duration() const { return time_end - time_begin; }
};

struct Demonstration {
  Polyline path;             ///< T(s) through the smoothed, de-duplicated samples.
  SampledSpeed speed;        ///< v(s) used for guidance (bridged unless bridge_pauses = false).
  SampledSpeed raw_speed;    ///< The demonstrated speed at the same s (the paper's v(s)).
  std::vector<double> time;  ///< Time of each kept sample, s.
  std::vector<DemonstrationPause> pauses;
  double median_speed = 0.0;  ///< m/s.
  double duration = 0.0;      ///< Last minus first time stamp, s.
};

/// Checks the samples (at least two, finite, strictly increasing time) and converts them.
/// Throws ParameterError naming the sample index, the expected and the found value.
Demonstration BuildDemonstration(const std::vector<DemonstrationSample>& samples,
                                 const DemonstrationParams& params);

/// Zero-phase first-order smoothing of `values` sampled at `time` (s), cut-off `cutoff` (Hz), in
/// place; exposed for tests. Each pass is y_i = y_{i-1} + a_i (x_i - y_{i-1}),
/// a_i = 1 - exp(-2 pi f_c (t_i - t_{i-1})); the backward pass undoes the lag of the forward one.
template <typename T>
void SmoothZeroPhase(const std::vector<double>& time, double cutoff, std::vector<T>& values);

}  // namespace teleop::core
