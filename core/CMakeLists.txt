# The pure core: the mathematics of the paper. Eigen only: no DDS, no YAML, no I/O.
add_library(teleop_core
  src/types.cpp
  src/curve.cpp
  src/speed_profile.cpp
  src/guidance_field.cpp
  src/fixtures.cpp
  src/engine.cpp
  src/master_plant.cpp
)
target_include_directories(teleop_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(teleop_core PUBLIC Eigen3::Eigen PRIVATE teleop_warnings)
set_target_properties(teleop_core PROPERTIES POSITION_INDEPENDENT_CODE ON)
