<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>teleop_msgs</name>
  <version>0.1.0</version>
  <description>
    Message types of the DDS haptic teleoperation system (rt/teleop/... topics), generated from
    its idl/*.idl: build this package in a ROS 2 workspace and `ros2 topic echo
    /teleop/master/state` decodes the nodes' samples. Code-free: only .msg files.
  </description>
  <maintainer email="teleop@example.org">teleop</maintainer>
  <license>Apache-2.0</license>

  <buildtool_depend>ament_cmake</buildtool_depend>
  <buildtool_depend>rosidl_default_generators</buildtool_depend>
  <exec_depend>rosidl_default_runtime</exec_depend>
  <member_of_group>rosidl_interface_packages</member_of_group>

  <export>
    <build_type>ament_cmake</build_type>
  </export>
</package>
