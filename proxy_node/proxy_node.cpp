#include "proxy_node.hpp"

#include <teleop/config/sim_params.hpp>
#include <teleop/core/engine.hpp>
#include <teleop/dds/convert.hpp>
#include <teleop/dds/log_format.hpp>
#include <teleop/recording/trajectory.hpp>
#include <teleop/rt/clock.hpp>

#include <spdlog/spdlog.h>

#include <sys/resource.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <string>

namespace teleop::proxy_node {

using teleop_msgs::msg::FixtureCommand;
using teleop_msgs::msg::ForceCommand;
using teleop_msgs::msg::MasterState;
using teleop_msgs::msg::ProxyState;
using teleop_msgs::msg::SlaveState;
using teleop_msgs::msg::Trajectory;

static_assert(static_cast<int>(core::ProxyTracking::kWaitingForMaster) ==
                      static_cast<int>(dds::ProxyStatus::kWaitingForMaster) &&
                  static_cast<int>(core::ProxyTracking::kTracking) ==
                      static_cast<int>(dds::ProxyStatus::kTracking) &&
                  static_cast<int>(core::ProxyTracking::kMasterLost) ==
                      static_cast<int>(dds::ProxyStatus::kMasterLost),
              "core::ProxyTracking and dds::ProxyStatus must share their codes");
static_assert(config::kMaxSlaves <= core::kProxySlaveCapacity,
              "the supervisor's slave table must hold every configured slave");

namespace {

core::ProxySupervisorParams MakeParams(const config::TeleopConfig& config) {
  // The same conversion the lockstep simulator uses (config/sim_params.hpp).
  const core::ProxySupervisorParams p =
      config::ProxySupervisorParamsFor(config, config.master.rate_hz);
  p.Validate().ThrowIfAny();
  return p;
}

// "" or the field that exceeds kMaxTrajectoryPoints, the limit and the count.
std::string CheckTrajectorySize(const Trajectory& msg) {
  const auto too_many = [](const char* field, const char* what, std::size_t count) {
    return std::string("trajectory.") + field + ": expected at most " +
           std::to_string(kMaxTrajectoryPoints) + " " + what + ", found " + std::to_string(count);
  };
  if (msg.points().size() / 3 > kMaxTrajectoryPoints) {
    return too_many("points", "points", msg.points().size() / 3);
  }
  if (msg.speed_s().size() > kMaxTrajectoryPoints) {
    return too_many("speed_s", "samples", msg.speed_s().size());
  }
  if (msg.speed_values().size() > kMaxTrajectoryPoints) {
    return too_many("speed_values", "samples", msg.speed_values().size());
  }
  return "";
}

// The field of the configuration's trajectory (a recording is read here, once, at start); a bad
// one is a bad configuration (exit 2).
std::shared_ptr<const core::GuidanceField> StartField(const dds::NodeContext& context) {
  try {
    return recording::BuildGuidanceField(context.config.trajectory);
  } catch (const core::ParameterError& error) {
    throw config::ConfigError(context.config_path + ": " + error.what());
  }
}

// What the loop publishes for the housekeeping thread to log (the loop never logs).
struct LoopReport {
  std::atomic<std::uint32_t> master_resets{0};
  std::atomic<std::uint32_t> master_source{0};
  std::atomic<std::uint64_t> master_seq{0};
  std::atomic<std::uint32_t> master_losses{0};
  std::atomic<bool> second_master{false};
  std::atomic<std::uint32_t> second_master_source{0};
  std::atomic<std::uint32_t> master_foreign{0};
  std::atomic<std::uint32_t> master_non_finite{0};
  std::atomic<std::uint32_t> slave_losses{0};
  std::atomic<std::uint32_t> slaves_active{0};
  std::atomic<bool> passivity_alarm{false};
  std::atomic<bool> slaves_passivity_alarm{false};

  void Store(const core::ProxySupervisorState& s) noexcept {
    constexpr auto r = std::memory_order_relaxed;
    master_seq.store(s.master_seq, r);
    master_source.store(s.master_source, r);
    master_resets.store(s.master_resets, r);
    master_losses.store(s.master_losses, r);
    second_master_source.store(s.second_master_source, r);
    second_master.store(s.second_master, r);
    master_foreign.store(s.master_foreign, r);
    master_non_finite.store(s.master_non_finite, r);
    slave_losses.store(s.slave_losses, r);
    slaves_active.store(s.slaves_active, r);
    passivity_alarm.store(s.monitor.alarm, r);
    slaves_passivity_alarm.store(s.slave_monitor.alarm, r);
  }
};

}  // namespace

ProxyNode::ProxyNode(const dds::NodeContext& context)
    : context_(context), config_(context.config), params_(MakeParams(context.config)) {
  participant_ = std::make_unique<dds::Participant>(config_.dds, "teleop_proxy");
  command_writer_ = participant_->MakeWriter<ForceCommand>();
  state_writer_ = participant_->MakeWriter<ProxyState>();
  master_reader_ = participant_->MakeReader<MasterState>();  // Polled by the loop.
  slave_reader_ =
      participant_->MakeReader<SlaveState>([this](const SlaveState& msg) { OnSlaveState(msg); });
  fixture_reader_ = participant_->MakeReader<FixtureCommand>(
      [this](const FixtureCommand& msg) { OnFixtureCommand(msg); });
  bulk_participant_ = std::make_unique<dds::Participant>(config_.dds, "teleop_proxy");
  trajectory_reader_ = bulk_participant_->MakeReader<Trajectory>(
      [this](const Trajectory& msg) { OnTrajectory(msg); });
  // Last (nothing throws after it): a trajectory queued before it starts is built at once.
  trajectory_worker_ = std::thread([this] { BuildTrajectories(); });
}

ProxyNode::~ProxyNode() {
  trajectory_reader_.reset();  // No more trajectories queued, then the worker stops.
  if (trajectory_worker_.joinable()) {
    {
      std::lock_guard<std::mutex> lock(trajectory_mutex_);
      trajectory_stop_ = true;
    }
    trajectory_cv_.notify_one();
    trajectory_worker_.join();
  }
  bulk_participant_.reset();
  fixture_reader_.reset();
  slave_reader_.reset();
  master_reader_.reset();
  state_writer_.reset();
  command_writer_.reset();
  participant_.reset();
}

void ProxyNode::OnSlaveState(const SlaveState& msg) {
  // Listener thread (calls serialised by the reader): only queues the sample for the supervisor.
  slave_ring_.Push(dds::ToProxySlaveSample(msg, rt::MonotonicNs()));
}

void ProxyNode::OnFixtureCommand(const FixtureCommand& msg) {
  if (msg.revision() <= fixture_revision_seen_.load()) return;
  auto update = std::make_unique<FixtureUpdate>();
  const std::string problem = dds::FromMessage(msg, update->selection);
  if (!problem.empty()) {
    spdlog::warn("fixture command rejected: {}", problem);
    return;
  }
  update->revision = msg.revision();
  fixture_revision_seen_.store(msg.revision());
  spdlog::info("fixture command {}: {} speed guidance {}", msg.revision(),
               core::ToString(update->selection.kind),
               update->selection.speed_guidance ? "on" : "off");
  fixture_mailbox_.Post(std::move(update));
}

void ProxyNode::OnTrajectory(const Trajectory& msg) {
  // Listener thread: the size check and one copy; the worker does the rest.
  if (msg.revision() <= trajectory_revision_seen_.load()) return;
  trajectory_revision_seen_.store(msg.revision());
  const std::string problem = CheckTrajectorySize(msg);
  if (!problem.empty()) {
    spdlog::warn("trajectory {} rejected: {}", msg.revision(), problem);
    return;
  }
  auto copy = std::make_unique<Trajectory>(msg);
  {
    std::lock_guard<std::mutex> lock(trajectory_mutex_);
    copy.swap(trajectory_pending_);  // A newer revision replaces one not built yet.
  }
  trajectory_cv_.notify_one();
}

void ProxyNode::BuildTrajectories() {
  // Below the loops (nice 19, SCHED_OTHER): a large field takes only CPU time they leave. Not
  // SCHED_IDLE: on a busy machine that could postpone a trajectory indefinitely.
  rt::MakeThisThreadNormal();  // Inherited SCHED_FIFO would make nice 19 meaningless.
  const dds::ScopedLogNode log_node(context_.node_name);
  if (setpriority(PRIO_PROCESS, static_cast<id_t>(gettid()), 19) != 0) {
    spdlog::warn(
        "trajectory worker: cannot lower its priority (setpriority: {}); it runs at the "
        "loop's priority",
        std::strerror(errno));
  }
  while (true) {
    std::unique_ptr<Trajectory> msg;
    {
      std::unique_lock<std::mutex> lock(trajectory_mutex_);
      trajectory_cv_.wait(lock, [this] { return trajectory_stop_ || trajectory_pending_; });
      if (trajectory_stop_) return;
      msg = std::move(trajectory_pending_);
    }
    core::TrajectorySpec trajectory = config_.trajectory;
    std::string problem = dds::FromMessage(*msg, trajectory);
    auto update = std::make_unique<TrajectoryUpdate>();
    if (problem.empty()) {
      try {
        update->field =
            std::make_shared<const core::GuidanceField>(core::BuildGuidanceField(trajectory));
      } catch (const std::exception& e) {
        problem = e.what();
      }
    }
    if (!problem.empty()) {
      spdlog::warn("trajectory {} rejected: {}", msg->revision(), problem);
      continue;
    }
    update->revision = msg->revision();
    spdlog::info("trajectory {}: {} curve ({} points), {} speed", msg->revision(),
                 msg->curve_type(), msg->points().size() / 3, msg->speed_type());
    trajectory_mailbox_.Post(std::move(update));
  }
}

int ProxyNode::Run() {
  core::FixtureSelection selection = config_.fixture;
  std::shared_ptr<const core::GuidanceField> field = StartField(context_);
  std::unique_ptr<FixtureUpdate> fixture_update;  // Loop-owned; swapped through the mailbox.
  std::unique_ptr<TrajectoryUpdate> trajectory_update;
  unsigned long long fixture_revision = 0, trajectory_revision = 0;

  core::ProxySupervisorState state;
  LoopReport report;
  const std::uint32_t source_id = dds::NewSourceId();
  state.own_source = source_id;  // The master's clock estimate about this proxy counts.
  std::uint64_t command_seq = 0, state_seq = 0;
  MasterState in;
  core::ProxySlaveSample slave;
  ForceCommand cmd;
  ProxyState out;

  auto publish_state = [&](std::int64_t now) {
    const core::EngineOutput& result = state.last_output;
    out.seq(++state_seq);
    out.stamp_ns(now);
    out.source_id(source_id);
    out.master_seq(state.master_seq);
    dds::FromVec3(state.engine.proxy_position, out.position());
    dds::FromVec3(state.engine.proxy_velocity, out.velocity());
    out.s(result.guidance.s);
    dds::FromVec3(result.guidance.direction, out.delta_d());
    out.v_d(result.guidance.speed);
    out.k_s(result.k_S);
    dds::FromVec3(state.force_on_master, out.force_on_master());
    out.fixture(dds::FixtureCode(selection.kind));
    out.speed_guidance(selection.speed_guidance);
    out.status(static_cast<std::uint8_t>(state.tracking));
    out.trajectory_revision(trajectory_revision);
    out.fixture_revision(fixture_revision);
    out.master_resets(state.master_resets);
    out.master_buttons(state.master_buttons);
    dds::FromVec3(state.slave_force, out.slave_force());
    out.slaves_active(state.slaves_active);
    out.slaves_lost(state.slaves_lost);
    out.slave_losses(state.slave_losses);
    out.slaves_rejected(state.slaves_rejected);
    out.master_source(state.master_source);
    out.second_master(state.second_master);
    out.second_master_source(state.second_master_source);
    out.master_foreign(state.master_foreign);
    out.master_non_finite(state.master_non_finite);
    out.master_duplicates(state.master_duplicates);
    out.master_backlog_dropped(state.master_backlog_dropped);
    out.master_losses(state.master_losses);
    out.slave_samples_dropped(static_cast<std::uint32_t>(slave_ring_.dropped()));
    out.energy_epoch(state.energy.epoch);
    out.energy_in(state.energy.own.in);
    out.energy_out(state.energy.own.out);
    out.passivity_budget(core::Budget(state.energy));
    out.passivity_kept(state.port_output.kept);
    out.passivity_active(state.port_output.active);
    out.passivity_drift(state.port_output.drift);
    out.passivity_active_duty(state.monitor.duty);
    out.passivity_dissipation_rate(state.monitor.dissipation_rate);
    out.passivity_alarm(state.monitor.alarm);
    out.passivity_alarms(state.monitor.alarms);
    out.energy_epochs(state.energy.epochs_started);
    out.energy_rejected_invalid(static_cast<std::uint32_t>(state.energy.rejected_invalid));
    out.energy_rejected_decreasing(static_cast<std::uint32_t>(state.energy.rejected_decreasing));
    dds::FromClockEstimate(core::ReportSlaveClock(params_, state, state_seq, now), out);
    out.master_stale(state.master_stale);
    out.slaves_stale(state.slaves_stale);
    // One slave channel's energy packet per state, the same turn as the clock estimate.
    dds::FromSlaveEnergyReport(core::ReportSlaveEnergy(state, state_seq), out);
    out.slaves_passivity_active_duty(state.slave_monitor.duty);
    out.slaves_passivity_dissipation_rate(state.slave_monitor.dissipation_rate);
    out.slaves_passivity_alarm(state.slave_monitor.alarm);
    out.slaves_passivity_alarms(state.slave_monitor.alarms);
    out.fixture_epochs(state.fixture_epochs);
    out.clutch_epochs(state.clutch_epochs);
    out.guidance_tank_energy(state.engine.tank_energy);
    out.guidance_power(result.guidance_power);
    out.guidance_tank_scale(result.tank_scale);
    state_writer_->Write(out);
  };

  // Updates from the listeners and the worker (try_lock: never blocks).
  auto adopt_updates = [&] {
    if (fixture_mailbox_.TryTake(fixture_update) && fixture_update) {
      selection = fixture_update->selection;  // The engine fades the switching step itself.
      fixture_revision = fixture_update->revision;
    }
    if (trajectory_mailbox_.TryTake(trajectory_update) && trajectory_update) {
      field.swap(trajectory_update->field);  // The old field goes back to the mailbox holder.
      trajectory_revision = trajectory_update->revision;
      core::OnProxyGuidanceChanged(state);  // The engine's ramp fades the force step.
    }
  };

  // Frees what the loop replaced and logs what it counted, outside the loop.
  std::atomic<bool> housekeeping_stop{false};
  std::thread housekeeping([&] {
    rt::MakeThisThreadNormal();  // Not at the DDS threads' real-time priority.
    const dds::ScopedLogNode log_node(context_.node_name);
    constexpr auto r = std::memory_order_relaxed;
    std::uint32_t resets_seen = 0, losses_seen = 0, slave_losses_seen = 0, active_seen = 0;
    std::uint32_t foreign_seen = 0, non_finite_seen = 0;
    bool second_seen = false, alarm_seen = false, slaves_alarm_seen = false;
    std::int64_t last_counts_log = 0;
    while (!housekeeping_stop.load()) {
      fixture_mailbox_.Collect();
      trajectory_mailbox_.Collect();
      if (const std::uint32_t resets = report.master_resets.load(r); resets != resets_seen) {
        spdlog::info(
            "master {:08x} (re)appeared at seq {}: proxy re-initialised at its position "
            "({} re-initialisation(s) so far)",
            report.master_source.load(r), report.master_seq.load(r), resets);
        resets_seen = resets;
      }
      if (const std::uint32_t losses = report.master_losses.load(r); losses != losses_seen) {
        spdlog::warn("master lost: no state for {} ms; no commands until it reappears",
                     config_.proxy.master_timeout_ms);
        losses_seen = losses;
      }
      if (const bool second = report.second_master.load(r); second != second_seen) {
        if (second) {
          spdlog::warn(
              "a second master {:08x} publishes on master/state: ignored while master "
              "{:08x} is alive (two master_node on one domain and namespace, or a "
              "foreign writer); ProxyState.second_master reports it",
              report.second_master_source.load(r), report.master_source.load(r));
        } else {
          spdlog::info("the second master {:08x} is silent", report.second_master_source.load(r));
        }
        second_seen = second;
      }
      const std::int64_t now = rt::MonotonicNs();
      if (now - last_counts_log > 1'000'000'000) {  // Counters: one line a second at most.
        const std::uint32_t foreign = report.master_foreign.load(r);
        const std::uint32_t non_finite = report.master_non_finite.load(r);
        if (foreign != foreign_seen || non_finite != non_finite_seen) {
          spdlog::warn("master samples ignored: {} of another source, {} non-finite (since start)",
                       foreign, non_finite);
          foreign_seen = foreign;
          non_finite_seen = non_finite;
          last_counts_log = now;
        }
      }
      if (const bool alarm = report.passivity_alarm.load(r); alarm != alarm_seen) {
        if (alarm) {
          spdlog::warn(
              "passivity alarm: the proxy's passivity controller holds back the master's "
              "motion above passivity.alarm limits; ProxyState.passivity_alarm is set");
        } else {
          spdlog::info("passivity alarm cleared");
        }
        alarm_seen = alarm;
      }
      if (const bool alarm = report.slaves_passivity_alarm.load(r); alarm != slaves_alarm_seen) {
        if (alarm) {
          spdlog::warn(
              "passivity alarm of the slave channels: the proxy's passivity controllers damp "
              "the slaves' forces above passivity.alarm limits; "
              "ProxyState.slaves_passivity_alarm is set");
        } else {
          spdlog::info("passivity alarm of the slave channels cleared");
        }
        slaves_alarm_seen = alarm;
      }
      const std::uint32_t slave_losses = report.slave_losses.load(r);
      const std::uint32_t active = report.slaves_active.load(r);
      if (slave_losses != slave_losses_seen) {
        spdlog::warn(
            "slave lost: no slave state for {} ms ({} loss(es) so far); its force is "
            "left out, guidance goes on",
            config_.proxy.slave_timeout_ms, slave_losses);
        slave_losses_seen = slave_losses;
      }
      if (active != active_seen) {
        spdlog::info("slaves heard: {}", active);
        active_seen = active;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  });

  context_.EnterLoop();  // SCHED_FIFO and CPU of realtime.proxy (docs/realtime.md).
  std::int64_t last_idle_publish = 0;
  while (true) {
    std::int64_t now = rt::MonotonicNs();
    if (context_.ShouldStop(now)) break;

    // Take: every master sample available (the supervisor keeps the newest acceptable one), and
    // the slave samples queued since the last cycle.
    bool got = master_reader_->WaitTake(in, 0.01);
    now = rt::MonotonicNs();
    for (int taken = 0; got;) {
      core::AcceptMasterSample(params_, state, dds::ToProxyMasterSample(in, now));
      if (++taken >= kMaxMasterDrain) break;
      got = master_reader_->TakeOne(in);
    }
    while (slave_ring_.Pop(slave)) core::AcceptSlaveSample(params_, state, slave);
    adopt_updates();

    // Step.
    const core::ProxySupervisorOutput step =
        core::StepProxySupervisor(params_, *field, selection, state, now);
    report.Store(state);

    // Write.
    if (step.command) {
      cmd.seq(++command_seq);
      cmd.stamp_ns(rt::MonotonicNs());
      cmd.source_id(source_id);
      cmd.master_seq(step.master_seq);
      cmd.master_stamp_ns(step.master_stamp_ns);
      cmd.master_receive_ns(step.master_arrival_ns);
      dds::FromVec3(step.force_on_master, cmd.force());
      dds::FromEnergyPacket(step.energy, cmd);
      command_writer_->Write(cmd);
      publish_state(cmd.stamp_ns());
    } else if (now - last_idle_publish > 100'000'000) {  // 10 Hz so monitors see the proxy.
      last_idle_publish = now;
      publish_state(now);
    }
  }
  housekeeping_stop.store(true);
  housekeeping.join();
  spdlog::info(
      "steps {} master resets {} master samples ignored: {} non-finite, {} of another "
      "source, {} repeated, {} backlog; fixture rev {} trajectory rev {}",
      state.steps, state.master_resets, state.master_non_finite, state.master_foreign,
      state.master_duplicates, state.master_backlog_dropped, fixture_revision, trajectory_revision);
  spdlog::info(
      "passivity: budget {:.6f} J, {:.6f} J of master steps withheld, {} alarm(s), {} "
      "epoch(s), energy packets rejected: {} invalid, {} decreasing",
      core::Budget(state.energy), state.withheld_energy, state.monitor.alarms,
      state.energy.epochs_started, state.energy.rejected_invalid, state.energy.rejected_decreasing);
  for (int i = 0; i < state.slaves_used; ++i) {
    const core::ProxySlaveSlot& s = state.slaves[static_cast<std::size_t>(i)];
    spdlog::info(
        "passivity of slave {}: budget {:.6f} J, {:.6f} J dissipated, active in {} of {} "
        "steps, {} epoch(s), energy packets rejected: {} invalid, {} decreasing",
        s.slave_id, core::Budget(s.energy), s.dissipated, s.port_active_steps, s.port_steps,
        s.energy.epochs_started, s.energy.rejected_invalid, s.energy.rejected_decreasing);
  }
  return 0;
}

}  // namespace teleop::proxy_node
