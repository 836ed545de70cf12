# The node as a library (proxy_node and setup_node run it) and its executable.
add_library(teleop_proxy_node STATIC proxy_node.cpp)
target_include_directories(teleop_proxy_node PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(teleop_proxy_node PUBLIC teleop_dds teleop_recording PRIVATE teleop_warnings)
add_executable(proxy_node main.cpp)
target_link_libraries(proxy_node PRIVATE teleop_proxy_node teleop_warnings)
