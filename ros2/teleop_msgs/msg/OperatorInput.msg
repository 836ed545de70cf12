# Generated from idl/OperatorInput.idl: do not edit. Regenerate with
#   cmake --build build --target ros2_msgs_generate && build/tests/ros2_msgs_generate ros2/teleop_msgs/msg
# View -> simulated master (rt/teleop/master/operator_input), ~60 Hz, best effort.
# The pointer of `teleop view` in place of the simulated operator's hand: the hand force becomes
# k (target - x_m) - b xdot_m while fresh samples arrive (sim/pointer_hand.hpp, docs/view.md);
# `clutch` presses the simulated device's clutch button while fresh samples say so.
# Plain, bounded. Units SI; stamps are CLOCK_MONOTONIC nanoseconds of the host.

int64 stamp_ns  # Source time, CLOCK_MONOTONIC, ns.
uint32 source_id  # Random per process.
uint64 seq  # Starts at 1, +1 per sample.
float64[3] target  # Where the pointer pulls the master, m.
float64 stiffness  # k of the pointer's spring, N/m (clamped by the master).
float64 damping  # b, N s/m (clamped by the master).
bool active  # False: the pointer lets go (the scripted hand resumes).
bool clutch  # The page holds the clutch (buttons bit 0) while fresh.
