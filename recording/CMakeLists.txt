# Demonstration recordings (section VI.C): the file format, its validation and atomic writing.
file(GLOB teleop_recording_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(teleop_recording ${teleop_recording_sources})
target_include_directories(teleop_recording PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(teleop_recording PUBLIC teleop_core PRIVATE teleop_warnings)
set_target_properties(teleop_recording PROPERTIES POSITION_INDEPENDENT_CODE ON)
