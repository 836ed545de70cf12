# The node as a library (master_node and setup_node run it) and its executable.
add_library(teleop_master_node STATIC master_node.cpp)
target_include_directories(teleop_master_node PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(teleop_master_node PUBLIC teleop_dds teleop_device teleop_rt
                      PRIVATE teleop_warnings)
add_executable(master_node main.cpp)
target_link_libraries(master_node PRIVATE teleop_master_node teleop_warnings)
