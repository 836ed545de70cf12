#pragma once
// The lockstep simulator: master, proxy and slaves stepped together in one process at a fixed
// period, deterministically, each node running the very supervisor its process runs
// (core::StepMasterSafety in master_node, core::StepProxySupervisor in proxy_node,
// core::StepSlaveSupervisor in slave_node) on plain-struct messages passed in process, ideal or
// through seeded delay lines (sim/delay_line.hpp). One period, in the nodes' take -> Step ->
// write order:
//   1. master reads its device (plant of eq. 10, buttons) and writes its state;
//   2. proxy takes the master states and slave states that arrived, steps, writes its command
//      and its state;
//   3. each slave takes its scale commands and the proxy states that arrived, steps, advances
//      its plant (the wall), writes its state;
//   4. master takes the commands that arrived (pre-filtered as its DDS callback does), steps its
//      safety, renders the force; the device then advances under it and the hand.
// Each node stamps and receives in its own clock (SimParams' clock offsets), with the echoes of the
// nodes' four-timestamp clock exchanges (docs/dds.md "Clocks").
// As in the simulated device, the device holds still and the hand rests until the master first
// adopts a command source (the loop closes); the constructor runs that start-up, and the
// operator's time 0 is the period in which it happened.

#include <teleop/core/engine.hpp>
#include <teleop/core/master_plant.hpp>
#include <teleop/core/master_safety.hpp>
#include <teleop/core/proxy_supervisor.hpp>
#include <teleop/core/slave_supervisor.hpp>
#include <teleop/sim/delay_line.hpp>
#include <teleop/sim/operator.hpp>
#include <teleop/sim/sim_params.hpp>

#include <array>
#include <memory>
#include <optional>
#include <vector>

namespace teleop::sim {

/// One row of a simulation trace, at time `time`, before the master's device advances.
struct SimSample {
  double time = 0.0;                                ///< Operator time, s.
  core::Vec3 master_position = core::Vec3::Zero();  ///< x_m, m.
  core::Vec3 master_velocity = core::Vec3::Zero();  ///< xdot_m, m/s.
  core::Vec3 proxy_position = core::Vec3::Zero();   ///< x_p, m.
  core::Vec3 proxy_velocity = core::Vec3::Zero();   ///< xdot_p, m/s.
  core::Vec3 hand_force = core::Vec3::Zero();       ///< f_h, N.
  /// The force rendered on the master (MasterSafety's output: limited, faded, ramped), N.
  core::Vec3 coupling_force = core::Vec3::Zero();
  core::EngineOutput engine;  ///< The proxy's last engine step.
  core::MasterSafetyStatus master_status = core::MasterSafetyStatus::kWaitingForCommand;
  bool saturated = false;  ///< The master clipped the command to its force limit.
  core::ProxyTracking tracking = core::ProxyTracking::kWaitingForMaster;
  std::uint32_t buttons = 0;  ///< The master's buttons (bit 0: clutch).
};

/// A slave's state after the period (what slave_node writes as SlaveState).
struct SimSlaveSample {
  core::Vec3 position = core::Vec3::Zero();       ///< m.
  core::Vec3 velocity = core::Vec3::Zero();       ///< m/s.
  core::Vec3 contact_force = core::Vec3::Zero();  ///< Of the wall, N.
  core::SlaveSupervisorOutput out;                ///< Mode, target, forces, limits, scale.
  bool running = true;                            ///< False once stopped (StopSlave).
};

class LockstepSimulation {
 public:
  /// Throws core::ParameterError for invalid parameters (or an operator that cannot run on this
  /// trajectory), std::runtime_error if the master never adopts a command source within 10 s.
  LockstepSimulation(const SimParams& params, std::shared_ptr<const core::GuidanceField> field);
  /// One period: returns the master's row; the slaves' states are slave(i) afterwards. The first
  /// call returns the period in which the loop closed (operator time 0), which the constructor
  /// ran: until the second call, slave(i) and the states are those after it.
  SimSample Step() noexcept;

  /// A fixture command reaching the proxy (taken at its next step).
  void SetFixture(core::FixtureSelection selection) noexcept { selection_ = selection; }
  /// A scale command (SlaveCommand) reaching every slave it addresses at its next step.
  void SendScaleCommand(const core::ScaleCommand& command) noexcept;
  /// Slave `index` stops (its process is killed or stalled): no step, no state sent, until
  /// ResumeSlave (a stalled process resumes with its backlog; a killed one never does).
  void StopSlave(int index) noexcept;
  void ResumeSlave(int index) noexcept;

  double period() const noexcept { return params_.period; }
  double time() const noexcept;  ///< Operator time of the next Step, s.
  int slave_count() const noexcept { return static_cast<int>(slaves_.size()); }
  const SimSlaveSample& slave(int index) const { return slaves_.at(index).sample; }
  const core::SlaveSupervisorState& slave_supervisor(int index) const {
    return slaves_.at(index).supervisor;
  }
  const core::ProxySupervisorState& proxy() const noexcept { return proxy_; }
  const core::MasterSafetyState& master_safety() const noexcept { return safety_; }
  /// The master's side of the master-proxy channel (its link, monitor and controller counts).
  const core::MasterPassivityState& master_passivity() const noexcept { return master_passivity_; }
  /// Periods run before the loop closed (the master's adoption of the proxy's commands).
  long startup_periods() const noexcept { return engaged_tick_; }

 private:
  /// A one-way link: ideal (delivered at the receiver's next take) or a DelayLine.
  template <typename Message>
  class Link {
   public:
    /// `seed_offset` is added to the link's seed (one link per slave, each its own draws).
    Link(const SimLink& link, std::uint64_t seed_offset);
    void Send(double now, const Message& message);
    const std::vector<Message>& Deliver(double now);

   private:
    std::optional<DelayLine<Message>> line_;
    std::vector<Message> pending_, due_;
  };
  struct Slave {
    Slave(const SimSlaveParams& params, const SimLinks& links, int index);
    SimSlaveParams params;
    core::TremorFilterDesign filter;
    core::SlaveSupervisorState supervisor;
    core::SlavePlantState plant;
    Link<core::ProxySample> from_proxy;
    Link<core::ProxySlaveSample> to_proxy;
    std::vector<core::ScaleCommand> commands;
    std::uint32_t source_id = 0;
    bool stopped = false;
    SimSlaveSample sample;
  };

  std::int64_t NowNs() const noexcept;
  SimSample StepPeriod() noexcept;
  void StepProxy(double t, std::int64_t now) noexcept;
  void StepSlave(Slave& slave, double t, std::int64_t now) noexcept;

  SimParams params_;
  SimSample first_;  ///< Of the period in which the loop closed: the first Step returns it.
  bool first_pending_ = true;
  std::shared_ptr<const core::GuidanceField> field_;
  core::FixtureSelection selection_;
  long tick_ = 0;

  // Master node: device (plant and hand) and safety.
  ScriptedOperator operator_;
  core::MasterPlantState plant_;
  core::MasterSafetyState safety_;
  core::MasterAdmission admission_;
  bool engaged_ = false;
  long engaged_tick_ = 0;
  std::uint64_t master_seq_ = 0;
  core::MasterPassivityState master_passivity_;
  core::EnergyPacket master_packet_;  ///< Of the last master cycle: sent with the next state.
  core::ClockEstimate master_clock_;  ///< Of the last master cycle: sent with the next state.
  std::uint32_t master_clock_source_ = 0;
  /// A ForceCommand: the command and the proxy's energy packet it carries.
  struct Command {
    core::MasterCommand command;
    core::EnergyPacket energy;
  };
  std::vector<core::MasterCommand> batch_;
  std::vector<core::SourcedPacket> packets_;
  Link<core::ProxyMasterSample> master_to_proxy_;
  Link<Command> proxy_to_master_;

  // Proxy node.
  core::ProxySupervisorState proxy_;
  core::EngineWorkspace workspace_;
  std::uint64_t command_seq_ = 0, proxy_state_seq_ = 0;
  std::int64_t last_idle_publish_ns_ = 0;

  // Slave nodes.
  std::vector<Slave> slaves_;
  std::vector<core::ProxySample> arrived_;
};

}  // namespace teleop::sim
