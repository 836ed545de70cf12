# Generated from idl/ForceCommand.idl: do not edit. Regenerate with
#   cmake --build build --target ros2_msgs_generate && build/tests/ros2_msgs_generate ros2/teleop_msgs/msg
# Proxy -> master, 1 kHz (rt/teleop/master/force_command). Plain, bounded.

uint64 seq  # Starts at 1, +1 per command of this source.
int64 stamp_ns  # Send time, CLOCK_MONOTONIC of the proxy's host, ns.
uint32 source_id  # Random per process.
uint64 master_seq  # MasterState.seq this command answers.
int64 master_stamp_ns  # MasterState.stamp_ns this command answers.
float64[3] force  # f_cm to render on the master, N.
uint32 energy_epoch  # Sender's energy epoch; 0: none yet (a fresh node).
uint32 energy_ack_epoch  # Epoch of the last MasterState packet the sender received.
float64 energy_in  # J into the channel at the sender's port this epoch, cumulative.
float64 energy_out  # J out of the channel at the sender's port this epoch, cumulative.
int64 master_receive_ns  # When the proxy received that MasterState, proxy's clock, ns (t2); 0: unknown.
