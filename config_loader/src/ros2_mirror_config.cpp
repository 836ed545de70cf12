#include <teleop/config/ros2_mirror_config.hpp>

#include <cctype>

namespace teleop::config {

void AppendRos2MirrorProblems(const Ros2MirrorConfig& mirror, std::vector<std::string>& problems) {
  // tf2 frame ids: no leading '/', letters, digits, '_' and '/' (REP 105 names like base_link).
  bool frame_ok = !mirror.frame_id.empty() && mirror.frame_id.front() != '/';
  for (const char c : mirror.frame_id) {
    frame_ok = frame_ok && (std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '/');
  }
  if (!frame_ok) {
    problems.push_back(
        "ros2_mirror.frame_id: expected a tf2 frame name ([A-Za-z0-9_/], not starting with '/', "
        "e.g. world), found '" +
        mirror.frame_id + "'");
  }
}

}  // namespace teleop::config
