# The link emulator (docs/link.md). teleop_link_wire: LinkState / LinkCommand <-> the model's
# parameters, shared with `teleop link`. link_node: the process between two DDS domains.
add_library(teleop_link_wire STATIC src/wire.cpp)
target_include_directories(teleop_link_wire PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(teleop_link_wire PUBLIC teleop_link teleop_msgs PRIVATE teleop_warnings)

add_executable(link_node main.cpp link_node.cpp datagram_relay.cpp)
target_link_libraries(link_node PRIVATE teleop_link_wire teleop_dds teleop_rt teleop_warnings)
