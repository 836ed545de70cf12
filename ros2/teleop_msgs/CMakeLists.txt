# ROS 2 message package of the teleoperation system: build it in a ROS 2 workspace (colcon build
# --packages-select teleop_msgs). Not part of the project's own build; the .msg files are
# generated from idl/*.idl and kept in step by tests/ros2/ros2_msgs_test.cpp.
cmake_minimum_required(VERSION 3.8)
project(teleop_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)

# Every .msg of msg/ (one per IDL struct; a new IDL type needs no edit here).
file(GLOB teleop_msgs_files RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} CONFIGURE_DEPENDS msg/*.msg)
list(SORT teleop_msgs_files)
rosidl_generate_interfaces(${PROJECT_NAME} ${teleop_msgs_files})

ament_export_dependencies(rosidl_default_runtime)
ament_package()
