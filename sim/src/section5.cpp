#include <teleop/sim/section5.hpp>

#include <teleop/recording/trajectory.hpp>

#include <cmath>

namespace teleop::sim {

double ActiveStepVelocity(double mass, double stiffness, double rate, double force, double time) {
  // V(s) = (F/m) (s + a) / (s (s^2 + a s + w^2)) = (F/m) [A/s + (B s + C)/(s^2 + a s + w^2)],
  // A = a / w^2, B = -A, C = 1 - a A.
  const double omega2 = stiffness / mass;
  const double a = rate;
  const double A = a / omega2;
  const double B = -A;
  const double C = 1.0 - a * A;
  const double sigma = 0.5 * a;
  const double damped2 = omega2 - sigma * sigma;
  double transient;
  if (damped2 > 0.0) {
    const double wd = std::sqrt(damped2);
    transient = std::exp(-sigma * time) *
                (B * std::cos(wd * time) + (C - B * sigma) / wd * std::sin(wd * time));
  } else if (damped2 < 0.0) {
    const double k = std::sqrt(-damped2);
    transient = std::exp(-sigma * time) *
                (B * std::cosh(k * time) + (C - B * sigma) / k * std::sinh(k * time));
  } else {
    transient = std::exp(-sigma * time) * (B + (C - B * sigma) * time);
  }
  return force / mass * (A + transient);
}

double ActiveRate(const core::EngineParams& params) {
  return core::ActiveLaw(params.coupling, params.active, params.admittance.velocity_scale, true,
                         0.0)
      .rate_along;
}

SimParams Section5Params(SimParams base, core::FixtureSelection fixture, double duration,
                         double release_at) {
  base.fixture = fixture;
  base.duration = duration;
  base.op.type = "step";
  base.op.release_at = release_at;
  base.initial_master_position = core::Vec3::Zero();
  base.slaves.clear();
  base.master.adoption_ms = 0.0;
  base.master.resume_ramp_ms = 0.0;
  base.links = SimLinks{};
  // The paper's model has no passivity layer: its controllers stay off (the observers still
  // run); passivity under delay is the delayed run's and the delay tests' subject.
  base.proxy.passivity.controller.enabled = false;
  base.master_passivity.controller.enabled = false;
  return base;
}

std::vector<SimSample> RunSimulation(const SimParams& params,
                                     std::shared_ptr<const core::GuidanceField> field) {
  LockstepSimulation simulation(params, std::move(field));
  const long steps = std::lround(params.duration / params.period);
  std::vector<SimSample> samples;
  samples.reserve(static_cast<std::size_t>(steps) + 1);
  for (long i = 0; i <= steps; ++i) samples.push_back(simulation.Step());
  return samples;
}

double PassiveSpeedPerForce(const core::EngineParams& params, double k_S, double angle) {
  const double along = std::cos(angle);
  const double across = std::sin(angle);
  const core::ProxyLaw law = core::PassiveLaw(params.coupling, params.passive, k_S, along >= 0.0);
  // xdot = (rate / K_r) f per component (the proxy law is xdot = rate e, f = K_r e).
  const double k = params.coupling.stiffness;
  return std::hypot(law.rate_along / k * along, law.rate_across / k * across);
}

}  // namespace teleop::sim
