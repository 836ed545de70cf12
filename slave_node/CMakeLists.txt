# The node as a library (slave_node and setup_node run it) and its executable.
add_library(teleop_slave_node STATIC slave_node.cpp)
target_include_directories(teleop_slave_node PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(teleop_slave_node PUBLIC teleop_dds PRIVATE teleop_warnings)
add_executable(slave_node main.cpp)
target_link_libraries(slave_node PRIVATE teleop_slave_node teleop_warnings)
