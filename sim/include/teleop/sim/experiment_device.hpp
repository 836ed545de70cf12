#pragma once
// What the section VI experiments (sim/experiments.hpp) take of a configuration: the device, the
// guidance and the simulated person. config::ExperimentDeviceFor converts a file (e.g.
// config/experiment_omni.yaml); nothing here knows YAML.

#include <teleop/core/engine.hpp>
#include <teleop/core/master_plant.hpp>
#include <teleop/core/trajectory_spec.hpp>
#include <teleop/sim/human_operator_params.hpp>

namespace teleop::sim {

struct ExperimentDevice {
  core::EngineParams engine;
  core::MasterPlantParams master_plant;
  core::GuidanceParams guidance;  ///< Of every field built for a trial (trajectory.guidance).
  HumanOperatorParams human_operator;
  double rate_hz = 1000.0;  ///< The loop's rate (sim.rate_hz), Hz.
  /// Largest force norm the device renders (master.force_limit), N: a PHANToM Omni saturates at
  /// about 3.3 N. The coupling force is clipped to it, in direction kept.
  double force_limit = 3.3;
};

}  // namespace teleop::sim
