#pragma once
// The master node: a haptic device (device/: simulated, replay or a plugin, chosen by
// master.device) run at master.rate_hz on absolute deadlines. Run() is take -> Step -> write:
// read the device, take the commands that arrived, step MasterSafety (core/master_safety.hpp:
// every decision about commands), then the master's side of the passivity layer
// (core::StepMasterPassivity: observer, impedance-type controller, instability alarm), write the
// force to the device, publish MasterState with the master's energy packet.
//
// Real-time contract of one cycle (budget: the period, 1 ms at 1 kHz; measured use ~20 us):
// nothing in the cycle allocates, locks a contended mutex or logs; events are counted in atomics
// and logged by the reporter thread. The DDS callback pre-filters commands (non-finite, stale,
// foreign source) before they take ring space, so a flood cannot crowd out the live source.
// With the simulated device only, the pointer of `teleop view` (OperatorInput) may take the
// scripted hand's place: the callback copies it into a LatestSlot, the loop hands it to the
// device before each Read (sim/pointer_hand.hpp decides, docs/view.md).
// Measurement (--stats-json) is an optional LoopProbe (teleop/rt/loop_probe.hpp), null when off.

#include <teleop/rt/loop_probe.hpp>

#include <teleop/config/config.hpp>
#include <teleop/core/master_safety.hpp>
#include <teleop/core/passivity.hpp>
#include <teleop/dds/node_main.hpp>
#include <teleop/dds/participant.hpp>
#include <teleop/device/device.hpp>
#include <teleop/device/simulated_device.hpp>
#include <teleop/rt/slots.hpp>

#include <array>
#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace teleop::master_node {

/// Measurement for `teleop bench` (master_node --stats-json FILE): after the loop closes and
/// `warmup_cycles` more, `cycles` cycles are measured, answers are awaited for `drain_cycles`,
/// then the loop ends and the report is written. Empty `json_path`: off.
using StatsOptions = bench::ProbeOptions;

/// Takes the benchmark options (--stats-json FILE, --stats-cycles N, --stats-warmup N,
/// --stats-drain N; not part of the common node command line) out of `args`. Returns false with
/// a message on stderr, prefixed by `program`, for a missing or malformed value.
bool TakeStatsOptions(std::vector<char*>& args, StatsOptions& stats, const char* program);

/// MasterSafety's parameters from the configuration, the force limit capped by the device's.
/// Throws config::ConfigError naming the key.
core::MasterSafetyParams SafetyParams(const config::MasterNodeConfig& master,
                                      double device_max_force);

class MasterNode {
 public:
  explicit MasterNode(const dds::NodeContext& context, StatsOptions stats = {});
  ~MasterNode();
  /// Runs the loop until the context says stop. Returns the exit code.
  int Run();

 private:
  struct Counters {
    std::atomic<std::uint64_t> cycles{0}, overruns{0}, accepted{0};
    std::atomic<std::uint32_t> non_finite{0}, out_of_order{0}, stale{0}, foreign{0}, seq_jumps{0};
    std::atomic<std::uint32_t> watchdog_trips{0}, saturations{0}, device_errors{0};
    std::atomic<std::uint8_t> status{0};
    std::atomic<bool> passivity_alarm{false};
    std::atomic<std::uint32_t> passivity_alarms{0}, energy_epochs{0};
    std::atomic<std::uint32_t> source{0}, candidate{0};
    // Dropped by the DDS callback's pre-filter (added to the published counters).
    std::atomic<std::uint32_t> pre_non_finite{0}, pre_stale{0}, pre_foreign{0};
    std::atomic<std::uint8_t> pointer{0};  // sim::PointerVerdict at the last Read.
  };
  /// A force command with its arrival time (CLOCK_MONOTONIC ns, stamped in the DDS callback).
  struct ArrivedCommand {
    teleop_msgs::msg::ForceCommand cmd;
    std::int64_t rx_ns = 0;
  };
  static constexpr std::size_t kRing = 64;
  /// Stamps of this master's last published states, by seq % kEchoes (about 1 s at 1 kHz).
  static constexpr std::size_t kEchoes = 1024;
  void OnCommand(const teleop_msgs::msg::ForceCommand& cmd) noexcept;
  void OnOperatorInput(const teleop_msgs::msg::OperatorInput& input) noexcept;
  void PublishAdmission(const core::MasterAdmission& admission) noexcept;
  void Report(bool final_report);

  const dds::NodeContext& context_;
  const config::TeleopConfig& config_;
  std::unique_ptr<device::Device> device_;
  core::MasterSafetyParams safety_params_;
  core::ChannelPassivityParams passivity_params_;
  std::unique_ptr<dds::Participant> participant_;
  std::unique_ptr<dds::Writer<teleop_msgs::msg::MasterState>> state_writer_;
  std::unique_ptr<dds::Reader<teleop_msgs::msg::ForceCommand>> command_reader_;
  // Null unless master.device is simulated (never a plugin or replay device).
  device::SimulatedDevice* simulated_ = nullptr;
  std::unique_ptr<dds::Reader<teleop_msgs::msg::OperatorInput>> pointer_reader_;
  rt::LatestSlot<sim::PointerSample> pointer_slot_;
  rt::SpscRing<ArrivedCommand, kRing> commands_;
  // Who the callback admits (core::MasterAdmission, written by the loop): ids and flags.
  std::atomic<std::uint64_t> admitted_ids_{0};
  // A command must answer one of these states (master_seq, master_stamp_ns): commands computed
  // for another master on the same topic (a second master_node) are not rendered here.
  std::array<std::atomic<std::int64_t>, kEchoes> published_stamps_{};
  std::atomic<std::uint64_t> published_seq_{0};
  std::atomic<std::uint8_t> admission_flags_{1};
  StatsOptions stats_options_;
  Counters counters_;
};

}  // namespace teleop::master_node
