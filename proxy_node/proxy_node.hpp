#pragma once
// The proxy node: take -> core::StepProxySupervisor -> write. Every decision (which master is
// followed, loss and re-appearance, stalls, the slave table and its sum, the engine step) is the
// supervisor's (core/proxy_supervisor.hpp, docs/safety.md "Proxy rules"); this file only moves
// samples between DDS and the supervisor.
//
// Real-time contract per cycle (budget well under 1 ms; the supervisor's step is ~1-5 us): wait
// for master samples (10 ms at most), take every one available (at most kMaxMasterDrain) and hand
// each to the supervisor, which keeps the newest; hand it the slave samples queued by the listener
// (a preallocated ring); adopt pending fixture / trajectory updates (try_lock, no allocation);
// step; write the force command and the proxy state. No allocation, no logging, no blocking
// besides the wait: a housekeeping thread logs the counted events and frees replaced fields.
//
// Trajectories: the listener only checks the size (kMaxTrajectoryPoints) and copies the message;
// a worker thread at nice 19 converts it and builds the guidance field, so a large trajectory
// never takes CPU from the loops nor holds up the DDS receive thread.

#include <teleop/config/config.hpp>
#include <teleop/core/proxy_supervisor.hpp>
#include <teleop/dds/node_main.hpp>
#include <teleop/dds/participant.hpp>
#include <teleop/rt/slots.hpp>

#include <atomic>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <mutex>
#include <thread>

namespace teleop::proxy_node {

/// Largest trajectory accepted: polyline points (x y z triples) and samples of a sampled speed
/// profile, each. 1e6 points are 24 MB on the wire; larger ones are rejected with a message naming
/// the field, the limit and the count.
constexpr std::size_t kMaxTrajectoryPoints = 1'000'000;
/// Most master samples taken in one cycle (the reader keeps 16; a flood cannot hold the loop).
constexpr int kMaxMasterDrain = 64;

class ProxyNode {
 public:
  explicit ProxyNode(const dds::NodeContext& context);
  ~ProxyNode();
  int Run();

 private:
  struct FixtureUpdate {
    core::FixtureSelection selection;
    unsigned long long revision = 0;
  };
  struct TrajectoryUpdate {
    std::shared_ptr<const core::GuidanceField> field;
    unsigned long long revision = 0;
  };
  void OnSlaveState(const teleop_msgs::msg::SlaveState& msg);
  void OnFixtureCommand(const teleop_msgs::msg::FixtureCommand& msg);
  void OnTrajectory(const teleop_msgs::msg::Trajectory& msg);
  void BuildTrajectories();  // The worker thread.

  const dds::NodeContext& context_;
  const config::TeleopConfig& config_;
  const core::ProxySupervisorParams params_;
  std::unique_ptr<dds::Participant> participant_;
  // Trajectories (up to 24 MB) arrive on a participant of their own, so their fragments never
  // queue in front of the master's samples (one socket and receive thread per participant): a
  // 200,000-point trajectory on the main participant tripped the master's watchdog.
  std::unique_ptr<dds::Participant> bulk_participant_;
  std::unique_ptr<dds::Writer<teleop_msgs::msg::ForceCommand>> command_writer_;
  std::unique_ptr<dds::Writer<teleop_msgs::msg::ProxyState>> state_writer_;
  std::unique_ptr<dds::Reader<teleop_msgs::msg::MasterState>> master_reader_;
  std::unique_ptr<dds::Reader<teleop_msgs::msg::SlaveState>> slave_reader_;
  std::unique_ptr<dds::Reader<teleop_msgs::msg::FixtureCommand>> fixture_reader_;
  std::unique_ptr<dds::Reader<teleop_msgs::msg::Trajectory>> trajectory_reader_;

  // Listener side: the newest revisions seen (listener threads only write them).
  std::atomic<unsigned long long> fixture_revision_seen_{0};
  std::atomic<unsigned long long> trajectory_revision_seen_{0};
  rt::Mailbox<std::unique_ptr<FixtureUpdate>> fixture_mailbox_;
  rt::Mailbox<std::unique_ptr<TrajectoryUpdate>> trajectory_mailbox_;

  // Slave samples, listener -> loop, in arrival order (16 slaves at 1 kHz fill 160 in the 10 ms
  // the loop may wait without a master). Overflow is counted (ProxyState.slave_samples_dropped).
  rt::SpscRing<core::ProxySlaveSample, 1024> slave_ring_;

  // Trajectory worker: the newest message not built yet (newer ones replace it).
  std::mutex trajectory_mutex_;
  std::condition_variable trajectory_cv_;
  std::unique_ptr<teleop_msgs::msg::Trajectory> trajectory_pending_;
  bool trajectory_stop_ = false;
  std::thread trajectory_worker_;
};

}  // namespace teleop::proxy_node
