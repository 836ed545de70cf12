#pragma once
// The mirrors to standard ROS 2 types (docs/ros2.md, "Mirrors to standard types"): what each of
// our states becomes as geometry_msgs PoseStamped, TwistStamped and WrenchStamped, and under
// which ROS 2 topic name. Pure conversions (no DDS entity); `teleop ros2-mirror`
// (mirror_command.cpp) subscribes, decimates and writes them.

#include <MasterState.h>
#include <ProxyState.h>
#include <SlaveState.h>
#include <StandardMsgs.h>

#include <cstdint>
#include <string>

namespace teleop::tools::mirror {

/// The three mirrored messages of one state.
struct Mirrored {
  geometry_msgs::msg::dds_::PoseStamped_ pose;
  geometry_msgs::msg::dds_::TwistStamped_ twist;
  geometry_msgs::msg::dds_::WrenchStamped_ wrench;
};

/// builtin_interfaces/Time of `ns` since the epoch (sec may be negative; nanosec in [0, 1e9)).
builtin_interfaces::msg::dds_::Time_ TimeOf(std::int64_t ns);

/// The DDS topic of a mirror: "rt/" + name_space + "/teleop/" + part + "/" + kind, e.g.
/// "rt/teleop/master/pose" (ROS 2: /teleop/master/pose). part: "master", "proxy", "slave_<id>";
/// kind: "pose", "twist", "wrench".
std::string MirrorTopic(const std::string& name_space, const std::string& part,
                        const std::string& kind);

/// Master: pose.position = position (m), orientation identity (the tool's position only);
/// twist.linear = velocity (m/s); wrench.force = applied_force (N, rendered on the hand).
Mirrored FromMaster(const teleop_msgs::msg::MasterState& m, const std::string& frame_id,
                    std::int64_t stamp_ns);
/// Proxy: position, velocity, wrench.force = force_on_master (N, f_cm).
Mirrored FromProxy(const teleop_msgs::msg::ProxyState& m, const std::string& frame_id,
                   std::int64_t stamp_ns);
/// Slave: position, velocity, wrench.force = contact_force (N, of the environment on the tool).
Mirrored FromSlave(const teleop_msgs::msg::SlaveState& m, const std::string& frame_id,
                   std::int64_t stamp_ns);

}  // namespace teleop::tools::mirror
