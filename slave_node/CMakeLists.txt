add_executable(slave_node main.cpp slave_node.cpp)
target_link_libraries(slave_node PRIVATE teleop_dds teleop_warnings)
