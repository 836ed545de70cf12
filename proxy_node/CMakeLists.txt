add_executable(proxy_node main.cpp proxy_node.cpp)
target_link_libraries(proxy_node PRIVATE teleop_dds teleop_recording teleop_warnings)
