#include <teleop/core/demonstration.hpp>

#include <teleop/core/constants.hpp>

#include <algorithm>
#include <cmath>
#include <string>

namespace teleop::core {
namespace {
using teleop::core::kTwoPi;

double Median(std::vector<double> values) {
  const std::size_t middle = values.size() / 2;
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(middle),
                   values.end());
  return values[middle];
}
}  // namespace

ProblemList DemonstrationParams::Validate() const {
  ProblemList problems;
  problems.Require(std::isfinite(smoothing_cutoff) && smoothing_cutoff >= 0.0, "smoothing_cutoff",
                   "a finite frequency >= 0 Hz (0: no smoothing)", smoothing_cutoff);
  problems.Require(std::isfinite(min_spacing) && min_spacing > 0.0, "min_spacing",
                   "a finite distance > 0 m", min_spacing);
  problems.Require(std::isfinite(pause_speed_fraction) && pause_speed_fraction > 0.0 &&
                       pause_speed_fraction < 1.0,
                   "pause_speed_fraction", "a fraction in (0, 1)", pause_speed_fraction);
  problems.Require(
      std::isfinite(resume_speed_fraction) && resume_speed_fraction >= pause_speed_fraction &&
          resume_speed_fraction <= 1.0,
      "resume_speed_fraction",
      "a fraction in [pause_speed_fraction = " + FormatNumber(pause_speed_fraction) + ", 1]",
      resume_speed_fraction);
  problems.Require(std::isfinite(speed_floor_fraction) && speed_floor_fraction >= 0.0 &&
                       speed_floor_fraction <= 1.0,
                   "speed_floor_fraction", "a fraction in [0, 1]", speed_floor_fraction);
  return problems;
}

template <typename T>
void SmoothZeroPhase(const std::vector<double>& time, double cutoff, std::vector<T>& values) {
  if (cutoff <= 0.0 || values.size() < 2) return;
  const std::size_t n = values.size();
  for (std::size_t i = 1; i < n; ++i) {
    const double a = -std::expm1(-kTwoPi * cutoff * (time[i] - time[i - 1]));
    values[i] = values[i - 1] + a * (values[i] - values[i - 1]);
  }
  for (std::size_t i = n - 1; i-- > 0;) {
    const double a = -std::expm1(-kTwoPi * cutoff * (time[i + 1] - time[i]));
    values[i] = values[i + 1] + a * (values[i] - values[i + 1]);
  }
}
template void SmoothZeroPhase<double>(const std::vector<double>&, double, std::vector<double>&);
template void SmoothZeroPhase<Vec3>(const std::vector<double>&, double, std::vector<Vec3>&);

Demonstration BuildDemonstration(const std::vector<DemonstrationSample>& samples,
                                 const DemonstrationParams& params) {
  params.Validate().ThrowIfAny();
  ProblemList problems;
  problems.Require(samples.size() >= 2, "samples", "at least 2 samples",
                   std::to_string(samples.size()));
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const std::string key = "samples[" + std::to_string(i) + "]";
    problems.Require(std::isfinite(samples[i].time), key + ".time", "a finite time in s",
                     samples[i].time);
    problems.Require(samples[i].position.allFinite(), key + ".position", "a finite point in m",
                     FormatVector(samples[i].position));
    if (i > 0 && std::isfinite(samples[i].time) && std::isfinite(samples[i - 1].time)) {
      problems.Require(samples[i].time > samples[i - 1].time, key + ".time",
                       "> samples[" + std::to_string(i - 1) +
                           "].time = " + FormatNumber(samples[i - 1].time) + " s (increasing)",
                       samples[i].time);
    }
  }
  problems.ThrowIfAny();

  const std::size_t n = samples.size();
  std::vector<double> time(n);
  std::vector<Vec3> position(n);
  for (std::size_t i = 0; i < n; ++i) {
    time[i] = samples[i].time;
    position[i] = samples[i].position;
  }
  SmoothZeroPhase(time, params.smoothing_cutoff, position);
  // Speed of every sample: central differences of the smoothed positions, then smoothed too.
  std::vector<double> speed(n);
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t a = i == 0 ? 0 : i - 1;
    const std::size_t b = i + 1 == n ? n - 1 : i + 1;
    speed[i] = (position[b] - position[a]).norm() / (time[b] - time[a]);
  }
  SmoothZeroPhase(time, params.smoothing_cutoff, speed);

  // Keep a sample when it is far enough from the last kept one; a kept sample stands for the run
  // of merged samples after it and carries their lowest speed (a pause stays visible).
  std::vector<Vec3> kept;
  std::vector<double> kept_time, kept_speed;
  kept.push_back(position[0]);
  kept_time.push_back(time[0]);
  kept_speed.push_back(speed[0]);
  for (std::size_t i = 1; i < n; ++i) {
    if ((position[i] - kept.back()).norm() >= params.min_spacing) {
      kept.push_back(position[i]);
      kept_time.push_back(time[i]);
      kept_speed.push_back(speed[i]);
    } else {
      kept_speed.back() = std::min(kept_speed.back(), speed[i]);
    }
  }
  if (kept.size() < 2) {
    throw ParameterError({"samples: expected a motion longer than min_spacing = " +
                          FormatNumber(params.min_spacing) + " m, found all " + std::to_string(n) +
                          " samples within it of the first"});
  }

  Demonstration demo{Polyline(kept, false), {}, {}, kept_time, {}, 0.0, time.back() - time.front()};
  const std::size_t k = kept.size();
  std::vector<double> s(k);
  for (std::size_t i = 0; i < k; ++i) s[i] = demo.path.SampleParameter(i);
  s.back() = 1.0;
  for (double& v : kept_speed) v = std::max(0.0, v);
  demo.raw_speed = {s, kept_speed};
  demo.median_speed = Median(kept_speed);

  std::vector<double> guided = kept_speed;
  const double pause_speed = params.pause_speed_fraction * demo.median_speed;
  const double resume_speed = params.resume_speed_fraction * demo.median_speed;
  // Pauses: interior runs below pause_speed with faster motion on both sides.
  std::size_t i = 1;
  while (i + 1 < k) {
    if (kept_speed[i] >= pause_speed) {
      ++i;
      continue;
    }
    std::size_t last = i;
    while (last + 1 < k && kept_speed[last + 1] < pause_speed) ++last;
    const bool interior =
        last + 1 < k &&
        std::any_of(kept_speed.begin(), kept_speed.begin() + static_cast<std::ptrdiff_t>(i),
                    [&](double v) { return v >= resume_speed; }) &&
        std::any_of(kept_speed.begin() + static_cast<std::ptrdiff_t>(last + 1), kept_speed.end(),
                    [&](double v) { return v >= resume_speed; });
    if (interior) {
      std::size_t begin = i, end = last;
      while (begin > 0 && kept_speed[begin] < resume_speed) --begin;
      while (end + 1 < k && kept_speed[end] < resume_speed) ++end;
      DemonstrationPause pause;
      pause.s_begin = s[begin];
      pause.s_end = s[end];
      pause.time_begin = kept_time[i];
      // The kept sample `last` stands for the merged samples up to the next kept one.
      pause.time_end = kept_time[last + 1];
      demo.pauses.push_back(pause);
      if (params.bridge_pauses) {
        for (std::size_t j = begin + 1; j < end; ++j) {
          const double w = (s[j] - s[begin]) / (s[end] - s[begin]);
          guided[j] = (1.0 - w) * kept_speed[begin] + w * kept_speed[end];
        }
      }
    }
    i = last + 1;
  }
  if (params.bridge_pauses) {
    const double floor = params.speed_floor_fraction * demo.median_speed;
    for (double& v : guided) v = std::max(v, floor);
  }
  demo.speed = {s, guided};
  return demo;
}

}  // namespace teleop::core
