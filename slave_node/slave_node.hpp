#pragma once
// The slave node: one slave tool (an entry of `slaves`, chosen by --slave-id) following the proxy
// through the second virtual coupling (core::StepSlaveChannel: motion scaling about an anchor,
// tremor filter, clutch, workspace and speed limits, force limit) and the simulated slave plant
// with its environment (core::StepSlavePlant, an optional stiff wall). docs/slave.md.
//
// Real-time contract of one cycle (budget: the period, 1 ms at 1 kHz; the channel and plant
// steps take ~1 us): load the latest proxy state (try_lock), decide alive / clutched / lost,
// step the channel and the plant, publish the slave state. No allocation, no lock that can block,
// no logging in the loop: the reporter thread logs status changes counted in atomics.
//
// Inputs: rt/<ns>/teleop/proxy/state (position x_p, status, and the master's buttons forwarded by
// the proxy: bit 0 clutch); rt/<ns>/teleop/slave/command (a new motion scale, validated in the
// listener and handed over through a try-lock slot). Output: rt/<ns>/teleop/slave/state with force_on_proxy, which the
// proxy sums over its slaves into the engine's external force.

#include <teleop/config/config.hpp>
#include <teleop/dds/node_main.hpp>
#include <teleop/dds/participant.hpp>
#include <teleop/dds/slots.hpp>

#include <atomic>
#include <cstdint>
#include <memory>

namespace teleop::slave_node {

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
  core::SlaveChannelParams channel_params_;
  core::TremorFilterDesign filter_;
  std::unique_ptr<dds::Participant> participant_;
  std::unique_ptr<dds::Writer<teleop_msgs::msg::SlaveState>> state_writer_;
  std::unique_ptr<dds::Reader<teleop_msgs::msg::ProxyState>> proxy_reader_;
  std::unique_ptr<dds::Reader<teleop_msgs::msg::SlaveCommand>> command_reader_;
  dds::LatestSlot<teleop_msgs::msg::ProxyState> latest_proxy_;
  dds::LatestSlot<teleop_msgs::msg::SlaveCommand> latest_command_;
  std::uint64_t command_revision_ = 0;  // Listener thread only.
  void OnCommand(const teleop_msgs::msg::SlaveCommand& msg);

  std::atomic<std::uint8_t> status_{0};
  std::atomic<std::uint64_t> cycles_{0}, overruns_{0}, non_finite_{0}, proxy_losses_{0};
  std::atomic<std::uint64_t> position_limited_{0}, speed_limited_{0}, force_limited_{0};
};

}  // namespace teleop::slave_node
