# The small real-time library shared by the nodes, the benchmarks, the teleop CLI and the tests:
# the monotonic clock and the periodic wait (clock.hpp), the callback -> loop hand-over slots
# (slots.hpp), the SIGINT/SIGTERM stop request (signals.hpp), child processes (process.hpp), the
# loop statistics and the optional LoopProbe of a measured loop (loop_stats.hpp, loop_probe.hpp),
# the real-time options: SCHED_FIFO, mlockall, CPU affinity (realtime.hpp, docs/realtime.md).
# No DDS, no YAML, no Eigen.
find_package(Threads REQUIRED)
add_library(teleop_rt STATIC src/signals.cpp src/process.cpp src/realtime.cpp)
target_include_directories(teleop_rt PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(teleop_rt PUBLIC Threads::Threads PRIVATE teleop_warnings)
