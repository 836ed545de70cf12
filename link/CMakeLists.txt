# The link emulator's impairment model (docs/link.md): pure C++ on the core's ProblemList, no DDS,
# no I/O. link_node/ runs it between two DDS domains; tests/link/ checks its statistics.
add_library(teleop_link src/impairment.cpp src/frame.cpp)
target_include_directories(teleop_link PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(teleop_link PUBLIC teleop_core PRIVATE teleop_warnings)
