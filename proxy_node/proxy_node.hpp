#pragma once
// The proxy node: steps the fixture engine (core::StepEngine) once per master sample and answers
// with the force command; publishes the proxy state for slaves and monitors.
//
// Real-time contract per master sample (budget well under 1 ms; the engine step is ~1-5 us):
//   take the sample, validate it, detect a (re)appearing master (ResetEngine at its position),
//   adopt pending fixture / trajectory updates (try_lock, no allocation), sum the live slaves'
//   forces (kMaxSlaves try_lock slots), step the engine, write the command and the state. Trajectories are parsed and their guidance field built in the DDS
//   listener thread, never in the loop; the replaced field is freed outside the loop.

#include <teleop/config/config.hpp>
#include <teleop/dds/node_main.hpp>
#include <teleop/dds/participant.hpp>
#include <teleop/dds/slots.hpp>

#include <array>
#include <atomic>
#include <cstdint>
#include <memory>

namespace teleop::proxy_node {

class ProxyNode {
 public:
  explicit ProxyNode(const dds::NodeContext& context);
  ~ProxyNode();
  int Run();

 private:
  struct FixtureUpdate {
    core::FixtureSelection selection;
    core::EngineParams params;
    unsigned long long revision = 0;
  };
  struct TrajectoryUpdate {
    std::shared_ptr<const core::GuidanceField> field;
    unsigned long long revision = 0;
  };
  /// A slave's latest state with its arrival time (CLOCK_MONOTONIC, ns).
  struct SlaveSample {
    teleop_msgs::msg::SlaveState msg;
    std::int64_t rx_ns = 0;
  };
  void OnSlaveState(const teleop_msgs::msg::SlaveState& msg);
  void OnFixtureCommand(const teleop_msgs::msg::FixtureCommand& msg);
  void OnTrajectory(const teleop_msgs::msg::Trajectory& msg);

  const dds::NodeContext& context_;
  const config::TeleopConfig& config_;
  std::unique_ptr<dds::Participant> participant_;
  std::unique_ptr<dds::Writer<teleop_msgs::msg::ForceCommand>> command_writer_;
  std::unique_ptr<dds::Writer<teleop_msgs::msg::ProxyState>> state_writer_;
  std::unique_ptr<dds::Reader<teleop_msgs::msg::MasterState>> master_reader_;
  std::unique_ptr<dds::Reader<teleop_msgs::msg::SlaveState>> slave_reader_;
  std::unique_ptr<dds::Reader<teleop_msgs::msg::FixtureCommand>> fixture_reader_;
  std::unique_ptr<dds::Reader<teleop_msgs::msg::Trajectory>> trajectory_reader_;

  // Listener side: newest revision seen, and the current engine parameters the fixture commands
  // modify (listener thread only).
  std::atomic<unsigned long long> fixture_revision_seen_{0};
  std::atomic<unsigned long long> trajectory_revision_seen_{0};
  core::EngineParams listener_params_;
  dds::Mailbox<std::unique_ptr<FixtureUpdate>> fixture_mailbox_;
  dds::Mailbox<std::unique_ptr<TrajectoryUpdate>> trajectory_mailbox_;

  // Slaves (docs/slave.md): one slot per slave id, assigned by the listener in arrival order
  // (listener thread only: slot_ids_, slot_sources_, slot_rx_ns_, slots_used_); the loop reads
  // the slots with try_lock.
  std::array<dds::LatestSlot<SlaveSample>, config::kMaxSlaves> slave_slots_;
  std::array<std::uint32_t, config::kMaxSlaves> slot_ids_{};
  std::array<std::uint32_t, config::kMaxSlaves> slot_sources_{};  // source_id in the slot.
  std::array<std::int64_t, config::kMaxSlaves> slot_rx_ns_{};     // Its last arrival.

  int slots_used_ = 0;
  std::atomic<std::uint32_t> slaves_rejected_{0};  // Non-finite force, or table full.
  std::atomic<std::uint32_t> slave_losses_{0};
  std::atomic<std::uint32_t> slaves_active_{0};
};

}  // namespace teleop::proxy_node
