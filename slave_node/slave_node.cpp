#include "slave_node.hpp"

#include <teleop/core/slave.hpp>
#include <teleop/dds/clock.hpp>
#include <teleop/dds/convert.hpp>

#include <spdlog/spdlog.h>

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
// The function LoadConfig checks the slaves with (config.hpp): the filter runs at slave.rate_hz.
core::SlaveChannelParams ChannelParams(const config::SlaveConfig& slave,
                                       const config::SlaveNodeConfig& node) {
  return config::SlaveChannelParamsFor(slave, node);
}
}  // namespace

SlaveNode::SlaveNode(const dds::NodeContext& context)
    : context_(context),
      config_(context.config),
      slave_(context.config.slaves.at(static_cast<std::size_t>(context.slave_index))),
      channel_params_(ChannelParams(slave_, config_.slave)) {
  try {
    channel_params_.Validate().ThrowIfAny();
    filter_ = core::DesignTremorFilter(channel_params_.tremor);
  } catch (const core::ParameterError& e) {
    throw config::ConfigError("slaves[id " + std::to_string(slave_.id) +
                              "].tremor with slave.rate_hz " +
                              core::FormatNumber(config_.slave.rate_hz) + ": " + e.what());
  }
  participant_ =
      std::make_unique<dds::Participant>(config_.dds, "teleop_slave_" + std::to_string(slave_.id));
  state_writer_ = participant_->MakeWriter<SlaveState>();
  proxy_reader_ = participant_->MakeReader<ProxyState>(
      [this](const ProxyState& msg) { latest_proxy_.Store(msg); });
  command_reader_ = participant_->MakeReader<SlaveCommand>(
      [this](const SlaveCommand& msg) { OnCommand(msg); });
}

void SlaveNode::OnCommand(const SlaveCommand& msg) {
  // Listener thread: validate, log, hand over. Commands for other slaves are not ours.
  if (msg.slave_id() != 0 && msg.slave_id() != static_cast<std::uint32_t>(slave_.id)) return;
  if (msg.revision() <= command_revision_) return;
  command_revision_ = msg.revision();
  const core::Vec3 scale = dds::ToVec3(msg.scale());
  core::MotionScalingParams check;
  check.scale = scale;
  const core::ProblemList problems = check.Validate();
  if (!problems.empty()) {
    spdlog::warn("slave command {} rejected: scale {}: expected finite factors > 0 per axis",
                 msg.revision(), core::FormatVector(scale));
    return;
  }
  spdlog::info("slave command {}: motion scale {} (taken with a new anchor when following)",
               msg.revision(), core::FormatVector(scale));
  latest_command_.Store(msg);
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
  const std::int64_t timeout_ns = static_cast<std::int64_t>(config_.slave.proxy_timeout_ms * 1e6);
  core::Vec3 scale = channel_params_.scaling.scale;  // Changed at run time by slave commands.
  spdlog::info(
      "slave {}: scale {}, K_2 {} N/m, B_2 {} N s/m, force scale {}, tremor filter {}, "
      "wall {}",
      slave_.id, core::FormatVector(scale), channel_params_.coupling.stiffness,
      channel_params_.coupling.damping, channel_params_.coupling.force_scale,
      channel_params_.tremor.enabled ? "on" : "off", slave_.wall.enabled ? "on" : "off");

  // Reporter: logs what the loop counted, so the loop never logs.
  std::mutex report_mutex;
  std::condition_variable report_cv;
  bool report_done = false;
  std::thread reporter([&] {
    std::uint8_t status_seen = 255;
    std::unique_lock<std::mutex> lock(report_mutex);
    while (!report_cv.wait_for(lock, std::chrono::milliseconds(50), [&] { return report_done; })) {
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
  core::SlaveChannelState channel;
  core::SlavePlantState plant;
  plant.position = slave_.initial_position;
  const std::uint32_t source_id = dds::NewSourceId();
  ProxyState proxy;
  SlaveCommand command;
  unsigned long command_seen = 0;
  SlaveState msg;
  msg.slave_id(static_cast<std::uint32_t>(slave_.id));
  unsigned long seen = 0;
  bool have_proxy = false;      // A tracking proxy state arrived at least once.
  bool proxy_tracking = false;  // The latest proxy state says it is tracking a master.
  bool clutch = false;
  std::uint32_t proxy_source = 0;
  std::uint64_t proxy_seq = 0;
  std::int64_t last_proxy_ns = 0;  // Arrival (loop time) of the last valid tracking state.
  core::Vec3 proxy_position = core::Vec3::Zero();
  std::uint64_t seq = 0, overruns = 0, non_finite = 0, losses = 0;
  std::uint64_t position_limited = 0, speed_limited = 0, force_limited = 0;
  bool was_lost = false;

  std::int64_t deadline = dds::MonotonicNs();
  while (true) {
    const std::int64_t now = dds::MonotonicNs();
    if (context_.ShouldStop(now)) break;

    std::uint8_t flags = 0;
    // A new scale (validated by the listener); the channel re-anchors with it, so no jump.
    if (latest_command_.TryLoadNewer(command, command_seen)) scale = dds::ToVec3(command.scale());
    bool new_source = false;
    if (latest_proxy_.TryLoadNewer(proxy, seen)) {
      if (!dds::AllFinite(proxy.position())) {
        ++non_finite;
        flags |= dds::SlaveFlags::kNonFiniteInput;
      } else {
        proxy_seq = proxy.seq();
        proxy_tracking = proxy.status() == static_cast<std::uint8_t>(dds::ProxyStatus::kTracking);
        if (proxy_tracking) {
          // A restarted proxy (new source) may start elsewhere: hold one step so the channel
          // re-takes its anchor there instead of jumping.
          new_source = have_proxy && proxy.source_id() != proxy_source;
          proxy_source = proxy.source_id();
          proxy_position = dds::ToVec3(proxy.position());
          clutch = (proxy.master_buttons() & dds::kClutchButton) != 0;
          last_proxy_ns = now;
          have_proxy = true;
        }
      }
    }
    const bool lost = have_proxy && (now - last_proxy_ns > timeout_ns || !proxy_tracking);
    if (lost && !was_lost) ++losses;
    was_lost = lost;
    dds::SlaveStatus status = dds::SlaveStatus::kWaitingForProxy;
    if (have_proxy) {
      status = lost ? dds::SlaveStatus::kProxyLost
                    : (clutch ? dds::SlaveStatus::kClutched : dds::SlaveStatus::kFollowing);
    }

    core::SlaveChannelInput input;
    input.proxy_position = proxy_position;
    input.proxy_alive = have_proxy && !lost && !new_source;
    input.clutch = clutch;
    input.slave_position = plant.position;
    input.slave_velocity = plant.velocity;
    input.dt = dt;
    const core::SlaveChannelOutput out =
        core::StepSlaveChannel(channel_params_, filter_, scale, channel, input);
    core::StepSlavePlant(slave_.plant, slave_.wall, plant, out.coupling_force, dt);
    if (!plant.position.allFinite() || !plant.velocity.allFinite()) {
      // Cannot happen with validated parameters; never publish NaN: restart at rest.
      plant = core::SlavePlantState{};
      plant.position = out.target;
    }

    if (out.holding) flags |= dds::SlaveFlags::kHolding;
    if (out.position_limited) {
      flags |= dds::SlaveFlags::kPositionLimited;
      ++position_limited;
    }
    if (out.speed_limited) {
      flags |= dds::SlaveFlags::kSpeedLimited;
      ++speed_limited;
    }
    if (out.force_limited) {
      flags |= dds::SlaveFlags::kForceLimited;
      ++force_limited;
    }

    msg.seq(++seq);
    msg.stamp_ns(now);
    msg.source_id(source_id);
    msg.proxy_seq(proxy_seq);
    dds::FromVec3(plant.position, msg.position());
    dds::FromVec3(plant.velocity, msg.velocity());
    dds::FromVec3(plant.contact_force, msg.contact_force());
    dds::FromVec3(out.target, msg.target());
    dds::FromVec3(out.coupling_force, msg.coupling_force());
    dds::FromVec3(out.force_on_proxy, msg.force_on_proxy());
    dds::FromVec3(scale, msg.scale());
    msg.status(static_cast<std::uint8_t>(status));
    msg.flags(flags);
    state_writer_->Write(msg);

    status_.store(static_cast<std::uint8_t>(status), std::memory_order_relaxed);
    cycles_.store(seq, std::memory_order_relaxed);
    non_finite_.store(non_finite, std::memory_order_relaxed);
    proxy_losses_.store(losses, std::memory_order_relaxed);
    position_limited_.store(position_limited, std::memory_order_relaxed);
    speed_limited_.store(speed_limited, std::memory_order_relaxed);
    force_limited_.store(force_limited, std::memory_order_relaxed);

    if (dds::WaitForNextPeriod(deadline, period_ns)) {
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
      "slave {}: cycles {} overruns {} proxy losses {} non-finite proxy samples {}; "
      "cycles limited: position {} speed {} force {}; last status {}; position {} m",
      slave_.id, cycles_.load(), overruns_.load(), proxy_losses_.load(), non_finite_.load(),
      position_limited_.load(), speed_limited_.load(), force_limited_.load(),
      dds::ToString(static_cast<dds::SlaveStatus>(status_.load())),
      core::FormatVector(plant.position));
  return 0;
}

}  // namespace teleop::slave_node
