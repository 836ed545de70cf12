#pragma once
// Key `ros2_mirror` of the configuration: the optional mirrors of the master's, the proxy's and
// each slave's state to standard ROS 2 types (geometry_msgs PoseStamped, TwistStamped,
// WrenchStamped), so RViz and ROS tools see the tool without teleop_msgs (docs/ros2.md). A process
// of its own (`teleop ros2-mirror`, started by `teleop launch` when enabled), never a 1 kHz loop.

#include <string>
#include <vector>

namespace teleop::dds {
struct DdsConfig;
}

namespace teleop::config {

struct Ros2MirrorConfig {
  bool enabled = false;            ///< `teleop launch` starts `teleop ros2-mirror`.
  double rate_hz = 30.0;           ///< Mirrored messages per second and stream (decimated), Hz.
  std::string frame_id = "world";  ///< header.frame_id of every mirrored message.
};

/// The rule no single key states: frame_id a non-empty ROS frame name. "ros2_mirror.KEY:
/// expected ..., found". (With DDS Security the mirror reads with the keystore and writes the
/// mirrors in the clear: docs/ros2.md.)
void AppendRos2MirrorProblems(const Ros2MirrorConfig& mirror, std::vector<std::string>& problems);

}  // namespace teleop::config
