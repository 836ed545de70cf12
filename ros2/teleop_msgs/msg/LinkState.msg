# Generated from idl/LinkState.idl: do not edit. Regenerate with
#   cmake --build build --target ros2_msgs_generate && build/tests/ros2_msgs_generate ros2/teleop_msgs/msg
# link_node -> monitors (rt/teleop/link/state), 10 Hz, reliable, transient-local. The emulated
# link's statistics and its parameters in force (docs/link.md). Plain, bounded. Direction 0 is
# A -> B (domain A: dds.domain, the master's side), direction 1 is B -> A.

uint64 seq  # Starts at 1.
int64 stamp_ns  # CLOCK_MONOTONIC of the link_node, ns.
uint32 source_id  # Random per process.
uint32 link_id  # link.id of the configuration.
uint32 domain_a
uint32 domain_b
uint64 seed  # link.seed: the impairment models' generator.
uint64 last_command_revision  # Revision of the last LinkCommand handled, 0: none.
bool last_command_ok  # It passed validation and is in force.
uint32 commands_applied
uint32 commands_rejected
teleop_msgs/LinkDirectionState[2] direction  # [0] A -> B, [1] B -> A.
