#pragma once
// A configuration converted to the params of the supervisors each node runs and to the lockstep
// simulator's params (sim/sim_params.hpp): the one place where TeleopConfig meets them, so that a
// node and the simulation of the same file run the same numbers.

#include <teleop/config/config.hpp>
#include <teleop/core/master_safety.hpp>
#include <teleop/core/proxy_supervisor.hpp>
#include <teleop/core/slave_supervisor.hpp>
#include <teleop/sim/experiment_device.hpp>
#include <teleop/sim/sim_params.hpp>

namespace teleop::config {

/// master_node's MasterSafety: the `master` section, force limit also within the device's.
core::MasterSafetyParams MasterSafetyParamsFor(const MasterNodeConfig& master,
                                               double device_max_force);
/// proxy_node's supervisor: engine, proxy timeouts, the master's period as nominal_dt (s).
core::ProxySupervisorParams ProxySupervisorParamsFor(const TeleopConfig& config,
                                                     double master_rate_hz);
/// slave_node's supervisor for `slave` looping at `slave_rate_hz` (its tremor filter's rate).
core::SlaveSupervisorParams SlaveSupervisorParamsFor(const TeleopConfig& config,
                                                     const SlaveConfig& slave,
                                                     double slave_rate_hz);
/// The lockstep simulator at sim.rate_hz (every node at that rate), sim.duration, every slave of
/// the file with its wall, ideal links. Not validated (LockstepSimulation does).
sim::SimParams SimParamsFor(const TeleopConfig& config);
/// The section VI experiments' device: engine, master plant, trajectory.guidance,
/// human_operator and sim.rate_hz of the file.
sim::ExperimentDevice ExperimentDeviceFor(const TeleopConfig& config);

}  // namespace teleop::config
