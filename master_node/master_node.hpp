#pragma once
// The master node: a haptic device (simulated by default: the plant of eq. 10 pushed by a scripted
// operator) run at master.rate_hz on absolute deadlines.
//
// Real-time contract of one cycle (budget: the period, 1 ms at 1 kHz; measured use ~20 us):
//   drain the command ring, validate each command (NaN/Inf, stale, out-of-order, foreign source),
//   watchdog and fade, saturation, operator + plant step, publish the state.
// Nothing in the cycle allocates, locks a contended mutex or logs; events are counted in atomics
// and logged by the reporter thread.

#include "loop_stats.hpp"

#include <teleop/config/config.hpp>
#include <teleop/dds/node_main.hpp>
#include <teleop/dds/participant.hpp>
#include <teleop/dds/slots.hpp>

#include <atomic>
#include <cstdint>
#include <memory>
#include <string>

namespace teleop::master_node {

/// Outcome of validating one force command.
enum class CommandVerdict { kAccepted, kNonFinite, kStale, kForeign, kOutOfOrder };

/// The command filter of the master: pure, unit-testable, no DDS.
class CommandFilter {
 public:
  CommandFilter(double stale_ms, double watchdog_ms)
      : stale_ns_(static_cast<std::int64_t>(stale_ms * 1e6)),
        watchdog_ns_(static_cast<std::int64_t>(watchdog_ms * 1e6)) {}
  /// `now_ns`: arrival time. A new source is adopted only once the current one has been silent
  /// for the watchdog time (no two proxies fighting over the device).
  CommandVerdict Check(const teleop_msgs::msg::ForceCommand& cmd, std::int64_t now_ns) noexcept;
  std::int64_t last_valid_ns() const noexcept { return last_valid_ns_; }
  bool has_valid() const noexcept { return has_valid_; }

 private:
  std::int64_t stale_ns_, watchdog_ns_;
  bool has_valid_ = false;
  std::uint32_t source_ = 0;
  std::uint64_t last_seq_ = 0;
  std::int64_t last_valid_ns_ = 0;
};

/// Measurement for `teleop bench` (master_node --stats-json FILE): after the loop closes and
/// `warmup_cycles` more, `cycles` cycles are measured (round trip publish -> matching command
/// arrival, stamped in the DDS callback; wake-up lateness; lost states), answers are awaited for
/// `drain_cycles`, then the loop ends and the report is written. Empty `json_path`: off.
struct StatsOptions {
  std::string json_path;
  std::uint64_t cycles = 10000;
  std::uint64_t warmup_cycles = 500;
  std::uint64_t drain_cycles = 100;
};

class MasterNode {
 public:
  explicit MasterNode(const dds::NodeContext& context, StatsOptions stats = {});
  ~MasterNode();
  /// Runs the loop until the context says stop. Returns the exit code.
  int Run();

 private:
  struct Counters {
    std::atomic<std::uint64_t> cycles{0}, overruns{0}, accepted{0};
    std::atomic<std::uint32_t> non_finite{0}, out_of_order{0}, stale{0}, foreign{0};
    std::atomic<std::uint32_t> watchdog_trips{0}, saturations{0};
    std::atomic<std::uint8_t> status{0};
  };
  /// A force command with its arrival time (CLOCK_MONOTONIC ns, stamped in the DDS callback).
  struct ArrivedCommand {
    teleop_msgs::msg::ForceCommand cmd;
    std::int64_t rx_ns = 0;
  };
  void Report(bool final_report);

  const dds::NodeContext& context_;
  const config::TeleopConfig& config_;
  std::unique_ptr<dds::Participant> participant_;
  std::unique_ptr<dds::Writer<teleop_msgs::msg::MasterState>> state_writer_;
  std::unique_ptr<dds::Reader<teleop_msgs::msg::ForceCommand>> command_reader_;
  dds::SpscRing<ArrivedCommand, 64> commands_;
  StatsOptions stats_options_;
  Counters counters_;
};

}  // namespace teleop::master_node
