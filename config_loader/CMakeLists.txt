# Loads the YAML configuration into the core's parameter structs (kept out of the pure core).
# One table per section (src/sections.hpp) drives the reader, the checks and docs/configuration.md.
add_library(teleop_config src/config.cpp src/schema.cpp src/sim_params.cpp src/link_config.cpp
            src/ros2_mirror_config.cpp src/realtime_config.cpp src/hosts_config.cpp)
target_include_directories(teleop_config PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(teleop_config PUBLIC teleop_core teleop_dds_settings teleop_sim_params teleop_link
                      PRIVATE yaml-cpp teleop_warnings)
