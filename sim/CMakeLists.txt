# Simulated operators, the in-process lockstep simulator (headless runs, section V) and the
# section VI experiments. Every source in src/ belongs to the library.
file(GLOB teleop_sim_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(teleop_sim ${teleop_sim_sources})
target_include_directories(teleop_sim PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(teleop_sim PUBLIC teleop_core teleop_sim_params teleop_recording PRIVATE teleop_warnings)

# The simulated person's parameters alone (core only): the configuration loader reads them.
add_library(teleop_sim_params src/params/human_operator_params.cpp)
target_include_directories(teleop_sim_params PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(teleop_sim_params PUBLIC teleop_core PRIVATE teleop_warnings)
