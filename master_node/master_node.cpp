#include "master_node.hpp"

#include <teleop/config/sim_params.hpp>
#include <teleop/dds/convert.hpp>
#include <teleop/dds/log_format.hpp>
#include <teleop/device/make_device.hpp>
#include <teleop/rt/clock.hpp>

#include <spdlog/spdlog.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <mutex>
#include <thread>
#include <utility>

namespace teleop::master_node {

bool TakeStatsOptions(std::vector<char*>& args, StatsOptions& stats, const char* program) {
  std::vector<char*> rest;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string arg = args[i];
    const bool is_path = arg == "--stats-json";
    const bool is_count =
        arg == "--stats-cycles" || arg == "--stats-warmup" || arg == "--stats-drain";
    if (!is_path && !is_count) {
      rest.push_back(args[i]);
      continue;
    }
    if (i + 1 >= args.size()) {
      std::fprintf(stderr, "%s: %s needs a value\n", program, arg.c_str());
      return false;
    }
    const std::string value = args[++i];
    if (is_path) {
      stats.json_path = value;
      continue;
    }
    char* end = nullptr;
    const unsigned long long n = std::strtoull(value.c_str(), &end, 10);
    if (value.empty() || *end != '\0' || value[0] == '-' || (arg == "--stats-cycles" && n == 0)) {
      std::fprintf(stderr, "%s: %s: expected a %s integer, found '%s'\n", program, arg.c_str(),
                   arg == "--stats-cycles" ? "positive" : "non-negative", value.c_str());
      return false;
    }
    if (arg == "--stats-cycles") stats.cycles = n;
    if (arg == "--stats-warmup") stats.warmup_cycles = n;
    if (arg == "--stats-drain") stats.drain_cycles = n;
  }
  args = rest;
  return true;
}

using teleop_msgs::msg::ForceCommand;
using teleop_msgs::msg::MasterState;
using teleop_msgs::msg::OperatorInput;

static_assert(static_cast<int>(core::MasterSafetyStatus::kWaitingForCommand) ==
                      static_cast<int>(dds::MasterStatus::kWaitingForCommand) &&
                  static_cast<int>(core::MasterSafetyStatus::kCommanded) ==
                      static_cast<int>(dds::MasterStatus::kCommanded) &&
                  static_cast<int>(core::MasterSafetyStatus::kWatchdogFading) ==
                      static_cast<int>(dds::MasterStatus::kWatchdogFading) &&
                  static_cast<int>(core::MasterSafetyStatus::kWatchdogZero) ==
                      static_cast<int>(dds::MasterStatus::kWatchdogZero),
              "MasterState.status carries core::MasterSafetyStatus");

namespace {
constexpr std::uint8_t kAdmitAll = 1u, kAdmitSource = 2u, kAdmitCandidate = 4u;

core::MasterCommand ToCore(const ForceCommand& cmd, std::int64_t rx_ns) noexcept {
  return dds::ToMasterCommand(cmd, rx_ns);  // With the four timestamps of the clock exchange.
}
}  // namespace

core::MasterSafetyParams SafetyParams(const config::MasterNodeConfig& m, double device_max_force) {
  // The same conversion the lockstep simulator uses (config/sim_params.hpp).
  const core::MasterSafetyParams p = config::MasterSafetyParamsFor(m, device_max_force);
  const core::ProblemList problems = p.Validate();
  if (!problems.empty()) {
    std::string message;
    for (const auto& problem : problems.problems()) {
      message += (message.empty() ? "master." : "\nmaster.") + problem;
    }
    throw config::ConfigError(message);
  }
  return p;
}

MasterNode::MasterNode(const dds::NodeContext& context, StatsOptions stats)
    : context_(context), config_(context.config), stats_options_(std::move(stats)) {
  device_ = device::MakeDevice(config_, context.config_path);
  safety_params_ = SafetyParams(config_.master, device_->Limits().max_force);
  passivity_params_ = config_.passivity;
  passivity_params_.Validate().ThrowIfAny();
  spdlog::info("passivity: {} (max damping {} N s/m)",
               passivity_params_.controller.enabled ? "on" : "OFF (observers only)",
               passivity_params_.controller.max_damping);
  spdlog::info("device: {} (force limit {} N)", device_->Name(), safety_params_.force_limit);
  participant_ = std::make_unique<dds::Participant>(config_.dds, "teleop_master");
  state_writer_ = participant_->MakeWriter<MasterState>();
  command_reader_ =
      participant_->MakeReader<ForceCommand>([this](const ForceCommand& cmd) { OnCommand(cmd); });
  simulated_ = dynamic_cast<device::SimulatedDevice*>(device_.get());
  if (simulated_ != nullptr) {
    try {
      pointer_reader_ = participant_->MakeReader<OperatorInput>(
          [this](const OperatorInput& input) { OnOperatorInput(input); });
    } catch (const std::exception& e) {
      // A keystore made before the topic existed grants no access: the script alone drives.
      spdlog::warn(
          "{}: the view's pointer cannot drive this master (under DDS Security, "
          "recreate the keystore: `teleop keys create DIR --force`)",
          e.what());
    }
  }
}

MasterNode::~MasterNode() {
  pointer_reader_.reset();
  command_reader_.reset();
  state_writer_.reset();
  participant_.reset();
  if (device_) device_->WriteForce(core::Vec3::Zero(), 0);
}

// DDS listener thread: the cheap pre-filter, then a copy into the ring. Never blocks.
void MasterNode::OnCommand(const ForceCommand& cmd) noexcept {
  const std::int64_t rx = rt::MonotonicNs();
  core::MasterAdmission a;
  const std::uint8_t flags = admission_flags_.load(std::memory_order_acquire);
  const std::uint64_t ids = admitted_ids_.load(std::memory_order_acquire);
  a.all = (flags & kAdmitAll) != 0u;
  a.has_source = (flags & kAdmitSource) != 0u;
  a.has_candidate = (flags & kAdmitCandidate) != 0u;
  a.source_id = static_cast<std::uint32_t>(ids >> 32);
  a.candidate_id = static_cast<std::uint32_t>(ids);
  switch (core::PrefilterMasterCommand(safety_params_, a, ToCore(cmd, rx), rx)) {
    case core::MasterCommandVerdict::kNonFinite:
      counters_.pre_non_finite.fetch_add(1, std::memory_order_relaxed);
      return;
    case core::MasterCommandVerdict::kStale:
      counters_.pre_stale.fetch_add(1, std::memory_order_relaxed);
      return;
    case core::MasterCommandVerdict::kForeign:
      counters_.pre_foreign.fetch_add(1, std::memory_order_relaxed);
      return;
    default:
      break;
  }
  // It must answer one of this master's recent states: a proxy locked to another master (a
  // second master_node on the domain and namespace) commands that one, not this device.
  const std::uint64_t published = published_seq_.load(std::memory_order_acquire);
  const std::uint64_t answered = cmd.master_seq();
  if (answered == 0 || answered > published || published - answered >= kEchoes ||
      published_stamps_[answered % kEchoes].load(std::memory_order_relaxed) !=
          cmd.master_stamp_ns()) {
    counters_.pre_foreign.fetch_add(1, std::memory_order_relaxed);
    return;
  }
  commands_.Push({cmd, rx});
}

// DDS listener thread: a copy into the slot; the device judges it (sim::PointerHandForce).
void MasterNode::OnOperatorInput(const OperatorInput& input) noexcept {
  sim::PointerSample sample;
  sample.received = true;
  sample.stamp_ns = input.stamp_ns();
  sample.target = dds::ToVec3(input.target());
  sample.stiffness = input.stiffness();
  sample.damping = input.damping();
  sample.active = input.active();
  sample.clutch = input.clutch();
  pointer_slot_.Store(sample);
}

void MasterNode::PublishAdmission(const core::MasterAdmission& a) noexcept {
  const std::uint8_t flags =
      static_cast<std::uint8_t>((a.all ? kAdmitAll : 0u) | (a.has_source ? kAdmitSource : 0u) |
                                (a.has_candidate ? kAdmitCandidate : 0u));
  admitted_ids_.store((static_cast<std::uint64_t>(a.source_id) << 32) | a.candidate_id,
                      std::memory_order_release);
  admission_flags_.store(flags, std::memory_order_release);
}

void MasterNode::Report(bool final_report) {
  const auto level = final_report ? spdlog::level::info : spdlog::level::debug;
  spdlog::log(level,
              "cycles {} overruns {} accepted {} rejected: non-finite {} out-of-order {} "
              "seq-jump {} stale {} foreign {}; watchdog trips {} saturations {} device errors {} "
              "ring drops {}",
              counters_.cycles.load(), counters_.overruns.load(), counters_.accepted.load(),
              counters_.non_finite.load(), counters_.out_of_order.load(),
              counters_.seq_jumps.load(), counters_.stale.load(), counters_.foreign.load(),
              counters_.watchdog_trips.load(), counters_.saturations.load(),
              counters_.device_errors.load(), commands_.dropped());
}

int MasterNode::Run() {
  const auto& m = config_.master;
  const std::int64_t period_ns = static_cast<std::int64_t>(std::llround(1e9 / m.rate_hz));

  // Everything the loop uses is built here, before the first deadline.
  core::MasterSafetyState safety;
  core::MasterPassivityState passivity;
  std::array<core::SourcedPacket, kRing> packets;
  const double period_s = 1.0 / m.rate_hz;
  std::unique_ptr<bench::LoopProbe> probe;
  if (!stats_options_.json_path.empty()) {
    probe = std::make_unique<bench::LoopProbe>(stats_options_, "master_node", m.rate_hz);
  }
  const std::uint32_t source_id = dds::NewSourceId();

  // Reporter: logs events counted by the loop, so the loop never logs.
  std::mutex report_mutex;
  std::condition_variable report_cv;
  bool report_done = false;
  std::thread reporter([&] {
    rt::MakeThisThreadNormal();  // Not at the DDS threads' real-time priority.
    const dds::ScopedLogNode log_node(context_.node_name);
    std::uint8_t status_seen = 255;
    bool alarm_seen = false;
    std::uint32_t epochs_seen = 0;
    std::uint32_t source_seen = 0, candidate_seen = 0;
    std::uint8_t pointer_seen = 0;
    int ticks = 0;
    std::unique_lock<std::mutex> lock(report_mutex);
    while (!report_cv.wait_for(lock, std::chrono::milliseconds(100), [&] { return report_done; })) {
      const auto status = static_cast<dds::MasterStatus>(counters_.status.load());
      if (static_cast<std::uint8_t>(status) != status_seen) {
        status_seen = static_cast<std::uint8_t>(status);
        if (status == dds::MasterStatus::kWatchdogFading) {
          spdlog::warn(
              "watchdog: no valid force command for {} ms, force fading to zero over {} ms",
              m.watchdog_ms, m.fade_ms);
        } else {
          spdlog::info("status: {}", dds::ToString(status));
        }
      }
      const std::uint32_t candidate = counters_.candidate.load();
      if (candidate != candidate_seen && candidate != 0) {
        spdlog::warn(
            "command source {:#010x} on adoption trial ({} ms of consistent commands "
            "needed)",
            candidate, m.adoption_ms);
      }
      candidate_seen = candidate;
      const std::uint32_t source = counters_.source.load();
      if (source != source_seen) {
        spdlog::info("command source {:#010x} adopted", source);
        source_seen = source;
      }
      if (const bool alarm = counters_.passivity_alarm.load(); alarm != alarm_seen) {
        if (alarm) {
          spdlog::warn(
              "passivity alarm: the master's passivity controller dissipates or acts "
              "above passivity.alarm limits (delay too long for this stiffness?); "
              "MasterState.passivity_alarm is set");
        } else {
          spdlog::info("passivity alarm cleared");
        }
        alarm_seen = alarm;
      }
      if (const std::uint32_t epochs = counters_.energy_epochs.load(); epochs != epochs_seen) {
        spdlog::debug("energy epochs with the proxy: {}", epochs);
        epochs_seen = epochs;
      }
      if (const std::uint8_t pointer = counters_.pointer.load(); pointer != pointer_seen) {
        const bool driving = pointer == static_cast<std::uint8_t>(sim::PointerVerdict::kDriving);
        const bool was = pointer_seen == static_cast<std::uint8_t>(sim::PointerVerdict::kDriving);
        if (driving != was) {
          spdlog::info(driving ? "the view's pointer drives the simulated hand"
                               : "the scripted operator drives the simulated hand again");
        }
        pointer_seen = pointer;
      }
      if (++ticks % 50 == 0) Report(false);
    }
  });

  MasterState msg;
  ArrivedCommand arrived;
  std::array<core::MasterCommand, kRing> batch;
  std::array<std::int64_t, kRing> echoed_stamp{};  // master_stamp_ns of each command in `batch`.
  device::DeviceState state;
  sim::PointerSample pointer;
  unsigned long pointer_version = 0;
  bool engaged = false;  // A source was adopted: the device's operator clock runs.
  std::uint64_t seq = 0;
  std::int64_t round_trip_ns = 0;
  std::uint32_t device_errors = 0;

  context_.EnterLoop();  // SCHED_FIFO and CPU of realtime.master (docs/realtime.md).
  std::int64_t deadline = rt::MonotonicNs();
  for (std::uint64_t k = 0;; ++k) {
    const std::int64_t now = rt::MonotonicNs();
    if (context_.ShouldStop(now) || (probe && probe->Done())) break;
    if (probe) probe->OnWake(now, deadline);

    // Take: the device at t_k, the commands that arrived since the last cycle.
    if (simulated_ != nullptr) {
      if (pointer_slot_.TryLoadNewer(pointer, pointer_version)) simulated_->SetPointer(pointer);
    }
    const device::DeviceResult read = device_->Read(now, state);
    if (simulated_ != nullptr) {
      counters_.pointer.store(static_cast<std::uint8_t>(simulated_->PointerState()),
                              std::memory_order_relaxed);
    }
    std::size_t n = 0;
    while (commands_.Pop(arrived)) {
      if (probe) {
        probe->OnAnswer(arrived.cmd.master_seq(), arrived.rx_ns, arrived.cmd.master_stamp_ns(),
                        arrived.cmd.master_receive_ns(), arrived.cmd.stamp_ns(), now);
      }
      echoed_stamp[n] = arrived.cmd.master_stamp_ns();
      packets[n].source_id = arrived.cmd.source_id();
      packets[n].packet = dds::ToEnergyPacket(arrived.cmd);
      batch[n++] = ToCore(arrived.cmd, arrived.rx_ns);
    }

    // Step: every command rule.
    const core::MasterSafetyOutput out =
        core::StepMasterSafety(safety_params_, safety, batch.data(), n, now);
    PublishAdmission(out.admission);
    if (out.accepted_index >= 0) {
      const auto i = static_cast<std::size_t>(out.accepted_index);
      round_trip_ns = batch[i].arrival_ns - echoed_stamp[i];
    }
    engaged = engaged || out.source_id != 0;
    core::MasterPassivityInput passivity_in;
    passivity_in.packets = packets.data();
    passivity_in.packet_count = n;
    passivity_in.source_id = out.source_id;
    passivity_in.force = out.force;
    passivity_in.velocity = state.velocity;
    passivity_in.dt = period_s;
    passivity_in.force_limit = safety_params_.force_limit;
    const core::MasterPassivityOutput tdpa =
        core::StepMasterPassivity(passivity_params_, passivity, passivity_in);

    // Write: the force to the device (zero while the device reports an error).
    const bool device_ok = read == device::DeviceResult::kOk;
    const core::Vec3 force = device_ok ? tdpa.port.force : core::Vec3::Zero();
    if (!device_ok ||
        device_->WriteForce(force, engaged ? device::kEngaged : 0u) != device::DeviceResult::kOk) {
      ++device_errors;
    }

    // Publish the state at t_k; the device renders `force` until the next cycle.
    const core::MasterSafetyCounters& c = safety.counters;
    const std::uint32_t non_finite =
        c.non_finite + counters_.pre_non_finite.load(std::memory_order_relaxed);
    const std::uint32_t stale = c.stale + counters_.pre_stale.load(std::memory_order_relaxed);
    const std::uint32_t foreign = c.foreign + counters_.pre_foreign.load(std::memory_order_relaxed);
    msg.seq(++seq);
    msg.stamp_ns(now);
    msg.source_id(source_id);
    dds::FromVec3(state.position, msg.position());
    dds::FromVec3(state.velocity, msg.velocity());
    dds::FromVec3(force, msg.applied_force());
    dds::FromVec3(state.hand_force, msg.hand_force());
    msg.status(static_cast<std::uint8_t>(out.status));
    msg.buttons(state.buttons);
    msg.force_saturated(out.saturated || tdpa.port.saturated);
    msg.last_command_seq(out.last_command_seq);
    msg.round_trip_ns(round_trip_ns);
    msg.commands_accepted(static_cast<std::uint32_t>(c.accepted));
    msg.rejected_non_finite(non_finite);
    msg.rejected_out_of_order(c.out_of_order);
    msg.rejected_stale(stale);
    msg.rejected_foreign(foreign);
    msg.watchdog_trips(c.watchdog_trips);
    msg.command_source_id(out.source_id);
    msg.candidate_source_id(out.candidate_id);
    msg.adopting(out.adopting);
    msg.resuming(out.ramping);
    msg.rejected_seq_jump(c.seq_jumps);
    msg.source_adoptions(c.adoptions);
    msg.adoption_aborts(c.adoption_aborts);
    msg.commands_superseded(static_cast<std::uint32_t>(c.superseded));
    msg.device_errors(device_errors);
    dds::FromEnergyPacket(tdpa.packet, msg);
    msg.energy_reserve(passivity.link.withheld);
    msg.passivity_budget(tdpa.port.budget);
    msg.passivity_damping(tdpa.port.damping);
    msg.passivity_force_cut(tdpa.port.force_cut);
    msg.passivity_active(tdpa.port.active);
    msg.passivity_dissipated(passivity.dissipated);
    msg.passivity_dissipation_rate(passivity.monitor.dissipation_rate);
    msg.passivity_active_duty(passivity.monitor.duty);
    msg.passivity_alarm(tdpa.alarm);
    msg.passivity_alarms(passivity.monitor.alarms);
    msg.energy_epochs(passivity.link.epochs_started);
    msg.energy_rejected_invalid(static_cast<std::uint32_t>(passivity.link.rejected_invalid));
    msg.energy_rejected_decreasing(static_cast<std::uint32_t>(passivity.link.rejected_decreasing));
    dds::FromClockEstimate(out, msg);
    if (probe) probe->OnPublish(seq, engaged, counters_.overruns.load(std::memory_order_relaxed));
    published_stamps_[seq % kEchoes].store(now, std::memory_order_relaxed);
    published_seq_.store(seq, std::memory_order_release);
    state_writer_->Write(msg);

    counters_.cycles.store(k + 1, std::memory_order_relaxed);
    counters_.accepted.store(c.accepted, std::memory_order_relaxed);
    counters_.non_finite.store(non_finite, std::memory_order_relaxed);
    counters_.out_of_order.store(c.out_of_order, std::memory_order_relaxed);
    counters_.seq_jumps.store(c.seq_jumps, std::memory_order_relaxed);
    counters_.stale.store(stale, std::memory_order_relaxed);
    counters_.foreign.store(foreign, std::memory_order_relaxed);
    counters_.watchdog_trips.store(c.watchdog_trips, std::memory_order_relaxed);
    counters_.saturations.store(c.saturations, std::memory_order_relaxed);
    counters_.device_errors.store(device_errors, std::memory_order_relaxed);
    counters_.source.store(out.source_id, std::memory_order_relaxed);
    counters_.candidate.store(out.candidate_id, std::memory_order_relaxed);
    counters_.status.store(static_cast<std::uint8_t>(out.status), std::memory_order_relaxed);
    counters_.passivity_alarm.store(tdpa.alarm, std::memory_order_relaxed);
    counters_.passivity_alarms.store(passivity.monitor.alarms, std::memory_order_relaxed);
    counters_.energy_epochs.store(passivity.link.epochs_started, std::memory_order_relaxed);

    if (rt::WaitForNextPeriod(deadline, period_ns)) {
      counters_.overruns.fetch_add(1, std::memory_order_relaxed);
    }
  }
  device_->WriteForce(core::Vec3::Zero(), 0);

  {
    std::lock_guard<std::mutex> lock(report_mutex);
    report_done = true;
  }
  report_cv.notify_all();
  reporter.join();
  Report(true);
  spdlog::info(
      "passivity: {} of {} cycles with the controller active, {:.6f} J dissipated, "
      "budget {:.6f} J, {} alarm(s), {} epoch(s), energy packets rejected: {} invalid, "
      "{} decreasing",
      passivity.active_steps, passivity.steps, passivity.dissipated, core::Budget(passivity.link),
      passivity.monitor.alarms, passivity.link.epochs_started, passivity.link.rejected_invalid,
      passivity.link.rejected_decreasing);
  if (device_errors > 0) {
    spdlog::error("device {}: {} failed calls, last: {}", device_->Name(), device_errors,
                  device_->LastError());
  }
  if (probe) {
    std::string summary;
    if (!probe->Finish(counters_.overruns.load(), summary)) {
      spdlog::error("cannot write the statistics to {}", stats_options_.json_path);
      return 1;
    }
    spdlog::info("stats: {}", summary);
  }
  return 0;
}

}  // namespace teleop::master_node
