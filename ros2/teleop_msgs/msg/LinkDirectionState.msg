# Generated from idl/LinkState.idl: do not edit. Regenerate with
#   cmake --build build --target ros2_msgs_generate && build/tests/ros2_msgs_generate ros2/teleop_msgs/msg
# link_node -> monitors (rt/teleop/link/state), 10 Hz, reliable, transient-local. The emulated
# link's statistics and its parameters in force (docs/link.md). Plain, bounded. Direction 0 is
# A -> B (domain A: dds.domain, the master's side), direction 1 is B -> A.

float64 delay  # One-way delay d, s.
float64 jitter  # Jitter j, s (uniform half-width or normal sigma).
uint8 jitter_kind  # 0 uniform, 1 normal (link::JitterKind).
float64 loss  # Stationary loss rate.
uint8 loss_model  # 0 independent, 1 Gilbert-Elliott (link::LossModel).
float64 burst_length  # Gilbert-Elliott mean burst, samples.
bool reorder
float64 duplicate  # Probability of a second copy.
float64 bandwidth  # Bytes/s, 0: unlimited.
float64 queue_bytes
uint64 received  # Samples taken from the source domain.
uint64 forwarded  # Copies written to the other domain (duplicates included).
uint64 dropped_loss  # Lost by the loss model.
uint64 dropped_queue  # Tail-dropped by the bandwidth queue.
uint64 dropped_overflow  # No free slot in the emulator's preallocated queue.
uint64 duplicated  # Second copies made.
uint64 bytes  # Payload bytes forwarded (CDR + kHeaderBytes per copy).
uint64[24] delay_histogram
float64 delay_mean  # s, since start.
float64 delay_max  # s, since start.
float64 lateness_mean  # s, since start.
float64 lateness_max  # s, since start.
uint64 late_over_100us  # Copies written more than 100 us after their release.
