# The pure core: the mathematics of the paper. Eigen only: no DDS, no YAML, no I/O.
file(GLOB teleop_core_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(teleop_core ${teleop_core_sources})
target_include_directories(teleop_core PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(teleop_core PUBLIC Eigen3::Eigen PRIVATE teleop_warnings)
set_target_properties(teleop_core PROPERTIES POSITION_INDEPENDENT_CODE ON)
