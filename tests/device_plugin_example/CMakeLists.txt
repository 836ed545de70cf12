# An out-of-tree device plugin, as a lab would write one for its own driver (docs/devices.md).
# Built by the test DevicePlugin.OutOfTreeBuild against the INSTALLED plugin header only (the
# component device_plugin needs nothing else: no Eigen, no Fast DDS):
#   cmake -S tests/device_plugin_example -B /tmp/x -DCMAKE_PREFIX_PATH=<teleop install prefix>
cmake_minimum_required(VERSION 3.16)
project(example_device_plugin LANGUAGES C)

find_package(teleop REQUIRED COMPONENTS device_plugin)
add_library(example_device MODULE example_device.c)
target_link_libraries(example_device PRIVATE teleop::device_plugin)
set_target_properties(example_device PROPERTIES C_STANDARD 99 C_VISIBILITY_PRESET hidden)
target_compile_options(example_device PRIVATE -Wall -Wextra -Werror)
target_link_libraries(example_device PRIVATE m)
