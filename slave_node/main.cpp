// build/bin/slave_node: for now a simulated slave that follows the proxy position through a
// first-order lag (time constant 10 ms) in free space (zero contact force). The full slave with
// its own coupling comes later.
//
// Real-time contract per cycle (1 ms at 1 kHz): load the latest proxy state (try_lock), step the
// lag, publish. No allocation, no logging in the loop.
#include <teleop/dds/clock.hpp>
#include <teleop/dds/convert.hpp>
#include <teleop/dds/node_main.hpp>
#include <teleop/dds/participant.hpp>
#include <teleop/dds/slots.hpp>

#include <spdlog/spdlog.h>

#include <cmath>

namespace {

using teleop_msgs::msg::ProxyState;
using teleop_msgs::msg::SlaveState;
namespace dds = teleop::dds;
namespace core = teleop::core;

constexpr double kFollowTimeConstant = 0.01;  // s.

int RunSlave(const dds::NodeContext& context) {
  const auto& config = context.config;
  const std::int64_t period_ns = static_cast<std::int64_t>(std::llround(1e9 / config.slave.rate_hz));
  const double dt = static_cast<double>(period_ns) * 1e-9;
  const std::int64_t timeout_ns = static_cast<std::int64_t>(config.slave.proxy_timeout_ms * 1e6);
  const double alpha = 1.0 - std::exp(-dt / kFollowTimeConstant);

  dds::LatestSlot<ProxyState> latest;
  auto participant = std::make_unique<dds::Participant>(config.dds, "teleop_slave");
  auto writer = participant->MakeWriter<SlaveState>();
  auto reader = participant->MakeReader<ProxyState>(
      [&latest](const ProxyState& msg) { latest.Store(msg); });

  const std::uint32_t source_id = dds::NewSourceId();
  core::Vec3 position = config.initial_master_position;
  core::Vec3 velocity = core::Vec3::Zero();
  core::Vec3 target = position;
  ProxyState proxy;
  SlaveState msg;
  unsigned long seen = 0;
  std::int64_t last_proxy_ns = 0;
  bool have_proxy = false;
  std::uint64_t seq = 0, overruns = 0;
  dds::SlaveStatus reported = dds::SlaveStatus::kWaitingForProxy;

  std::int64_t deadline = dds::MonotonicNs();
  while (true) {
    const std::int64_t now = dds::MonotonicNs();
    if (context.ShouldStop(now)) break;
    if (latest.TryLoadNewer(proxy, seen) && dds::AllFinite(proxy.position()) &&
        proxy.status() == static_cast<std::uint8_t>(dds::ProxyStatus::kTracking)) {
      target = dds::ToVec3(proxy.position());
      last_proxy_ns = now;
      have_proxy = true;
    }
    dds::SlaveStatus status = dds::SlaveStatus::kWaitingForProxy;
    if (have_proxy) {
      status = now - last_proxy_ns <= timeout_ns ? dds::SlaveStatus::kFollowing
                                                 : dds::SlaveStatus::kProxyLost;
    }
    const core::Vec3 previous = position;
    if (status == dds::SlaveStatus::kFollowing) position += alpha * (target - position);
    velocity = (position - previous) / dt;

    msg.seq(++seq);
    msg.stamp_ns(now);
    msg.source_id(source_id);
    dds::FromVec3(position, msg.position());
    dds::FromVec3(velocity, msg.velocity());
    dds::FromVec3(core::Vec3::Zero(), msg.contact_force());
    msg.status(static_cast<std::uint8_t>(status));
    writer->Write(msg);
    reported = status;

    deadline += period_ns;
    const std::int64_t after = dds::MonotonicNs();
    if (after > deadline + 5 * period_ns) {  // Far behind: skip, do not burst.
      ++overruns;
      deadline = after;
    } else {
      dds::SleepUntilNs(deadline);
    }
  }
  spdlog::info("cycles {} overruns {} last status {}", seq, overruns, dds::ToString(reported));
  reader.reset();
  writer.reset();
  participant.reset();
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  return teleop::dds::RunNodeMain(argc, argv, "slave_node",
                          "Simulated slave node: follows rt/<ns>/teleop/proxy/state, publishes "
                          "rt/<ns>/teleop/slave/state.",
                          RunSlave);
}
