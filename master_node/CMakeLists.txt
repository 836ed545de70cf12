# Loop measurement (loop_stats.hpp, and the LoopProbe of loop_probe.hpp) shared with
# bench/raw_pingpong and the tests (header only).
add_library(teleop_loop_stats INTERFACE)
target_include_directories(teleop_loop_stats INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})

add_executable(master_node main.cpp master_node.cpp)
target_link_libraries(master_node PRIVATE teleop_dds teleop_device teleop_loop_stats teleop_warnings)
