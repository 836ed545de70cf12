#pragma once
// The slave node: one slave tool (an entry of `slaves`, chosen by --slave-id) following the proxy
// through core::StepSlaveSupervisor (proxy lock, loss, clutch, run-time scale, force ramp; it
// steps core::StepSlaveChannel: motion scaling about an anchor, tremor filter, limits) and the
// simulated slave plant with its environment (core::StepSlavePlant, an optional stiff wall).
// docs/slave.md; the rules: docs/safety.md, "Slave rules".
//
// Real-time contract of one cycle (budget: the period, 1 ms at 1 kHz; supervisor and plant take
// ~1 us): take (the newest proxy state of the locked source and of any other, the queued scale
// commands; try-lock slots and a ring), Step the supervisor, step the plant, write the slave
// state. No allocation, no lock that can block, no logging in the loop: the reporter thread logs
// what the loop counted in atomics and the command verdicts it queued.
//
// Listeners only store: a ProxyState, stamped with its arrival time, into the slot of the source
// the loop is locked to or into the slot for any other source (so a flood of a foreign source
// can overwrite only its own slot); a SlaveCommand into a ring. Every decision is the
// supervisor's.
//
// Inputs: rt/<ns>/teleop/proxy/state (position x_p, status, and the master's buttons forwarded by
// the proxy: bit 0 clutch); rt/<ns>/teleop/slave/command (a new motion scale). Output:
// rt/<ns>/teleop/slave/state with force_on_proxy, which the proxy sums over its slaves into the
// engine's external force.

#include <teleop/config/config.hpp>
#include <teleop/core/slave_supervisor.hpp>
#include <teleop/dds/node_main.hpp>
#include <teleop/dds/participant.hpp>
#include <teleop/rt/slots.hpp>

#include <atomic>
#include <cstdint>
#include <memory>

namespace teleop::slave_node {

/// A proxy state as the listener stored it: the message and its arrival, CLOCK_MONOTONIC ns.
struct ReceivedProxyState {
  teleop_msgs::msg::ProxyState msg;
  std::int64_t arrival_ns = 0;
};

/// What the loop decided about one scale command, for the reporter to log.
struct CommandReport {
  std::uint64_t revision = 0;
  core::Vec3 scale = core::Vec3::Ones();
  core::ScaleCommandVerdict verdict = core::ScaleCommandVerdict::kAccepted;
};

class SlaveNode {
 public:
  /// Throws config::ConfigError when the entry's channel cannot be built (invalid filter).
  explicit SlaveNode(const dds::NodeContext& context);
  ~SlaveNode();
  int Run();

 private:
  const dds::NodeContext& context_;
  const config::TeleopConfig& config_;
  const config::SlaveConfig& slave_;
  core::SlaveSupervisorParams params_;
  core::TremorFilterDesign filter_;
  std::unique_ptr<dds::Participant> participant_;
  std::unique_ptr<dds::Writer<teleop_msgs::msg::SlaveState>> state_writer_;
  std::unique_ptr<dds::Reader<teleop_msgs::msg::ProxyState>> proxy_reader_;
  std::unique_ptr<dds::Reader<teleop_msgs::msg::SlaveCommand>> command_reader_;
  std::atomic<std::uint32_t> locked_source_{0};      ///< Written by the loop, read by the listener.
  rt::LatestSlot<ReceivedProxyState> locked_proxy_;  ///< Newest sample of the locked source.
  rt::LatestSlot<ReceivedProxyState> other_proxy_;   ///< Newest sample of any other source.
  rt::SpscRing<teleop_msgs::msg::SlaveCommand, 32> commands_;
  rt::SpscRing<CommandReport, 32> command_reports_;  ///< Loop -> reporter.

  std::atomic<std::uint8_t> status_{0};
  std::atomic<std::uint32_t> proxy_source_{0};
  std::atomic<std::uint64_t> cycles_{0}, overruns_{0}, non_finite_{0}, proxy_losses_{0};
  std::atomic<std::uint64_t> foreign_{0}, out_of_order_{0}, adoptions_{0};
  std::atomic<std::uint64_t> position_limited_{0}, speed_limited_{0}, force_limited_{0};
  std::atomic<bool> passivity_alarm_{false};
};

}  // namespace teleop::slave_node
