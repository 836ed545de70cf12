#pragma once
// Conversions between messages and core types: the only place where both meet.

#include <teleop/core/clock_sync.hpp>
#include <teleop/core/master_safety.hpp>
#include <teleop/core/passivity.hpp>
#include <teleop/core/proxy_supervisor.hpp>
#include <teleop/core/slave_supervisor.hpp>
#include <teleop/core/trajectory_spec.hpp>
#include <teleop/dds/topics.hpp>

#include <array>
#include <cmath>
#include <cstdint>
#include <string>

namespace teleop::dds {

inline core::Vec3 ToVec3(const std::array<double, 3>& a) noexcept {
  return core::Vec3(a[0], a[1], a[2]);
}
inline void FromVec3(const core::Vec3& v, std::array<double, 3>& a) noexcept {
  a[0] = v.x();
  a[1] = v.y();
  a[2] = v.z();
}
inline bool AllFinite(const std::array<double, 3>& a) noexcept {
  return std::isfinite(a[0]) && std::isfinite(a[1]) && std::isfinite(a[2]);
}

/// The IDL edge of the trajectory description (core/trajectory_spec.hpp), the only place where
/// it meets teleop_msgs::msg::Trajectory. Description -> message; a `recording` curve is not
/// sent (a path means nothing on another machine): recording::ResolveRecording turns it into the
/// polyline and sampled speed first, else core::ParameterError naming trajectory.curve.type.
/// The demonstration options and guidance.min_direction_norm are not on the wire.
teleop_msgs::msg::Trajectory ToMessage(const core::TrajectorySpec& trajectory,
                                       unsigned long long revision);
/// Largest magnitude of any number in a Trajectory message (m, m/s, 1/m, turns, cycles, rad).
constexpr double kMaxTrajectoryValue = 1e6;
/// Message -> description: the wire's members of `out` are replaced, the others kept (the
/// receiver's own demonstration options and min_direction_norm). Returns "" or a message naming
/// the malformed field (`out` untouched then); the geometry is validated by whoever builds the
/// field (core::BuildGuidanceField). A `recording` kind is refused: a path from the network is
/// never read.
std::string FromMessage(const teleop_msgs::msg::Trajectory& msg, core::TrajectorySpec& out);

/// Fixture selection -> message.
teleop_msgs::msg::FixtureCommand ToMessage(const core::FixtureSelection& selection,
                                           unsigned long long revision);
/// Message -> fixture selection. Returns "" or what is wrong (unknown fixture code); `selection`
/// untouched then.
std::string FromMessage(const teleop_msgs::msg::FixtureCommand& msg,
                        core::FixtureSelection& selection);

/// Energy packet (time-domain passivity, docs/passivity.md) of a message -> core. Copied as is:
/// core::ReceivePacket rejects and counts non-finite, negative and decreasing energies.
core::EnergyPacket ToEnergyPacket(const teleop_msgs::msg::MasterState& msg) noexcept;
core::EnergyPacket ToEnergyPacket(const teleop_msgs::msg::ForceCommand& msg) noexcept;
/// MasterState -> the proxy supervisor's sample (proxy_node's edge; validated by
/// core::AcceptMasterSample). `arrival_ns`: CLOCK_MONOTONIC of its reception, ns.
core::ProxyMasterSample ToProxyMasterSample(const teleop_msgs::msg::MasterState& msg,
                                            std::int64_t arrival_ns) noexcept;
/// ForceCommand -> the master's command (master_node's edge): the four timestamps of the clock
/// exchange included (`arrival_ns`: the master's clock at reception, t4).
core::MasterCommand ToMasterCommand(const teleop_msgs::msg::ForceCommand& msg,
                                    std::int64_t arrival_ns) noexcept;
/// ProxyState -> the slave supervisor's sample (slave_node's edge), with the proxy's estimate of
/// one slave's clock (slaves in turn). `arrival_ns`: the slave's clock at reception, ns.
core::ProxySample ToProxySample(const teleop_msgs::msg::ProxyState& msg,
                                std::int64_t arrival_ns) noexcept;
/// SlaveCommand -> the slave supervisor's scale command (slave_node's edge).
core::ScaleCommand ToScaleCommand(const teleop_msgs::msg::SlaveCommand& msg) noexcept;
/// SlaveState -> the proxy's slave sample (proxy_node's edge), with the echo of the proxy state.
core::ProxySlaveSample ToProxySlaveSample(const teleop_msgs::msg::SlaveState& msg,
                                          std::int64_t arrival_ns) noexcept;

/// A clock estimate on the wire: offset, delay, uncertainty in ns; uncertainty < 0: none. `about`
/// is the source the estimate is about (0: none).
core::ClockEstimate ToClockEstimate(std::uint32_t about, long long offset_ns, long long delay_ns,
                                    long long uncertainty_ns) noexcept;
/// The wire's uncertainty of an estimate: -1 when invalid.
inline long long WireUncertainty(const core::ClockEstimate& e) noexcept {
  return e.valid ? e.uncertainty_ns : -1;
}
/// core -> the clock fields of the states (the estimate the sender computed at stamp_ns).
void FromClockEstimate(const core::MasterSafetyOutput& out,
                       teleop_msgs::msg::MasterState& msg) noexcept;
void FromClockEstimate(const core::SlaveClockReport& report,
                       teleop_msgs::msg::ProxyState& msg) noexcept;
void FromClockEstimate(const core::SlaveSupervisorOutput& out,
                       teleop_msgs::msg::SlaveState& msg) noexcept;

/// core -> the message's energy fields.
void FromEnergyPacket(const core::EnergyPacket& packet,
                      teleop_msgs::msg::MasterState& msg) noexcept;
void FromEnergyPacket(const core::EnergyPacket& packet,
                      teleop_msgs::msg::ForceCommand& msg) noexcept;
/// The slave's packet (SlaveState: its channel with the proxy it follows).
core::EnergyPacket ToEnergyPacket(const teleop_msgs::msg::SlaveState& msg) noexcept;
void FromEnergyPacket(const core::EnergyPacket& packet, teleop_msgs::msg::SlaveState& msg) noexcept;
/// ProxyState's slave channel of this state (one slave per state, in turn): the packet and
/// whom it is about.
void ToSlaveChannelPacket(const teleop_msgs::msg::ProxyState& msg, core::EnergyPacket& packet,
                          std::uint32_t& slave_id, std::uint32_t& source_id) noexcept;
void FromSlaveEnergyReport(const core::SlaveEnergyReport& report,
                           teleop_msgs::msg::ProxyState& msg) noexcept;

}  // namespace teleop::dds
