#include "proxy_node.hpp"

#include <teleop/core/engine.hpp>
#include <teleop/dds/clock.hpp>
#include <teleop/dds/convert.hpp>

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <thread>

namespace teleop::proxy_node {

using teleop_msgs::msg::FixtureCommand;
using teleop_msgs::msg::ForceCommand;
using teleop_msgs::msg::MasterState;
using teleop_msgs::msg::ProxyState;
using teleop_msgs::msg::SlaveState;
using teleop_msgs::msg::Trajectory;

ProxyNode::ProxyNode(const dds::NodeContext& context)
    : context_(context), config_(context.config), listener_params_(context.config.engine) {
  participant_ = std::make_unique<dds::Participant>(config_.dds, "teleop_proxy");
  command_writer_ = participant_->MakeWriter<ForceCommand>();
  state_writer_ = participant_->MakeWriter<ProxyState>();
  master_reader_ = participant_->MakeReader<MasterState>();  // Polled by the loop.
  slave_reader_ = participant_->MakeReader<SlaveState>(
      [this](const SlaveState& msg) { OnSlaveState(msg); });
  fixture_reader_ = participant_->MakeReader<FixtureCommand>(
      [this](const FixtureCommand& msg) { OnFixtureCommand(msg); });
  trajectory_reader_ = participant_->MakeReader<Trajectory>(
      [this](const Trajectory& msg) { OnTrajectory(msg); });
}

ProxyNode::~ProxyNode() {
  trajectory_reader_.reset();
  fixture_reader_.reset();
  slave_reader_.reset();
  master_reader_.reset();
  state_writer_.reset();
  command_writer_.reset();
  participant_.reset();
}

void ProxyNode::OnSlaveState(const SlaveState& msg) {
  // Listener thread (calls serialised by the reader): only copies into the slave's slot.
  if (!dds::AllFinite(msg.force_on_proxy())) {
    slaves_rejected_.fetch_add(1, std::memory_order_relaxed);
    return;
  }
  const std::int64_t now = dds::MonotonicNs();
  int slot = -1;
  for (int i = 0; i < slots_used_; ++i) {
    if (slot_ids_[static_cast<std::size_t>(i)] == msg.slave_id()) slot = i;
  }
  if (slot < 0) {
    if (slots_used_ >= config::kMaxSlaves) {
      slaves_rejected_.fetch_add(1, std::memory_order_relaxed);
      return;
    }
    slot = slots_used_;
    slot_ids_[static_cast<std::size_t>(slot)] = msg.slave_id();
    ++slots_used_;
  }
  const auto i = static_cast<std::size_t>(slot);
  // Two processes with one slave id: the second is ignored while the first is alive (its force
  // would otherwise alternate in the sum); a restarted slave is adopted once the old one is silent.
  const std::int64_t timeout_ns = static_cast<std::int64_t>(config_.proxy.slave_timeout_ms * 1e6);
  if (slot_sources_[i] != 0 && msg.source_id() != slot_sources_[i] &&
      now - slot_rx_ns_[i] <= timeout_ns) {
    slaves_rejected_.fetch_add(1, std::memory_order_relaxed);
    return;
  }
  slot_sources_[i] = msg.source_id();
  slot_rx_ns_[i] = now;
  SlaveSample sample;
  sample.msg = msg;
  sample.rx_ns = now;
  slave_slots_[i].Store(sample);
}

void ProxyNode::OnFixtureCommand(const FixtureCommand& msg) {
  if (msg.revision() <= fixture_revision_seen_.load()) return;
  auto update = std::make_unique<FixtureUpdate>();
  update->params = listener_params_;
  const std::string problem = dds::FromMessage(msg, update->selection, update->params);
  if (!problem.empty()) {
    spdlog::warn("fixture command rejected: {}", problem);
    return;
  }
  update->revision = msg.revision();
  listener_params_ = update->params;
  fixture_revision_seen_.store(msg.revision());
  spdlog::info("fixture command {}: {} speed guidance {}{}", msg.revision(),
               core::ToString(update->selection.kind), update->selection.speed_guidance ? "on" : "off",
               msg.set_gains() ? " (new gains)" : "");
  fixture_mailbox_.Post(std::move(update));
}

void ProxyNode::OnTrajectory(const Trajectory& msg) {
  if (msg.revision() <= trajectory_revision_seen_.load()) return;
  config::TrajectoryConfig trajectory = config_.trajectory;
  std::string problem = dds::FromMessage(msg, trajectory);
  auto update = std::make_unique<TrajectoryUpdate>();
  if (problem.empty()) {
    try {
      update->field = config::BuildGuidanceField(trajectory);
    } catch (const std::exception& e) {
      problem = e.what();
    }
  }
  if (!problem.empty()) {
    spdlog::warn("trajectory {} rejected: {}", msg.revision(), problem);
    return;
  }
  update->revision = msg.revision();
  trajectory_revision_seen_.store(msg.revision());
  spdlog::info("trajectory {}: {} curve, {} speed", msg.revision(), msg.curve_type(), msg.speed_type());
  trajectory_mailbox_.Post(std::move(update));
}

int ProxyNode::Run() {
  const std::int64_t timeout_ns = static_cast<std::int64_t>(config_.proxy.master_timeout_ms * 1e6);
  const double nominal_dt = 1.0 / config_.master.rate_hz;
  const double ramp_time = std::max(config_.engine.switch_ramp_time, 1e-3);

  core::EngineParams params = config_.engine;
  core::FixtureSelection selection = config_.fixture;
  std::shared_ptr<const core::GuidanceField> field = config::BuildGuidanceField(config_.trajectory);
  std::unique_ptr<FixtureUpdate> fixture_update;  // Loop-owned; swapped through the mailbox.
  std::unique_ptr<TrajectoryUpdate> trajectory_update;
  unsigned long long fixture_revision = 0, trajectory_revision = 0;

  core::EngineState engine;
  dds::ProxyStatus status = dds::ProxyStatus::kWaitingForMaster;
  std::uint32_t master_source = 0;
  std::uint64_t master_seq = 0;
  std::int64_t master_stamp = 0;
  std::int64_t last_master_rx = 0;
  std::uint32_t resets = 0;
  std::uint64_t non_finite = 0, steps = 0;
  // Force continuity across trajectory and gain changes: the step is faded out over the ramp.
  core::Vec3 continuity_offset = core::Vec3::Zero();
  double continuity_remaining = 0.0;
  bool pending_continuity = false;
  core::Vec3 last_force = core::Vec3::Zero();

  // Slaves: the loop's copies of the slots, and who was heard / lost.
  const std::int64_t slave_timeout_ns =
      static_cast<std::int64_t>(config_.proxy.slave_timeout_ms * 1e6);
  std::array<SlaveSample, config::kMaxSlaves> slaves{};
  std::array<unsigned long, config::kMaxSlaves> slave_seen{};
  std::array<bool, config::kMaxSlaves> slave_live{};
  core::Vec3 slave_force = core::Vec3::Zero();
  std::uint8_t slaves_active = 0, slaves_lost = 0;
  std::uint32_t slave_losses = 0;
  std::uint32_t master_buttons = 0;
  // Sum of -force_scale f_slave over the slaves heard within slave_timeout_ms (docs/slave.md).
  auto combine_slaves = [&](std::int64_t now) {
    slave_force.setZero();
    slaves_active = slaves_lost = 0;
    for (std::size_t i = 0; i < slaves.size(); ++i) {
      slave_slots_[i].TryLoadNewer(slaves[i], slave_seen[i]);
      if (slave_seen[i] == 0) continue;  // Never heard.
      const bool live = now - slaves[i].rx_ns <= slave_timeout_ns;
      if (live) {
        slave_force += dds::ToVec3(slaves[i].msg.force_on_proxy());
        ++slaves_active;
      } else {
        ++slaves_lost;
        if (slave_live[i]) ++slave_losses;
      }
      slave_live[i] = live;
    }
    slaves_active_.store(slaves_active, std::memory_order_relaxed);
    slave_losses_.store(slave_losses, std::memory_order_relaxed);
  };

  const std::uint32_t source_id = dds::NewSourceId();
  std::uint64_t command_seq = 0, state_seq = 0;
  MasterState in;
  ForceCommand cmd;
  ProxyState out;
  core::EngineOutput result;

  auto publish_state = [&](std::int64_t now) {
    out.seq(++state_seq);
    out.stamp_ns(now);
    out.source_id(source_id);
    out.master_seq(master_seq);
    dds::FromVec3(engine.proxy_position, out.position());
    dds::FromVec3(engine.proxy_velocity, out.velocity());
    out.s(result.guidance.s);
    dds::FromVec3(result.guidance.direction, out.delta_d());
    out.v_d(result.guidance.speed);
    out.k_s(result.k_S);
    dds::FromVec3(last_force, out.force_on_master());
    out.fixture(dds::FixtureCode(selection.kind));
    out.speed_guidance(selection.speed_guidance);
    out.status(static_cast<std::uint8_t>(status));
    out.trajectory_revision(trajectory_revision);
    out.fixture_revision(fixture_revision);
    out.master_resets(resets);
    out.master_buttons(master_buttons);
    dds::FromVec3(slave_force, out.slave_force());
    out.slaves_active(slaves_active);
    out.slaves_lost(slaves_lost);
    out.slave_losses(slave_losses);
    out.slaves_rejected(slaves_rejected_.load(std::memory_order_relaxed));
    state_writer_->Write(out);
  };

  // Updates from the listeners (try_lock: never blocks).
  auto adopt_updates = [&] {
      if (fixture_mailbox_.TryTake(fixture_update) && fixture_update) {
        selection = fixture_update->selection;  // The engine fades the switching step itself.
        if (!(fixture_update->params.coupling.stiffness == params.coupling.stiffness &&
              fixture_update->params.coupling.damping == params.coupling.damping)) {
          pending_continuity = true;
        }
        params = fixture_update->params;
        fixture_revision = fixture_update->revision;
      }
      if (trajectory_mailbox_.TryTake(trajectory_update) && trajectory_update) {
        field.swap(trajectory_update->field);  // The old field goes back to the mailbox holder.
        trajectory_revision = trajectory_update->revision;
        core::OnGuidanceChanged(engine);
        pending_continuity = true;
      }
  };

  // Frees what the loop replaced, outside the loop.
  std::atomic<bool> housekeeping_stop{false};
  std::thread housekeeping([&] {
    std::uint32_t losses_seen = 0, active_seen = 0;
    while (!housekeeping_stop.load()) {
      fixture_mailbox_.Collect();
      trajectory_mailbox_.Collect();
      // Slave events, logged here so the loop never logs.
      const std::uint32_t losses = slave_losses_.load(), active = slaves_active_.load();
      if (losses != losses_seen) {
        spdlog::warn("slave lost: no slave state for {} ms ({} loss(es) so far); its force is "
                     "left out, guidance goes on", config_.proxy.slave_timeout_ms, losses);
        losses_seen = losses;
      }
      if (active != active_seen) {
        spdlog::info("slaves heard: {}", active);
        active_seen = active;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  });

  std::int64_t last_idle_publish = 0;
  while (true) {
    std::int64_t now = dds::MonotonicNs();
    if (context_.ShouldStop(now)) break;

    const bool got = master_reader_->WaitTake(in, 0.01);
    now = dds::MonotonicNs();
    if (!got) {
      combine_slaves(now);  // Keeps the slave table (and its report) current without a master.
      if (status == dds::ProxyStatus::kTracking && now - last_master_rx > timeout_ns) {
        status = dds::ProxyStatus::kMasterLost;
        last_force.setZero();
        master_buttons = 0;
        spdlog::warn("master lost: no state for {} ms; no commands until it reappears",
                     config_.proxy.master_timeout_ms);
      }
      adopt_updates();
      if (now - last_idle_publish > 100'000'000) {  // 10 Hz so monitors see the proxy.
        last_idle_publish = now;
        publish_state(now);
      }
      continue;
    }
    if (!dds::AllFinite(in.position()) || !dds::AllFinite(in.velocity())) {
      ++non_finite;
      continue;
    }
    const bool reappeared = status != dds::ProxyStatus::kTracking ||
                            in.source_id() != master_source || in.seq() <= master_seq ||
                            now - last_master_rx > timeout_ns;
    double dt = nominal_dt;
    if (reappeared) {
      if (status == dds::ProxyStatus::kTracking && in.seq() <= master_seq &&
          in.source_id() == master_source) {
        continue;  // A duplicate or reordered sample of the same master: ignore it.
      }
      core::ResetEngine(engine, dds::ToVec3(in.position()), selection);
      continuity_offset.setZero();
      continuity_remaining = 0.0;
      ++resets;
      status = dds::ProxyStatus::kTracking;
      master_source = in.source_id();
      spdlog::info("master {:08x} (re)appeared at seq {}: proxy re-initialised at its position",
                   in.source_id(), in.seq());
    } else {
      dt = std::clamp(static_cast<double>(in.stamp_ns() - master_stamp) * 1e-9, 0.0,
                      params.max_step);
      if (dt <= 0.0) continue;
    }
    master_seq = in.seq();
    master_stamp = in.stamp_ns();
    last_master_rx = now;

    adopt_updates();

    master_buttons = in.buttons();
    combine_slaves(now);
    core::EngineInput input;
    input.master_position = dds::ToVec3(in.position());
    input.master_velocity = dds::ToVec3(in.velocity());
    input.external_force = slave_force;
    input.dt = dt;
    result = core::StepEngine(params, *field, selection, engine, input);
    ++steps;
    core::Vec3 force = result.valid ? result.force_on_master : core::Vec3::Zero();
    if (pending_continuity) {
      pending_continuity = false;
      continuity_offset = last_force - force;
      continuity_remaining = ramp_time;
    }
    if (continuity_remaining > 0.0) {
      force += continuity_offset * (continuity_remaining / ramp_time);
      continuity_remaining = std::max(0.0, continuity_remaining - dt);
    }
    last_force = force;

    cmd.seq(++command_seq);
    cmd.stamp_ns(dds::MonotonicNs());
    cmd.source_id(source_id);
    cmd.master_seq(in.seq());
    cmd.master_stamp_ns(in.stamp_ns());
    dds::FromVec3(force, cmd.force());
    command_writer_->Write(cmd);
    publish_state(cmd.stamp_ns());
  }
  housekeeping_stop.store(true);
  housekeeping.join();
  spdlog::info("steps {} master resets {} non-finite master samples {} fixture rev {} trajectory rev {}",
               steps, resets, non_finite, fixture_revision, trajectory_revision);
  return 0;
}

}  // namespace teleop::proxy_node
