#pragma once
// The lockstep simulator: master plant, scripted operator and the fixture engine stepped together
// in one process at a fixed rate, deterministically. The engine step is the very StepEngine that
// the proxy node runs.

#include <teleop/config/config.hpp>
#include <teleop/core/engine.hpp>
#include <teleop/core/master_plant.hpp>
#include <teleop/sim/operator.hpp>

#include <memory>

namespace teleop::sim {

/// One row of a simulation trace, at time `time`.
struct SimSample {
  double time = 0.0;                          ///< s.
  core::Vec3 master_position = core::Vec3::Zero();  ///< x_m, m.
  core::Vec3 master_velocity = core::Vec3::Zero();  ///< xdot_m, m/s.
  core::Vec3 proxy_position = core::Vec3::Zero();   ///< x_p, m.
  core::Vec3 proxy_velocity = core::Vec3::Zero();   ///< xdot_p, m/s.
  core::Vec3 hand_force = core::Vec3::Zero();       ///< f_h, N.
  core::Vec3 coupling_force = core::Vec3::Zero();   ///< f_cm (force on the master), N.
  core::EngineOutput engine;
};

class LockstepSimulation {
 public:
  /// Throws ConfigError when the operator cannot run on this trajectory.
  LockstepSimulation(const config::TeleopConfig& config,
                     std::shared_ptr<const core::GuidanceField> field);
  /// Computes the sample at the current time, then advances the plant by one period.
  SimSample Step() noexcept;
  void SetFixture(core::FixtureSelection selection) { selection_ = selection; }
  double period() const { return period_; }

 private:
  config::TeleopConfig config_;
  std::shared_ptr<const core::GuidanceField> field_;
  ScriptedOperator operator_;
  core::FixtureSelection selection_;
  core::MasterPlantState plant_;
  core::EngineState engine_;
  double period_;
  long tick_ = 0;
};

}  // namespace teleop::sim
