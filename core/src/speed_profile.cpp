#include <teleop/core/speed_profile.hpp>

#include <teleop/core/constants.hpp>
#include <teleop/core/sorted_search.hpp>

#include <algorithm>
#include <cmath>
#include <string>

namespace teleop::core {
namespace {
using teleop::core::kTwoPi;

template <class... Ts>
struct Overloaded : Ts... {
  using Ts::operator()...;
};
template <class... Ts>
Overloaded(Ts...) -> Overloaded<Ts...>;

void RequireCosine(ProblemList& problems, double mean, double amplitude, double cycles,
                   double phase) {
  problems.Require(std::isfinite(mean), "mean", "a finite speed in m/s", mean);
  problems.Require(std::isfinite(amplitude), "amplitude", "a finite speed in m/s", amplitude);
  problems.Require(std::isfinite(cycles), "cycles", "a finite number", cycles);
  problems.Require(std::isfinite(phase), "phase", "a finite angle in rad", phase);
  if (std::isfinite(mean) && std::isfinite(amplitude)) {
    problems.Require(mean - std::abs(amplitude) >= 0.0, "mean",
                     ">= |amplitude| = " + FormatNumber(std::abs(amplitude)) +
                         " (a speed profile never goes negative)",
                     mean);
  }
}
}  // namespace

ProblemList CheckSpeed(const ConstantSpeed& p) {
  ProblemList problems;
  problems.Require(std::isfinite(p.speed) && p.speed >= 0.0, "speed", "a finite speed >= 0 m/s",
                   p.speed);
  return problems;
}

ProblemList CheckSpeed(const CosineSpeed& p) {
  ProblemList problems;
  RequireCosine(problems, p.mean, p.amplitude, p.cycles, p.phase);
  return problems;
}

ProblemList CheckSampledSpeed(const std::vector<double>& s, const std::vector<double>& speed,
                              const std::string& speed_key) {
  ProblemList problems;
  problems.Require(!s.empty(), "s", "at least one sample", "none");
  problems.Require(s.size() == speed.size(), speed_key,
                   std::to_string(s.size()) + " values (one per s)",
                   std::to_string(speed.size()) + " values");
  for (std::size_t i = 0; i < s.size(); ++i) {
    const std::string key = "s[" + std::to_string(i) + "]";
    problems.Require(std::isfinite(s[i]) && s[i] >= 0.0 && s[i] <= 1.0, key, "a value in [0, 1]",
                     s[i]);
    if (i > 0 && std::isfinite(s[i])) {
      problems.Require(s[i] > s[i - 1], key,
                       "> s[" + std::to_string(i - 1) + "] = " + FormatNumber(s[i - 1]) +
                           " (strictly increasing)",
                       s[i]);
    }
  }
  for (std::size_t i = 0; i < speed.size(); ++i) {
    problems.Require(std::isfinite(speed[i]) && speed[i] >= 0.0,
                     speed_key + "[" + std::to_string(i) + "]", "a finite speed >= 0 m/s",
                     speed[i]);
  }
  return problems;
}

ProblemList CheckSpeed(const AxisCosineSpeed& p) {
  ProblemList problems;
  problems.Require(p.axis.allFinite() && p.axis.norm() > 1e-12, "axis",
                   "a finite non-zero direction", FormatVector(p.axis));
  problems.Require(p.origin.allFinite(), "origin", "a finite point in m", FormatVector(p.origin));
  problems.Require(std::isfinite(p.x_start), "x_start", "a finite position in m", p.x_start);
  problems.Require(std::isfinite(p.x_end) && p.x_end != p.x_start, "x_end",
                   "a finite position in m different from x_start = " + FormatNumber(p.x_start),
                   p.x_end);
  RequireCosine(problems, p.mean, p.amplitude, p.cycles, p.phase);
  return problems;
}

void SpeedProfile::Validate() {
  const ProblemList problems =
      std::visit(Overloaded{
                     [](const SampledSpeed& p) { return CheckSampledSpeed(p.s, p.speed); },
                     [](const auto& p) { return CheckSpeed(p); },
                 },
                 profile_);
  problems.ThrowIfAny();
  if (auto* axis_cosine = std::get_if<AxisCosineSpeed>(&profile_)) axis_cosine->axis.normalize();
}

double SpeedProfile::At(double s, const Vec3& point) const {
  return std::visit(
      Overloaded{
          [](const ConstantSpeed& p) { return p.speed; },
          [s](const CosineSpeed& p) {
            return std::max(0.0, p.mean + p.amplitude * std::cos(kTwoPi * p.cycles * s + p.phase));
          },
          [s](const SampledSpeed& p) {
            if (!(s > p.s.front())) return p.speed.front();  // NaN too.
            if (s >= p.s.back()) return p.speed.back();
            // s[i - 1] <= s < s[i]; O(1) for evenly spaced samples (a demonstration).
            const std::size_t i = UpperBoundInterpolated(p.s.data(), p.s.size(), s);
            const double w = (s - p.s[i - 1]) / (p.s[i] - p.s[i - 1]);
            return (1.0 - w) * p.speed[i - 1] + w * p.speed[i];
          },
          [&point](const AxisCosineSpeed& p) {
            const double x = p.axis.dot(point - p.origin);
            const double u = std::clamp((x - p.x_start) / (p.x_end - p.x_start), 0.0, 1.0);
            return std::max(0.0, p.mean + p.amplitude * std::cos(kTwoPi * p.cycles * u + p.phase));
          },
      },
      profile_);
}

double SpeedProfile::Minimum() const {
  return std::visit(
      Overloaded{
          [](const ConstantSpeed& p) { return p.speed; },
          [](const CosineSpeed& p) { return p.mean - std::abs(p.amplitude); },
          [](const SampledSpeed& p) { return *std::min_element(p.speed.begin(), p.speed.end()); },
          [](const AxisCosineSpeed& p) { return p.mean - std::abs(p.amplitude); },
      },
      profile_);
}

double SpeedProfile::Maximum() const {
  return std::visit(
      Overloaded{
          [](const ConstantSpeed& p) { return p.speed; },
          [](const CosineSpeed& p) { return p.mean + std::abs(p.amplitude); },
          [](const SampledSpeed& p) { return *std::max_element(p.speed.begin(), p.speed.end()); },
          [](const AxisCosineSpeed& p) { return p.mean + std::abs(p.amplitude); },
      },
      profile_);
}

}  // namespace teleop::core
