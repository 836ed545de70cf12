#include <teleop/core/slave.hpp>

#include <teleop/core/constants.hpp>

#include <algorithm>
#include <cmath>
#include <complex>

namespace teleop::core {
namespace {
using teleop::core::kPi;

bool FiniteVec(const Vec3& v) { return v.allFinite(); }

// RBJ cookbook low-pass and notch, bilinear transform with pre-warping.
Biquad LowPass(double cutoff, double q, double rate) {
  const double w0 = 2 * kPi * cutoff / rate;
  const double alpha = std::sin(w0) / (2 * q);
  const double c = std::cos(w0);
  const double a0 = 1 + alpha;
  Biquad b;
  b.b0 = (1 - c) / 2 / a0;
  b.b1 = (1 - c) / a0;
  b.b2 = (1 - c) / 2 / a0;
  b.a1 = -2 * c / a0;
  b.a2 = (1 - alpha) / a0;
  return b;
}

Biquad Notch(double centre, double bandwidth, double rate) {
  const double w0 = 2 * kPi * centre / rate;
  const double alpha = std::sin(w0) / (2 * (centre / bandwidth));
  const double c = std::cos(w0);
  const double a0 = 1 + alpha;
  Biquad b;
  b.b0 = 1 / a0;
  b.b1 = -2 * c / a0;
  b.b2 = 1 / a0;
  b.a1 = -2 * c / a0;
  b.a2 = (1 - alpha) / a0;
  return b;
}
}  // namespace

ProblemList SlaveCouplingParams::Validate() const {
  ProblemList p;
  p.Require(std::isfinite(stiffness) && stiffness > 0, "stiffness", "a finite K_2 > 0 in N/m",
            stiffness);
  p.Require(std::isfinite(damping) && damping >= 0, "damping", "a finite B_2 >= 0 in N s/m",
            damping);
  p.Require(std::isfinite(force_scale) && force_scale > 0, "force_scale", "a finite value > 0",
            force_scale);
  return p;
}

ProblemList MotionScalingParams::Validate() const {
  ProblemList p;
  p.Require(FiniteVec(scale) && scale.minCoeff() > 0, "scale",
            "finite factors > 0 per axis (0.2: microsurgery, 1: 1:1)", FormatVector(scale));
  return p;
}

ProblemList TremorFilterParams::Validate() const {
  ProblemList p;
  p.Require(std::isfinite(sample_rate) && sample_rate > 0, "sample_rate", "a rate > 0 Hz",
            sample_rate);
  p.Require(
      std::isfinite(lowpass_cutoff) && lowpass_cutoff > 0 && lowpass_cutoff < 0.45 * sample_rate,
      "lowpass_cutoff",
      "a frequency in (0, " + FormatNumber(0.45 * sample_rate) +
          ") Hz (below 0.45 of the sample rate)",
      lowpass_cutoff);
  p.Require(lowpass_order == 2 || lowpass_order == 4, "lowpass_order", "2 or 4",
            std::to_string(lowpass_order));
  p.Require(std::isfinite(notch_frequency) && notch_frequency >= 0 &&
                notch_frequency < 0.45 * sample_rate,
            "notch_frequency",
            "0 (no notch) or a frequency below " + FormatNumber(0.45 * sample_rate) +
                " Hz (0.45 of the sample rate)",
            notch_frequency);
  p.Require(std::isfinite(notch_bandwidth) && notch_bandwidth > 0, "notch_bandwidth",
            "a bandwidth > 0 Hz", notch_bandwidth);
  return p;
}

ProblemList SlaveLimitsParams::Validate() const {
  ProblemList p;
  p.Require(FiniteVec(box_min), "box_min", "finite coordinates in m", FormatVector(box_min));
  p.Require(FiniteVec(box_max) && (box_max - box_min).minCoeff() > 0, "box_max",
            "finite coordinates above box_min = " + FormatVector(box_min), FormatVector(box_max));
  p.Require(std::isfinite(max_speed) && max_speed > 0, "max_speed", "a speed > 0 m/s", max_speed);
  p.Require(std::isfinite(max_force) && max_force > 0, "max_force", "a force > 0 N", max_force);
  return p;
}

ProblemList SlaveChannelParams::Validate() const {
  ProblemList p;
  p.Append("coupling", coupling.Validate());
  p.Append("scaling", scaling.Validate());
  p.Append("tremor", tremor.Validate());
  p.Append("limits", limits.Validate());
  return p;
}

ProblemList WallParams::Validate() const {
  ProblemList p;
  p.Require(FiniteVec(point), "point", "finite coordinates in m", FormatVector(point));
  p.Require(FiniteVec(normal) && std::abs(normal.norm() - 1.0) < 1e-6, "normal", "a unit vector",
            FormatVector(normal));
  p.Require(std::isfinite(stiffness) && stiffness > 0, "stiffness", "a stiffness > 0 N/m",
            stiffness);
  p.Require(std::isfinite(damping) && damping >= 0, "damping", "a damping >= 0 N s/m", damping);
  return p;
}

ProblemList SlavePlantParams::Validate() const {
  ProblemList p;
  p.Require(std::isfinite(mass) && mass > 0, "mass", "a mass > 0 kg", mass);
  p.Require(std::isfinite(damping) && damping >= 0, "damping", "a damping >= 0 N s/m", damping);
  p.Require(substeps >= 1 && substeps <= 1000, "substeps", "an integer in [1, 1000]",
            std::to_string(substeps));
  return p;
}

void Biquad::Response(double frequency, double sample_rate, double& magnitude,
                      double& phase) const {
  const std::complex<double> z = std::polar(1.0, -2 * kPi * frequency / sample_rate);  // z^-1
  const std::complex<double> h = (b0 + b1 * z + b2 * z * z) / (1.0 + a1 * z + a2 * z * z);
  magnitude = std::abs(h);
  phase = std::arg(h);
}

double TremorFilterDesign::Magnitude(double frequency) const {
  double total = 1.0;
  for (int i = 0; i < count; ++i) {
    double m, p;
    sections[i].Response(frequency, sample_rate, m, p);
    total *= m;
  }
  return total;
}

double TremorFilterDesign::DirectGain() const {
  double gain = 1.0;
  for (int i = 0; i < count; ++i) gain *= sections[i].b0;
  return gain;
}

Vec3 ChannelPortStiffness(const SlaveChannelParams& params, const TremorFilterDesign& filter,
                          const Vec3& scale) noexcept {
  const SlaveCouplingParams& c = params.coupling;
  return (c.force_scale * std::abs(filter.DirectGain()) * c.stiffness) * scale.cwiseAbs();
}

double TremorFilterDesign::Delay(double frequency) const {
  double phase = 0.0;
  for (int i = 0; i < count; ++i) {
    double m, p;
    sections[i].Response(frequency, sample_rate, m, p);
    phase += p;
  }
  return -phase / (2 * kPi * frequency);
}

TremorFilterDesign DesignTremorFilter(const TremorFilterParams& params) {
  params.Validate().ThrowIfAny();
  TremorFilterDesign design;
  design.sample_rate = params.sample_rate;
  if (!params.enabled) return design;
  if (params.lowpass_order == 2) {
    design.sections[design.count++] =
        LowPass(params.lowpass_cutoff, std::sqrt(0.5), params.sample_rate);
  } else {
    // Fourth-order Butterworth: Q = 1 / (2 cos(pi/8)), 1 / (2 cos(3 pi/8)).
    design.sections[design.count++] =
        LowPass(params.lowpass_cutoff, 0.5 / std::cos(kPi / 8), params.sample_rate);
    design.sections[design.count++] =
        LowPass(params.lowpass_cutoff, 0.5 / std::cos(3 * kPi / 8), params.sample_rate);
  }
  if (params.notch_frequency > 0) {
    design.sections[design.count++] =
        Notch(params.notch_frequency, params.notch_bandwidth, params.sample_rate);
  }
  return design;
}

Vec3 FilterSample(const TremorFilterDesign& design, TremorFilterState& state,
                  const Vec3& input) noexcept {
  if (!state.initialised) {
    for (int i = 0; i < design.count; ++i) {  // Steady state on the first input (DC gain 1).
      const Biquad& b = design.sections[i];
      state.s2[i] = (b.b2 - b.a2) * input;
      state.s1[i] = (b.b1 - b.a1) * input + state.s2[i];
    }
    state.initialised = true;
  }
  Vec3 x = input;
  for (int i = 0; i < design.count; ++i) {
    const Biquad& b = design.sections[i];
    const Vec3 y = b.b0 * x + state.s1[i];
    state.s1[i] = b.b1 * x - b.a1 * y + state.s2[i];
    state.s2[i] = b.b2 * x - b.a2 * y;
    x = y;
  }
  return x;
}

SlaveChannelOutput StepSlaveChannel(const SlaveChannelParams& params,
                                    const TremorFilterDesign& filter, const Vec3& scale,
                                    SlaveChannelState& state,
                                    const SlaveChannelInput& input) noexcept {
  SlaveChannelOutput out;
  const bool inputs_finite = input.proxy_position.allFinite() && input.slave_position.allFinite() &&
                             input.slave_velocity.allFinite();
  const bool hold = !input.proxy_alive || input.clutch || !inputs_finite;
  if (!state.target_valid) {
    state.target = input.slave_position;
    state.target_velocity.setZero();
    state.target_valid = true;
  }
  const bool rescaled = scale != state.scale;
  if (!hold && (!state.anchored || state.was_holding || rescaled)) {
    // (Re-)take the anchor where things are now, so nothing jumps.
    state.anchor_proxy = input.proxy_position;
    state.anchor_slave = state.target;
    state.scale = scale;
    state.anchored = true;
    state.filter.initialised = false;
  }
  state.was_holding = hold;
  out.holding = hold;
  Vec3 target = state.target;
  if (!hold) {
    const Vec3 scaled =
        state.anchor_slave + scale.cwiseProduct(input.proxy_position - state.anchor_proxy);
    target = FilterSample(filter, state.filter, scaled);
    // Speed limit of the target, then the workspace box.
    const Vec3 step = target - state.target;
    const double max_step = params.limits.max_speed * input.dt;
    if (step.norm() > max_step) {
      target = state.target + step * (max_step / step.norm());
      out.speed_limited = true;
    }
    const Vec3 boxed = target.cwiseMax(params.limits.box_min).cwiseMin(params.limits.box_max);
    out.position_limited = boxed != target;
    target = boxed;
  }
  state.target_velocity =
      input.dt > 0 && !hold ? Vec3((target - state.target) / input.dt) : Vec3::Zero();
  state.target = target;
  out.target = target;
  if (inputs_finite) {
    Vec3 force = params.coupling.stiffness * (target - input.slave_position) +
                 params.coupling.damping * (state.target_velocity - input.slave_velocity);
    if (force.norm() > params.limits.max_force) {
      force *= params.limits.max_force / force.norm();
      out.force_limited = true;
    }
    out.coupling_force = force;
  }
  if (!input.clutch && input.proxy_alive) {
    out.force_on_proxy = -params.coupling.force_scale * out.coupling_force;
  }
  return out;
}

Vec3 WallForce(const WallParams& wall, const Vec3& position, const Vec3& velocity) noexcept {
  if (!wall.enabled) return Vec3::Zero();
  const double depth = -wall.normal.dot(position - wall.point);
  if (depth <= 0) return Vec3::Zero();
  const double push = wall.stiffness * depth - wall.damping * wall.normal.dot(velocity);
  return std::max(0.0, push) * wall.normal;
}

void StepSlavePlant(const SlavePlantParams& params, const WallParams& wall, SlavePlantState& state,
                    const Vec3& coupling_force, double dt) noexcept {
  const double h = dt / params.substeps;
  for (int i = 0; i < params.substeps; ++i) {
    state.contact_force = WallForce(wall, state.position, state.velocity);
    const Vec3 acceleration =
        (coupling_force + state.contact_force - params.damping * state.velocity) / params.mass;
    state.velocity += h * acceleration;
    state.position += h * state.velocity;
  }
}

}  // namespace teleop::core
