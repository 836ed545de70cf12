// The `ros2_mirror` section (config_loader/include/teleop/config/ros2_mirror_config.hpp,
// docs/ros2.md): off by default, read as given, and one test per error, each naming the key, the
// expected and the found value.
#include "config_errors.hpp"

#include <teleop/config/config.hpp>

#include <gtest/gtest.h>

#include <string>

namespace teleop::config {
namespace {

TEST(Ros2MirrorConfig, OffByDefaultAndReadAsGiven) {
  const TeleopConfig d = LoadConfigText("{}");
  EXPECT_FALSE(d.ros2_mirror.enabled);
  EXPECT_EQ(d.ros2_mirror.rate_hz, 30.0);
  EXPECT_EQ(d.ros2_mirror.frame_id, "world");
  const TeleopConfig c =
      LoadConfigText("ros2_mirror: {enabled: true, rate_hz: 60, frame_id: base_link}");
  EXPECT_TRUE(c.ros2_mirror.enabled);
  EXPECT_EQ(c.ros2_mirror.rate_hz, 60.0);
  EXPECT_EQ(c.ros2_mirror.frame_id, "base_link");
}

TEST(Ros2MirrorConfig, RateOutsideItsRangeNamesTheKey) {
  ExpectError("ros2_mirror: {rate_hz: 0}", "ros2_mirror.rate_hz: expected");
  ExpectError("ros2_mirror: {rate_hz: 1000}", "found 1000");
}

TEST(Ros2MirrorConfig, FrameIdMustBeATf2FrameName) {
  ExpectError("ros2_mirror: {frame_id: ''}", "ros2_mirror.frame_id: expected a tf2 frame name");
  ExpectError("ros2_mirror: {frame_id: /world}", "found '/world'");
  ExpectError("ros2_mirror: {frame_id: 'my frame'}", "found 'my frame'");
}

// With DDS Security the mirror reads with the keystore and writes in the clear (docs/ros2.md).
TEST(Ros2MirrorConfig, EnabledIsAcceptedWithDdsSecurity) {
  EXPECT_EQ(ErrorOf("ros2_mirror: {enabled: true}\ndds: {security_dir: keys}"), "");
}

TEST(Ros2MirrorConfig, UnknownKeyIsAnError) { ExpectError("ros2_mirror: {rate: 10}", "rate"); }

}  // namespace
}  // namespace teleop::config
