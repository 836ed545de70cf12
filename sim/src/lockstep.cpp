#include <teleop/sim/lockstep.hpp>

namespace teleop::sim {

LockstepSimulation::LockstepSimulation(const config::TeleopConfig& config,
                                       std::shared_ptr<const core::GuidanceField> field)
    : config_(config),
      field_(std::move(field)),
      operator_(config.op, field_),
      selection_(config.fixture),
      period_(1.0 / config.sim.rate_hz) {
  plant_.position = config.initial_master_position;
}

SimSample LockstepSimulation::Step() noexcept {
  SimSample sample;
  sample.time = static_cast<double>(tick_) * period_;
  core::EngineInput input;
  input.master_position = plant_.position;
  input.master_velocity = plant_.velocity;
  input.dt = period_;
  sample.engine = core::StepEngine(config_.engine, *field_, selection_, engine_, input);
  sample.hand_force = operator_.HandForce({sample.time, plant_.position, plant_.velocity});
  sample.master_position = plant_.position;
  sample.master_velocity = plant_.velocity;
  sample.proxy_position = engine_.proxy_position;
  sample.proxy_velocity = engine_.proxy_velocity;
  sample.coupling_force = sample.engine.force_on_master;
  core::StepMasterPlant(config_.master_plant, plant_, sample.coupling_force + sample.hand_force,
                        period_);
  ++tick_;
  return sample;
}

}  // namespace teleop::sim
