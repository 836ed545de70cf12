# Generated from idl/FixtureCommand.idl: do not edit. Regenerate with
#   cmake --build build --target ros2_msgs_generate && build/tests/ros2_msgs_generate ros2/teleop_msgs/msg
# Monitor -> proxy (rt/teleop/fixture/command), reliable, transient-local.
# Selects the fixture at run time; the gains are the configuration's (engine section), fixed
# while the proxy runs.

uint64 revision  # Newer revisions replace older ones (CLOCK_MONOTONIC ns of issue).
int64 stamp_ns
uint8 fixture  # teleop::dds::FixtureCode.
bool speed_guidance
