#include "slave_node.hpp"

#include <teleop/config/sim_params.hpp>
#include <teleop/core/slave.hpp>
#include <teleop/dds/convert.hpp>
#include <teleop/dds/log_format.hpp>
#include <teleop/rt/clock.hpp>

#include <spdlog/spdlog.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <mutex>
#include <thread>

namespace teleop::slave_node {

using teleop_msgs::msg::ProxyState;
using teleop_msgs::msg::SlaveCommand;
using teleop_msgs::msg::SlaveState;

namespace {
static_assert(static_cast<int>(core::SlaveMode::kWaitingForProxy) ==
                      static_cast<int>(dds::SlaveStatus::kWaitingForProxy) &&
                  static_cast<int>(core::SlaveMode::kFollowing) ==
                      static_cast<int>(dds::SlaveStatus::kFollowing) &&
                  static_cast<int>(core::SlaveMode::kProxyLost) ==
                      static_cast<int>(dds::SlaveStatus::kProxyLost) &&
                  static_cast<int>(core::SlaveMode::kClutched) ==
                      static_cast<int>(dds::SlaveStatus::kClutched),
              "core::SlaveMode is written as dds::SlaveStatus");
}  // namespace

SlaveNode::SlaveNode(const dds::NodeContext& context)
    : context_(context),
      config_(context.config),
      slave_(context.config.slaves.at(static_cast<std::size_t>(context.slave_index))),
      params_(config::SlaveSupervisorParamsFor(config_, slave_, config_.slave.rate_hz)) {
  try {
    params_.Validate().ThrowIfAny();
    filter_ = core::DesignTremorFilter(params_.channel.tremor);
  } catch (const core::ParameterError& e) {
    throw config::ConfigError("slaves[id " + std::to_string(slave_.id) +
                              "].tremor with slave.rate_hz " +
                              core::FormatNumber(config_.slave.rate_hz) + ": " + e.what());
  }
  participant_ =
      std::make_unique<dds::Participant>(config_.dds, "teleop_slave_" + std::to_string(slave_.id));
  state_writer_ = participant_->MakeWriter<SlaveState>();
  // Listener threads: store only (the slot of the locked source, or the one for any other).
  proxy_reader_ = participant_->MakeReader<ProxyState>([this](const ProxyState& msg) {
    const ReceivedProxyState r{msg, rt::MonotonicNs()};
    if (msg.source_id() == locked_source_.load(std::memory_order_relaxed)) {
      locked_proxy_.Store(r);
    } else {
      other_proxy_.Store(r);
    }
  });
  command_reader_ = participant_->MakeReader<SlaveCommand>(
      [this](const SlaveCommand& msg) { commands_.Push(msg); });
}

SlaveNode::~SlaveNode() {
  command_reader_.reset();
  proxy_reader_.reset();
  state_writer_.reset();
  participant_.reset();
}

int SlaveNode::Run() {
  const std::int64_t period_ns =
      static_cast<std::int64_t>(std::llround(1e9 / config_.slave.rate_hz));
  const double dt = static_cast<double>(period_ns) * 1e-9;
  const core::SlaveChannelParams& channel = params_.channel;
  spdlog::info(
      "slave {}: scale {}, K_2 {} N/m, B_2 {} N s/m, force scale {}, tremor filter {}, "
      "wall {}, force ramp {} ms",
      slave_.id, core::FormatVector(channel.scaling.scale), channel.coupling.stiffness,
      channel.coupling.damping, channel.coupling.force_scale, channel.tremor.enabled ? "on" : "off",
      slave_.wall.enabled ? "on" : "off", params_.force_ramp * 1e3);

  // Reporter: logs what the loop counted and decided, so the loop never logs.
  std::mutex report_mutex;
  std::condition_variable report_cv;
  bool report_done = false;
  std::thread reporter([&] {
    rt::MakeThisThreadNormal();  // Not at the DDS threads' real-time priority.
    const dds::ScopedLogNode log_node(context_.node_name);
    std::uint8_t status_seen = 255;
    std::uint32_t source_seen = 0;
    std::uint64_t foreign_seen = 0, out_of_order_seen = 0;
    bool alarm_seen = false;
    int quiet_ticks = 0;  // Foreign / out-of-order reports at most once per second.
    std::unique_lock<std::mutex> lock(report_mutex);
    while (!report_cv.wait_for(lock, std::chrono::milliseconds(50), [&] { return report_done; })) {
      CommandReport c;
      while (command_reports_.Pop(c)) {
        if (c.verdict == core::ScaleCommandVerdict::kAccepted) {
          spdlog::info("slave command {}: motion scale {} (taken with a new anchor when following)",
                       c.revision, core::FormatVector(c.scale));
        } else {
          spdlog::warn("slave command {} rejected: scale {}: expected finite factors > 0 per axis",
                       c.revision, core::FormatVector(c.scale));
        }
      }
      const std::uint32_t source = proxy_source_.load();
      if (source != 0 && source != source_seen) {
        spdlog::info("following proxy source {:08x} (adoption {})", source, adoptions_.load());
      }
      if (source != 0) source_seen = source;
      if (++quiet_ticks >= 20) {
        quiet_ticks = 0;
        const std::uint64_t foreign = foreign_.load(), out_of_order = out_of_order_.load();
        if (foreign != foreign_seen) {
          spdlog::warn(
              "ignoring proxy states of another source while locked to {:08x}: {} so far "
              "(a second proxy on this domain and namespace?)",
              source_seen, foreign);
        }
        if (out_of_order != out_of_order_seen) {
          spdlog::warn("ignored {} proxy states of the locked source out of order or too far ahead",
                       out_of_order);
        }
        foreign_seen = foreign;
        out_of_order_seen = out_of_order;
      }
      if (const bool alarm = passivity_alarm_.load(); alarm != alarm_seen) {
        if (alarm) {
          spdlog::warn(
              "passivity alarm: the slave's passivity controller holds back the proxy's motion "
              "above passivity.alarm limits; SlaveState.passivity_alarm is set");
        } else {
          spdlog::info("passivity alarm cleared");
        }
        alarm_seen = alarm;
      }
      const std::uint8_t status = status_.load();
      if (status == status_seen) continue;
      status_seen = status;
      const auto s = static_cast<dds::SlaveStatus>(status);
      if (s == dds::SlaveStatus::kProxyLost) {
        spdlog::warn("proxy lost: no tracking proxy state for {} ms, holding position",
                     config_.slave.proxy_timeout_ms);
      } else {
        spdlog::info("status: {}", dds::ToString(s));
      }
    }
  });

  // Everything the loop uses exists before the first deadline.
  core::SlaveSupervisorState supervisor;
  core::ResetSlaveSupervisor(params_, supervisor);
  core::SlavePlantState plant;
  plant.position = slave_.initial_position;
  const std::uint32_t source_id = dds::NewSourceId();
  supervisor.own_source = source_id;  // The proxy's clock estimates about this process count.
  ReceivedProxyState received;
  std::array<core::ProxySample, 2> samples;
  unsigned long locked_seen = 0, other_seen = 0;
  SlaveCommand command;
  SlaveState msg;
  msg.slave_id(static_cast<std::uint32_t>(slave_.id));
  std::uint64_t overruns = 0;

  context_.EnterLoop();  // SCHED_FIFO and CPU of realtime.slave (docs/realtime.md).
  std::int64_t deadline = rt::MonotonicNs();
  while (true) {
    const std::int64_t now = rt::MonotonicNs();
    if (context_.ShouldStop(now)) break;

    // Take.
    while (commands_.Pop(command)) {
      const core::ScaleCommand c = dds::ToScaleCommand(command);
      const core::ScaleCommandVerdict verdict = core::TakeScaleCommand(params_, supervisor, c);
      if (verdict == core::ScaleCommandVerdict::kAccepted ||
          verdict == core::ScaleCommandVerdict::kBadScale) {
        command_reports_.Push(CommandReport{c.revision, c.scale, verdict});
      }
    }
    int count = 0;
    if (locked_proxy_.TryLoadNewer(received, locked_seen))
      samples[count++] = dds::ToProxySample(received.msg, received.arrival_ns);
    if (other_proxy_.TryLoadNewer(received, other_seen))
      samples[count++] = dds::ToProxySample(received.msg, received.arrival_ns);

    // Step.
    core::SlaveSupervisorInput input;
    input.samples = samples.data();
    input.sample_count = count;
    input.slave_position = plant.position;
    input.slave_velocity = plant.velocity;
    input.now_ns = now;
    input.dt = dt;
    const core::SlaveSupervisorOutput out =
        core::StepSlaveSupervisor(params_, filter_, supervisor, input);
    locked_source_.store(out.proxy_source, std::memory_order_relaxed);
    core::StepSlavePlant(slave_.plant, slave_.wall, plant, out.channel.coupling_force, dt);
    if (!plant.position.allFinite() || !plant.velocity.allFinite()) {
      // Cannot happen with validated parameters; never publish NaN: restart at rest.
      plant = core::SlavePlantState{};
      plant.position = out.channel.target;
    }

    // Write.
    std::uint8_t flags = 0;
    if (out.non_finite_input) flags |= dds::SlaveFlags::kNonFiniteInput;
    if (out.channel.holding) flags |= dds::SlaveFlags::kHolding;
    if (out.channel.position_limited) flags |= dds::SlaveFlags::kPositionLimited;
    if (out.channel.speed_limited) flags |= dds::SlaveFlags::kSpeedLimited;
    if (out.channel.force_limited) flags |= dds::SlaveFlags::kForceLimited;
    const core::SlaveSupervisorCounters& n = supervisor.counters;
    msg.seq(n.cycles);
    msg.stamp_ns(now);
    msg.source_id(source_id);
    msg.proxy_seq(out.proxy_seq);
    dds::FromVec3(plant.position, msg.position());
    dds::FromVec3(plant.velocity, msg.velocity());
    dds::FromVec3(plant.contact_force, msg.contact_force());
    dds::FromVec3(out.channel.target, msg.target());
    dds::FromVec3(out.channel.coupling_force, msg.coupling_force());
    dds::FromVec3(out.channel.force_on_proxy, msg.force_on_proxy());
    dds::FromVec3(out.scale, msg.scale());
    msg.status(
        static_cast<std::uint8_t>(out.mode));  // core::SlaveMode has dds::SlaveStatus' codes.
    msg.flags(flags);
    msg.proxy_source_id(out.proxy_source);
    msg.proxy_foreign(n.foreign);
    msg.proxy_out_of_order(n.out_of_order + n.seq_jumps);
    dds::FromClockEstimate(out, msg);
    // stamp_ns is this cycle's start; a proxy state that arrived after it is echoed as received
    // then (an earlier t2 only widens the proxy's bound: docs/dds.md "Clocks").
    msg.proxy_receive_ns(std::min(out.proxy_receive_ns, now));
    msg.proxy_stale(n.stale);
    // Passivity of the channel with the proxy (rule 8 of the supervisor).
    dds::FromEnergyPacket(out.energy, msg);
    msg.energy_reserve(supervisor.energy.withheld);
    msg.passivity_budget(core::Budget(supervisor.energy));
    msg.passivity_kept(out.passivity.kept);
    msg.passivity_active(out.passivity.active);
    msg.passivity_drift(out.passivity.drift);
    msg.passivity_active_duty(supervisor.monitor.duty);
    msg.passivity_dissipation_rate(supervisor.monitor.dissipation_rate);
    msg.passivity_alarm(supervisor.monitor.alarm);
    msg.passivity_alarms(supervisor.monitor.alarms);
    msg.energy_epochs(supervisor.energy.epochs_started);
    msg.energy_rejected_invalid(static_cast<std::uint32_t>(supervisor.energy.rejected_invalid));
    msg.energy_rejected_decreasing(
        static_cast<std::uint32_t>(supervisor.energy.rejected_decreasing));
    state_writer_->Write(msg);
    passivity_alarm_.store(supervisor.monitor.alarm, std::memory_order_relaxed);

    status_.store(static_cast<std::uint8_t>(out.mode), std::memory_order_relaxed);
    proxy_source_.store(out.proxy_source, std::memory_order_relaxed);
    cycles_.store(n.cycles, std::memory_order_relaxed);
    non_finite_.store(n.non_finite, std::memory_order_relaxed);
    proxy_losses_.store(n.proxy_losses, std::memory_order_relaxed);
    foreign_.store(n.foreign, std::memory_order_relaxed);
    out_of_order_.store(n.out_of_order + n.seq_jumps, std::memory_order_relaxed);
    adoptions_.store(n.adoptions, std::memory_order_relaxed);
    position_limited_.store(n.position_limited, std::memory_order_relaxed);
    speed_limited_.store(n.speed_limited, std::memory_order_relaxed);
    force_limited_.store(n.force_limited, std::memory_order_relaxed);

    if (rt::WaitForNextPeriod(deadline, period_ns)) {
      overruns_.store(++overruns, std::memory_order_relaxed);
    }
  }
  {
    std::lock_guard<std::mutex> lock(report_mutex);
    report_done = true;
  }
  report_cv.notify_all();
  reporter.join();
  spdlog::info(
      "slave {}: cycles {} overruns {} proxy losses {} non-finite proxy samples {}; proxy "
      "sources adopted {}, foreign samples {}, out of order {}; cycles limited: position {} "
      "speed {} force {}; last status {}; position {} m",
      slave_.id, cycles_.load(), overruns_.load(), proxy_losses_.load(), non_finite_.load(),
      adoptions_.load(), foreign_.load(), out_of_order_.load(), position_limited_.load(),
      speed_limited_.load(), force_limited_.load(),
      dds::ToString(static_cast<dds::SlaveStatus>(status_.load())),
      core::FormatVector(plant.position));
  spdlog::info(
      "slave {} passivity: budget {:.6f} J, {:.6f} J of proxy steps withheld, shrunk in {} of "
      "{} steps, {} alarm(s), {} epoch(s), energy packets rejected: {} invalid, {} decreasing",
      slave_.id, core::Budget(supervisor.energy), supervisor.withheld_energy,
      supervisor.port_active_steps, supervisor.port_steps, supervisor.monitor.alarms,
      supervisor.energy.epochs_started, supervisor.energy.rejected_invalid,
      supervisor.energy.rejected_decreasing);
  return 0;
}

}  // namespace teleop::slave_node
