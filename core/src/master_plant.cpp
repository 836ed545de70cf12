#include <teleop/core/master_plant.hpp>

#include <cmath>

namespace teleop::core {

ProblemList MasterPlantParams::Validate() const {
  ProblemList problems;
  problems.Require(std::isfinite(mass) && mass > 0.0, "mass", "a finite mass > 0 kg", mass);
  problems.Require(std::isfinite(damping) && damping >= 0.0, "damping",
                   "a finite damping >= 0 N s/m", damping);
  return problems;
}

void StepMasterPlant(const MasterPlantParams& params, MasterPlantState& state, const Vec3& force,
                     double dt) noexcept {
  if (params.damping <= 0.0) {
    const Vec3 acceleration = force / params.mass;
    state.position += state.velocity * dt + 0.5 * dt * dt * acceleration;
    state.velocity += acceleration * dt;
    return;
  }
  // M vdot = F - c v: v(t) = v_inf + (v0 - v_inf) e^{-t/tau}, tau = M / c, v_inf = F / c.
  const double rate = params.damping / params.mass;
  const double decay = std::exp(-rate * dt);
  const Vec3 terminal = force / params.damping;
  const Vec3 excess = state.velocity - terminal;
  state.position += terminal * dt + excess * (-std::expm1(-rate * dt) / rate);
  state.velocity = terminal + excess * decay;
}

}  // namespace teleop::core
