#pragma once
// Conversions between messages and core/config types: the only place where both meet.

#include <teleop/config/config.hpp>
#include <teleop/core/passivity.hpp>
#include <teleop/dds/topics.hpp>

#include <array>
#include <cmath>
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

/// Trajectory section of the configuration -> message (`recording` curves/speeds are sent as the
/// polyline / sampled profile they were loaded into: not supported yet, throws ConfigError).
teleop_msgs::msg::Trajectory ToMessage(const config::TrajectoryConfig& trajectory,
                                       unsigned long long revision);
/// Largest magnitude of any number in a Trajectory message (m, m/s, 1/m, turns, cycles, rad).
constexpr double kMaxTrajectoryValue = 1e6;
/// Message -> trajectory configuration (validated later by BuildGuidanceField). Every number must
/// be finite and within kMaxTrajectoryValue. Returns "" or a message naming the malformed field.
std::string FromMessage(const teleop_msgs::msg::Trajectory& msg, config::TrajectoryConfig& out);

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
/// core -> the message's energy fields.
void FromEnergyPacket(const core::EnergyPacket& packet, teleop_msgs::msg::MasterState& msg) noexcept;
void FromEnergyPacket(const core::EnergyPacket& packet, teleop_msgs::msg::ForceCommand& msg) noexcept;

}  // namespace teleop::dds
