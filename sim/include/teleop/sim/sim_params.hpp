#pragma once
// The parameters of the lockstep simulator (sim/lockstep.hpp): the core's own params of every
// node, as the nodes run them, and the scripted operator. Nothing here knows YAML: the
// configuration loader converts a configuration (config/sim_params.hpp, config::SimParamsFor).

#include <teleop/core/master_plant.hpp>
#include <teleop/core/master_safety.hpp>
#include <teleop/core/proxy_supervisor.hpp>
#include <teleop/core/slave.hpp>
#include <teleop/core/slave_supervisor.hpp>
#include <teleop/sim/delay_line.hpp>
#include <teleop/sim/operator_params.hpp>

#include <vector>

namespace teleop::sim {

/// Most slaves the lockstep simulator runs (the proxy's table holds kProxySlaveCapacity).
constexpr int kMaxSimSlaves = core::kProxySlaveCapacity;

/// One slave tool: what slave_node runs for its `slaves[]` entry.
struct SimSlaveParams {
  /// channel.tremor.sample_rate must be 1 / SimParams::period (the slave steps every period).
  core::SlaveSupervisorParams supervisor;
  core::SlavePlantParams plant;
  core::WallParams wall;
  core::Vec3 initial_position = core::Vec3::Zero();  ///< m.
  /// This slave's clock minus the link's time, s (each node its own clock: docs/dds.md "Clocks").
  double clock_offset = 0.0;
};

/// One link between two nodes. `ideal`: a message reaches its receiver at the receiver's next
/// take, within the same period where the node order allows it (master state -> proxy -> force
/// command -> master, proxy state -> slaves); a slave's state reaches the proxy at the next
/// period. Otherwise it goes through a seeded DelayLine: at least one period, maybe jittered,
/// reordered or lost.
struct SimLink {
  bool ideal = true;
  LinkParams params;  ///< When not ideal.
};

struct SimLinks {
  SimLink master_to_proxy, proxy_to_master;  ///< MasterState, ForceCommand.
  SimLink proxy_to_slave, slave_to_proxy;    ///< ProxyState, SlaveState (one link per slave).
};

struct SimParams {
  double period = 0.001;   ///< T of every node, s (lockstep).
  double duration = 10.0;  ///< s of operator time, for runs of a fixed length.
  core::MasterPlantParams master_plant;
  core::MasterSafetyParams master;    ///< What master_node runs (force_limit: the device's too).
  core::ProxySupervisorParams proxy;  ///< What proxy_node runs (nominal_dt: the master's period).
  /// The master's side of the master-proxy channel's passivity (what master_node runs after
  /// MasterSafety; its packets travel with the master state and the commands).
  core::ChannelPassivityParams master_passivity;
  core::FixtureSelection fixture;
  OperatorParams op;
  core::Vec3 initial_master_position = core::Vec3::Zero();  ///< m.
  std::vector<SimSlaveParams> slaves;  ///< Empty: no slave (the proxy sums no force).
  SimLinks links;
  /// The master's and the proxy's clocks minus the link's time, s: every stamp a node writes and
  /// every arrival it records is in its own clock, as on separate hosts (|offset| <= 1e6 s).
  double master_clock_offset = 0.0;
  double proxy_clock_offset = 0.0;
  /// Every problem, with its key ("master.watchdog_ms", "slaves[0].channel...").
  core::ProblemList Validate() const;
};

}  // namespace teleop::sim
