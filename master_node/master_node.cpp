#include "master_node.hpp"

#include <teleop/core/master_plant.hpp>
#include <teleop/dds/clock.hpp>
#include <teleop/dds/convert.hpp>
#include <teleop/sim/operator.hpp>

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <mutex>
#include <thread>
#include <utility>

// Defined by the allocation counter of bench/ when it is preloaded (LD_PRELOAD): heap allocations
// made so far by the calling thread. Absent otherwise (weak: the address is null).
extern "C" unsigned long long teleop_alloc_thread_count() __attribute__((weak));

namespace teleop::master_node {

using teleop_msgs::msg::ForceCommand;
using teleop_msgs::msg::MasterState;

CommandVerdict CommandFilter::Check(const ForceCommand& cmd, std::int64_t now_ns) noexcept {
  if (!dds::AllFinite(cmd.force())) return CommandVerdict::kNonFinite;
  const std::int64_t age = now_ns - cmd.stamp_ns();
  if (age > stale_ns_ || age < -stale_ns_) return CommandVerdict::kStale;
  if (cmd.source_id() != source_) {
    const bool current_alive = has_valid_ && now_ns - last_valid_ns_ < watchdog_ns_;
    if (current_alive) return CommandVerdict::kForeign;
    source_ = cmd.source_id();
    last_seq_ = 0;
  }
  if (cmd.seq() <= last_seq_) return CommandVerdict::kOutOfOrder;
  last_seq_ = cmd.seq();
  last_valid_ns_ = now_ns;
  has_valid_ = true;
  return CommandVerdict::kAccepted;
}

MasterNode::MasterNode(const dds::NodeContext& context, StatsOptions stats)
    : context_(context), config_(context.config), stats_options_(std::move(stats)) {
  const auto& m = config_.master;
  if (m.device != "simulated") {
    throw config::ConfigError("master.device: expected 'simulated' (the only device so far), found '" +
                              m.device + "'");
  }
  participant_ = std::make_unique<dds::Participant>(config_.dds, "teleop_master");
  state_writer_ = participant_->MakeWriter<MasterState>();
  command_reader_ = participant_->MakeReader<ForceCommand>(
      [this](const ForceCommand& cmd) { commands_.Push({cmd, dds::MonotonicNs()}); });
}

MasterNode::~MasterNode() {
  command_reader_.reset();
  state_writer_.reset();
  participant_.reset();
}

void MasterNode::Report(bool final_report) {
  const auto level = final_report ? spdlog::level::info : spdlog::level::debug;
  spdlog::log(level,
              "cycles {} overruns {} accepted {} rejected: non-finite {} out-of-order {} stale {} "
              "foreign {}; watchdog trips {} saturations {} ring drops {}",
              counters_.cycles.load(), counters_.overruns.load(), counters_.accepted.load(),
              counters_.non_finite.load(), counters_.out_of_order.load(), counters_.stale.load(),
              counters_.foreign.load(), counters_.watchdog_trips.load(),
              counters_.saturations.load(), commands_.dropped());
}

namespace {
std::int64_t ThreadCpuNs() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000LL + ts.tv_nsec;
}
long long ThreadAllocations() noexcept {
  return teleop_alloc_thread_count != nullptr
             ? static_cast<long long>(teleop_alloc_thread_count())
             : -1;
}
}  // namespace

int MasterNode::Run() {
  const auto& m = config_.master;
  const std::int64_t period_ns = static_cast<std::int64_t>(std::llround(1e9 / m.rate_hz));
  const std::int64_t watchdog_ns = static_cast<std::int64_t>(m.watchdog_ms * 1e6);
  const double fade_s = m.fade_ms * 1e-3;

  // Everything the loop uses is built here, before the first deadline.
  std::shared_ptr<const core::GuidanceField> path;
  if (config_.op.type == "tracking") path = config::BuildGuidanceField(config_.trajectory);
  sim::ScriptedOperator hand(config_.op, path);
  core::MasterPlantState plant;
  plant.position = config_.initial_master_position;
  CommandFilter filter(m.stale_ms, m.watchdog_ms);
  const std::uint32_t source_id = dds::NewSourceId();

  // Reporter: logs events counted by the loop, so the loop never logs.
  std::mutex report_mutex;
  std::condition_variable report_cv;
  bool report_done = false;
  std::thread reporter([&] {
    std::uint8_t status_seen = 255;
    int ticks = 0;
    std::unique_lock<std::mutex> lock(report_mutex);
    while (!report_cv.wait_for(lock, std::chrono::milliseconds(100), [&] { return report_done; })) {
      const auto status = static_cast<dds::MasterStatus>(counters_.status.load());
      if (static_cast<std::uint8_t>(status) != status_seen) {
        status_seen = static_cast<std::uint8_t>(status);
        if (status == dds::MasterStatus::kWatchdogFading) {
          spdlog::warn("watchdog: no valid force command for {} ms, force fading to zero over {} ms",
                       m.watchdog_ms, m.fade_ms);
        } else {
          spdlog::info("status: {}", dds::ToString(status));
        }
      }
      if (++ticks % 50 == 0) Report(false);
    }
  });

  // Benchmark measurement (--stats-json): sized here, O(1) and allocation-free in the loop.
  enum class StatsPhase { kOff, kWarmup, kMeasuring, kDraining, kDone };
  const bool stats_on = !stats_options_.json_path.empty();
  StatsPhase phase = stats_on ? StatsPhase::kWarmup : StatsPhase::kOff;
  bench::RoundTripTracker round_trips;
  bench::WakeupTracker wakeups;
  bench::LoopReport report;
  std::uint64_t phase_cycles = 0;
  std::int64_t window_start_ns = 0, window_cpu_ns = 0;
  long long window_allocations = -1;
  if (stats_on) {
    round_trips.Reserve(stats_options_.cycles + 16);
    wakeups.Reserve(stats_options_.cycles + 16);
  }

  MasterState msg;
  ArrivedCommand arrived;
  const ForceCommand& cmd = arrived.cmd;
  core::Vec3 commanded = core::Vec3::Zero();  // Latest valid command, N.
  core::Vec3 fade_from = core::Vec3::Zero();  // Force when the watchdog tripped, N.
  bool tripped = false;
  std::uint64_t seq = 0;
  std::uint64_t last_command_seq = 0;
  std::int64_t round_trip_ns = 0;
  std::uint32_t non_finite = 0, out_of_order = 0, stale = 0, foreign = 0, trips = 0;
  std::uint64_t accepted = 0;
  // The simulated device evolves in real time: each cycle first advances it over the time that
  // really passed since the previous cycle under the force rendered then, so its physics agree
  // with the stamps the proxy integrates by (docs/dds.md).
  bool closed = false;               // A valid command has arrived: the operator's clock runs.
  std::int64_t closed_at_ns = 0;     // Stamp of the first cycle with a valid command.
  std::int64_t previous_ns = 0;      // Stamp of the previous cycle.
  core::Vec3 previous_total = core::Vec3::Zero();  // Rendered + hand force over that interval, N.
  constexpr double kMaxPlantStep = 0.1;  // s: a longer stall is integrated as this long.

  std::int64_t deadline = dds::MonotonicNs();
  for (std::uint64_t k = 0;; ++k) {
    const std::int64_t now = dds::MonotonicNs();
    if (context_.ShouldStop(now) || phase == StatsPhase::kDone) break;
    if (phase == StatsPhase::kMeasuring) wakeups.Add(now - deadline, period_ns);
    if (closed) {
      const double elapsed =
          std::clamp(static_cast<double>(now - previous_ns) * 1e-9, 0.0, kMaxPlantStep);
      core::StepMasterPlant(config_.master_plant, plant, previous_total, elapsed);
    }

    while (commands_.Pop(arrived)) {
      switch (filter.Check(cmd, now)) {
        case CommandVerdict::kAccepted:
          commanded = dds::ToVec3(cmd.force());
          last_command_seq = cmd.seq();
          round_trip_ns = arrived.rx_ns - cmd.master_stamp_ns();
          if (phase != StatsPhase::kOff) round_trips.OnAnswer(cmd.master_seq(), arrived.rx_ns);
          ++accepted;
          tripped = false;
          break;
        case CommandVerdict::kNonFinite: ++non_finite; break;
        case CommandVerdict::kStale: ++stale; break;
        case CommandVerdict::kForeign: ++foreign; break;
        case CommandVerdict::kOutOfOrder: ++out_of_order; break;
      }
    }

    // Watchdog and fade.
    core::Vec3 force = core::Vec3::Zero();
    dds::MasterStatus status = dds::MasterStatus::kWaitingForCommand;
    if (filter.has_valid()) {
      const std::int64_t silent = now - filter.last_valid_ns();
      if (silent <= watchdog_ns) {
        force = commanded;
        status = dds::MasterStatus::kCommanded;
      } else {
        if (!tripped) {
          tripped = true;
          fade_from = commanded;
          ++trips;
        }
        const double into_fade = static_cast<double>(silent - watchdog_ns) * 1e-9;
        const double factor = fade_s > 0.0 ? std::max(0.0, 1.0 - into_fade / fade_s) : 0.0;
        force = factor * fade_from;
        status = factor > 0.0 ? dds::MasterStatus::kWatchdogFading : dds::MasterStatus::kWatchdogZero;
      }
    }
    // Saturation to the device's limit (NaN cannot get here: the filter rejected it).
    const double norm = force.norm();
    const bool saturated = norm > m.force_limit;
    if (saturated) {
      force *= m.force_limit / norm;
      counters_.saturations.fetch_add(1, std::memory_order_relaxed);
    }

    // The hand at t_k; the operator's clock starts when the loop closes, so a run is reproducible
    // whatever discovery took (the simulated device holds still until then).
    if (!closed && filter.has_valid()) {
      closed = true;
      closed_at_ns = now;
    }
    core::Vec3 hand_force = core::Vec3::Zero();
    std::uint32_t buttons = 0;
    if (closed) {
      sim::OperatorInput in;
      in.time = static_cast<double>(now - closed_at_ns) * 1e-9;
      in.master_position = plant.position;
      in.master_velocity = plant.velocity;
      hand_force = hand.HandForce(in);
      buttons = hand.Buttons(in.time);
    }
    previous_total = force + hand_force;
    previous_ns = now;

    // Publish the state at t_k; the device advances under `force` until the next cycle.
    msg.seq(++seq);
    msg.stamp_ns(now);
    msg.source_id(source_id);
    dds::FromVec3(plant.position, msg.position());
    dds::FromVec3(plant.velocity, msg.velocity());
    dds::FromVec3(force, msg.applied_force());
    dds::FromVec3(hand_force, msg.hand_force());
    msg.status(static_cast<std::uint8_t>(status));
    msg.buttons(buttons);
    msg.force_saturated(saturated);
    msg.last_command_seq(last_command_seq);
    msg.round_trip_ns(round_trip_ns);
    msg.commands_accepted(static_cast<std::uint32_t>(accepted));
    msg.rejected_non_finite(non_finite);
    msg.rejected_out_of_order(out_of_order);
    msg.rejected_stale(stale);
    msg.rejected_foreign(foreign);
    msg.watchdog_trips(trips);
    if (phase != StatsPhase::kOff) {
      round_trips.OnPublish(seq, dds::MonotonicNs(), phase == StatsPhase::kMeasuring);
    }
    state_writer_->Write(msg);

    counters_.cycles.store(k + 1, std::memory_order_relaxed);
    counters_.accepted.store(accepted, std::memory_order_relaxed);
    counters_.non_finite.store(non_finite, std::memory_order_relaxed);
    counters_.out_of_order.store(out_of_order, std::memory_order_relaxed);
    counters_.stale.store(stale, std::memory_order_relaxed);
    counters_.foreign.store(foreign, std::memory_order_relaxed);
    counters_.watchdog_trips.store(trips, std::memory_order_relaxed);
    counters_.status.store(static_cast<std::uint8_t>(status), std::memory_order_relaxed);

    // Measurement phases: warm-up once the loop is closed, the measured cycles, then a drain
    // for the answers still in flight.
    if (phase == StatsPhase::kWarmup && closed && ++phase_cycles >= stats_options_.warmup_cycles) {
      phase = StatsPhase::kMeasuring;
      phase_cycles = 0;
      report.overruns = counters_.overruns.load(std::memory_order_relaxed);
      window_start_ns = dds::MonotonicNs();
      window_cpu_ns = ThreadCpuNs();
      window_allocations = ThreadAllocations();
    } else if (phase == StatsPhase::kMeasuring && ++phase_cycles >= stats_options_.cycles) {
      phase = StatsPhase::kDraining;
      report.cycles = phase_cycles;
      phase_cycles = 0;
      report.wall_ns = dds::MonotonicNs() - window_start_ns;
      report.cpu_ns = ThreadCpuNs() - window_cpu_ns;
      if (window_allocations >= 0) report.loop_allocations = ThreadAllocations() - window_allocations;
      report.overruns = counters_.overruns.load(std::memory_order_relaxed) - report.overruns;
    } else if (phase == StatsPhase::kDraining && ++phase_cycles >= stats_options_.drain_cycles) {
      phase = StatsPhase::kDone;
      report.complete = true;
    }

    if (dds::WaitForNextPeriod(deadline, period_ns)) {
      counters_.overruns.fetch_add(1, std::memory_order_relaxed);
    }
  }

  {
    std::lock_guard<std::mutex> lock(report_mutex);
    report_done = true;
  }
  report_cv.notify_all();
  reporter.join();
  Report(true);
  if (stats_on) {
    if (phase == StatsPhase::kMeasuring) {  // Stopped early: report what was measured.
      report.cycles = phase_cycles;
      report.wall_ns = dds::MonotonicNs() - window_start_ns;
      report.cpu_ns = ThreadCpuNs() - window_cpu_ns;
      report.overruns = counters_.overruns.load() - report.overruns;
    }
    report.program = "master_node";
    report.rate_hz = m.rate_hz;
    round_trips.Finish();
    if (!bench::WriteJson(stats_options_.json_path, report, round_trips, wakeups)) {
      spdlog::error("cannot write the statistics to {}", stats_options_.json_path);
      return 1;
    }
    const auto rt = round_trips.round_trips().Summarise();
    spdlog::info("stats: {} cycles, round trip p50 {} us p99 {} us, {} lost -> {}", report.cycles,
                 rt.p50 / 1000, rt.p99 / 1000, round_trips.lost(), stats_options_.json_path);
  }
  return 0;
}

}  // namespace teleop::master_node
