# Generated from idl/LinkCommand.idl: do not edit. Regenerate with
#   cmake --build build --target ros2_msgs_generate && build/tests/ros2_msgs_generate ros2/teleop_msgs/msg
# CLI -> link_node (rt/teleop/link/command), reliable, transient-local: changes the impairment
# of a running link (`teleop link set`, docs/link.md). Only the fields whose bit is set in
# `fields` change; the result is validated whole (link::ImpairmentParams::Validate) and refused
# as a whole, reported in LinkState.last_command_ok.

uint64 revision  # Newer revisions replace older ones (unique per command).
int64 stamp_ns
uint32 link_id  # link.id addressed; 0: every link.
uint8 directions  # Bit 0: A -> B, bit 1: B -> A.
uint32 fields  # link_node::LinkField bits (link_node/include/teleop/link_node/wire.hpp).
float64 delay  # s.
float64 jitter  # s.
uint8 jitter_kind  # 0 uniform, 1 normal.
float64 loss
uint8 loss_model  # 0 independent, 1 Gilbert-Elliott.
float64 burst_length  # Samples.
bool reorder
float64 duplicate
float64 bandwidth  # Bytes/s, 0: unlimited.
float64 queue_bytes
