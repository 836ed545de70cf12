add_executable(master_node main.cpp master_node.cpp)
target_link_libraries(master_node PRIVATE teleop_dds teleop_device teleop_rt teleop_warnings)
