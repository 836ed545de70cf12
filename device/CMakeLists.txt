# The device interface of the master (docs/devices.md): the C++ interface, the C ABI of device
# plugins and its loader, the simulated and the replay device.
add_library(teleop_device STATIC src/device.cpp src/simulated_device.cpp src/replay_device.cpp
            src/plugin_device.cpp src/make_device.cpp)
target_include_directories(teleop_device PUBLIC
                           $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(teleop_device PUBLIC teleop_core teleop_sim teleop_config
                      PRIVATE teleop_recording ${CMAKE_DL_LIBS} teleop_warnings)
# The simulated plugin links the device and simulator libraries into a shared object.
set_target_properties(teleop_device teleop_sim teleop_config PROPERTIES
                      POSITION_INDEPENDENT_CODE ON)

# libteleop_device_simulated.so: the simulated device behind the C ABI (tested through it).
add_library(teleop_device_simulated MODULE plugins/simulated_plugin.cpp)
target_link_libraries(teleop_device_simulated PRIVATE teleop_device teleop_warnings)
set_target_properties(teleop_device_simulated PROPERTIES
                      PREFIX "lib" C_VISIBILITY_PRESET hidden CXX_VISIBILITY_PRESET hidden
                      VISIBILITY_INLINES_HIDDEN ON)
target_link_options(teleop_device_simulated PRIVATE "LINKER:--exclude-libs,ALL")

# Loads a plugin through the ABI and steps it (used by the out-of-tree plugin test).
add_executable(teleop_device_check device_check.cpp)
target_link_libraries(teleop_device_check PRIVATE teleop_device teleop_warnings)

# The plugin header alone, the contract for out-of-tree plugins (C, no dependency): installed as
# teleop::device_plugin (tests/device_plugin_example; cmake/TeleopInstall.cmake installs it all).
add_library(teleop_device_plugin INTERFACE)
target_include_directories(teleop_device_plugin INTERFACE
                           $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
