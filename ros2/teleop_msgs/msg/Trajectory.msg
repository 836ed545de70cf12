# Generated from idl/Trajectory.idl: do not edit. Regenerate with
#   cmake --build build --target ros2_msgs_generate && build/tests/ros2_msgs_generate ros2/teleop_msgs/msg
# Guidance curve and speed profile (rt/teleop/trajectory), reliable, transient-local.
# The wire form of teleop::core::TrajectorySpec (core/trajectory_spec.hpp), converted in
# dds/src/convert.cpp only; no recording kind (it is resolved before sending). Not a 1 kHz type,
# so sequences are allowed here.

uint64 revision  # Newer revisions replace older ones (CLOCK_MONOTONIC ns of issue).
int64 stamp_ns
string curve_type  # line | circle | helix | polyline
float64[3] start
float64[3] end
float64[3] centre
float64[3] normal
float64[3] base
float64[3] axis
float64[3] reference
float64 radius
float64 pitch
float64 turns
float64[] points  # polyline samples, x y z flattened, m.
bool closed
string speed_type  # constant | cosine | sampled | axis_cosine
float64 speed
float64 mean
float64 amplitude
float64 cycles
float64 phase
float64[] speed_s
float64[] speed_values
float64[3] speed_origin
float64[3] speed_axis
float64 x_start
float64 x_end
float64 correction_gain  # k_e, 1/m.
float64 window_length  # m.
