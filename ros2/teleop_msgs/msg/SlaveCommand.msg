# Generated from idl/SlaveCommand.idl: do not edit. Regenerate with
#   cmake --build build --target ros2_msgs_generate && build/tests/ros2_msgs_generate ros2/teleop_msgs/msg
# CLI -> slaves (rt/teleop/slave/command), reliable, transient-local (the newest 16 kept).
# Changes a slave's motion scale at run time (docs/slave.md): the slave re-takes its anchor with
# the new scale when it next follows (at once, or on clutch release), so nothing jumps.

uint64 revision  # Newer revisions replace older ones (CLOCK_MONOTONIC ns of issue).
int64 stamp_ns
uint32 slave_id  # The `slaves[].id` addressed; 0: every slave.
float64[3] scale  # New motion scale per axis, finite and > 0.
