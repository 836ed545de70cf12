#include <teleop/core/fixtures.hpp>

#include <algorithm>
#include <cmath>

namespace teleop::core {

std::string_view ToString(FixtureKind kind) {
  switch (kind) {
    case FixtureKind::kFreehand:
      return "freehand";
    case FixtureKind::kDirectActive:
      return "direct_active";
    case FixtureKind::kActive:
      return "active";
    case FixtureKind::kPassive:
      return "passive";
  }
  return "unknown";
}

bool ParseFixtureKind(std::string_view name, FixtureKind& kind) {
  for (FixtureKind candidate : {FixtureKind::kFreehand, FixtureKind::kDirectActive,
                                FixtureKind::kActive, FixtureKind::kPassive}) {
    if (name == ToString(candidate)) {
      kind = candidate;
      return true;
    }
  }
  return false;
}

ProblemList CouplingParams::Validate() const {
  ProblemList problems;
  problems.Require(std::isfinite(stiffness) && stiffness > 0.0, "stiffness",
                   "a finite K_r > 0 in N/m", stiffness);
  problems.Require(std::isfinite(damping) && damping >= 0.0, "damping", "a finite b >= 0 in N s/m",
                   damping);
  return problems;
}

ProblemList AdmittanceParams::Validate() const {
  ProblemList problems;
  problems.Require(std::isfinite(velocity_scale) && velocity_scale > 0.0, "velocity_scale",
                   "a finite k_sv > 0 in m/(N s)", velocity_scale);
  problems.Require(std::isfinite(k_p) && k_p >= 0.0, "k_p", "a finite k_p >= 0 in s/m", k_p);
  problems.Require(
      std::isfinite(min_speed_factor) && min_speed_factor > 0.0 && min_speed_factor <= 1.0,
      "min_speed_factor", "a value in (0, 1]", min_speed_factor);
  problems.Require(std::isfinite(max_speed_factor) && max_speed_factor >= 1.0, "max_speed_factor",
                   "a finite value >= 1", max_speed_factor);
  problems.Require(std::isfinite(speed_filter_cutoff) && speed_filter_cutoff >= 0.0,
                   "speed_filter_cutoff", "a finite frequency >= 0 Hz (0: no filter)",
                   speed_filter_cutoff);
  return problems;
}

ProblemList ActiveParams::Validate() const {
  ProblemList problems;
  problems.Require(std::isfinite(velocity_gain) && velocity_gain >= 0.0, "velocity_gain",
                   "a finite k_pf >= 0 in N s/m", velocity_gain);
  problems.Require(std::isfinite(direction_force) && direction_force >= 0.0, "direction_force",
                   "a finite force >= 0 in N", direction_force);
  return problems;
}

ProblemList PassiveParams::Validate() const {
  ProblemList problems;
  problems.Require(std::isfinite(preferred_gain) && preferred_gain > 0.0, "preferred_gain",
                   "a finite k_delta > 0", preferred_gain);
  problems.Require(std::isfinite(attenuation) && attenuation > 0.0 && attenuation <= 1.0,
                   "attenuation", "k_tau in (0, 1]", attenuation);
  return problems;
}

double SpeedGain(const AdmittanceParams& params, bool speed_guidance, double desired_speed,
                 double proxy_speed) {
  if (!speed_guidance) return params.velocity_scale;
  // exp overflows to +inf or underflows to 0 for huge errors; the clamp then bounds it (IEEE
  // arithmetic, no trap), which saves two logarithms per step.
  const double factor = std::clamp(std::exp(params.k_p * (desired_speed - proxy_speed)),
                                   params.min_speed_factor, params.max_speed_factor);
  return params.velocity_scale * factor;  // eq. 22
}

namespace {
// Rate of the coupling error under admittance g with the coupling damping b: xdot = g (K_r e -
// b xdot)  =>  xdot = [g K_r / (1 + g b)] e.
double CouplingRate(const CouplingParams& coupling, double admittance) {
  return admittance * coupling.stiffness / (1.0 + admittance * coupling.damping);
}
}  // namespace

ProxyLaw FreehandLaw(const CouplingParams& coupling, double velocity_scale) {
  const double rate = CouplingRate(coupling, velocity_scale);
  return {rate, rate, 0.0};
}

ProxyLaw ActiveLaw(const CouplingParams& coupling, const ActiveParams& active, double k_s,
                   bool speed_guidance, double desired_speed) {
  ProxyLaw law;
  law.rate_across = CouplingRate(coupling, k_s);
  if (speed_guidance) {
    // Along delta_d: xdot = k_S (K_r e - b xdot + k_pf (v_d - xdot))  (eq. 14-15 with eq. 8).
    const double denominator = 1.0 + k_s * (coupling.damping + active.velocity_gain);
    law.rate_along = k_s * coupling.stiffness / denominator;
    law.drift_along = k_s * active.velocity_gain * desired_speed / denominator;
  } else {
    // f_dir = direction_force delta_d.
    law.rate_along = law.rate_across;
    law.drift_along = k_s * active.direction_force / (1.0 + k_s * coupling.damping);
  }
  return law;
}

ProxyLaw PassiveLaw(const CouplingParams& coupling, const PassiveParams& passive, double k_s,
                    bool forward) {
  const double across = k_s * passive.preferred_gain * passive.attenuation;  // eq. 19, 21
  const double along = forward ? k_s * passive.preferred_gain : across;      // eq. 18 / 21
  return {CouplingRate(coupling, along), CouplingRate(coupling, across), 0.0};
}

double ClosedFraction(double rate, double dt) { return -std::expm1(-rate * dt); }

double ClosedFractionCache::Get(double rate_value, double dt_value) noexcept {
  for (int i = 0; i < 2; ++i) {
    if (rate[i] == rate_value && dt[i] == dt_value) return closed[i];
  }
  const int slot = next;
  next = 1 - next;
  rate[slot] = rate_value;
  dt[slot] = dt_value;
  closed[slot] = ClosedFraction(rate_value, dt_value);
  return closed[slot];
}

namespace {
// AdvanceProxy with `closed(rate)` giving ClosedFraction(rate, dt).
template <class Closed>
Vec3 Advance(const ProxyLaw& law, const Vec3& direction, const Vec3& x_master, const Vec3& x_proxy,
             double dt, Closed&& closed) {
  const Vec3 error = x_master - x_proxy;
  const double closed_across = closed(law.rate_across);
  if (direction.squaredNorm() < 0.25) return x_proxy + closed_across * error;
  const double error_along = direction.dot(error);
  const Vec3 error_across = error - error_along * direction;
  // de/dt = -(rate e + drift): e(t) = (e0 + drift/rate) e^{-rate t} - drift/rate.
  double advance_along;
  if (law.rate_along > 0.0) {
    advance_along = (error_along + law.drift_along / law.rate_along) * closed(law.rate_along);
  } else {
    advance_along = law.drift_along * dt;
  }
  return x_proxy + advance_along * direction + closed_across * error_across;
}
}  // namespace

Vec3 AdvanceProxy(const ProxyLaw& law, const Vec3& direction, const Vec3& x_master,
                  const Vec3& x_proxy, double dt) {
  return Advance(law, direction, x_master, x_proxy, dt,
                 [dt](double rate) { return ClosedFraction(rate, dt); });
}

Vec3 AdvanceProxy(const ProxyLaw& law, const Vec3& direction, const Vec3& x_master,
                  const Vec3& x_proxy, double dt, ClosedFractionCache& cache) {
  return Advance(law, direction, x_master, x_proxy, dt,
                 [dt, &cache](double rate) { return cache.Get(rate, dt); });
}

}  // namespace teleop::core
