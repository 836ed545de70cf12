# Loads the YAML configuration into the core's parameter structs (kept out of the pure core).
add_library(teleop_config src/config.cpp src/human_operator_params.cpp)
target_include_directories(teleop_config PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(teleop_config PUBLIC teleop_core PRIVATE teleop_recording yaml-cpp teleop_warnings)
