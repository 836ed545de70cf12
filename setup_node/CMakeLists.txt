add_executable(setup_node main.cpp)
target_link_libraries(setup_node PRIVATE teleop_master_node teleop_proxy_node teleop_slave_node
                      teleop_warnings)
