# Cross-vendor interoperability (docs/ros2.md): a reader of Eclipse Cyclone DDS typed from the
# ROS 2 message package the way rosidl would (msg_to_idl.cmake: module dds_, struct X_, @final),
# against a `teleop launch`. Skipped when Cyclone DDS is not installed.
find_package(CycloneDDS QUIET)
if(NOT CycloneDDS_FOUND OR NOT COMMAND idlc_generate)
  message(STATUS "Cyclone DDS not found: the cross-vendor test (CycloneInterop) is not built "
                 "(Debian: apt-get install cyclonedds-dev cyclonedds-tools)")
  return()
endif()
enable_language(C)

file(GLOB teleop_ros2_msgs CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/ros2/teleop_msgs/msg/*.msg)
set(teleop_cyclone_idls)
foreach(msg ${teleop_ros2_msgs})
  get_filename_component(name ${msg} NAME_WE)
  # msg_to_idl.cmake maps primitive fields only: a type with nested messages (LinkState) is left
  # out; the test reads the streams and writes the commands, none of which nests.
  file(STRINGS ${msg} nested REGEX "^[ ]*teleop_msgs/")
  if(nested)
    message(STATUS "CycloneInterop: ${name}.msg has nested types, not given to idlc")
    continue()
  endif()
  set(idl ${CMAKE_CURRENT_BINARY_DIR}/idl/${name}_.idl)
  add_custom_command(
    OUTPUT ${idl}
    COMMAND ${CMAKE_COMMAND} -DMSG=${msg} -DOUT=${idl} -P ${CMAKE_CURRENT_SOURCE_DIR}/msg_to_idl.cmake
    DEPENDS ${msg} ${CMAKE_CURRENT_SOURCE_DIR}/msg_to_idl.cmake
    COMMENT "msg_to_idl ${name}.msg"
    VERBATIM)
  list(APPEND teleop_cyclone_idls ${idl})
endforeach()
# Every type through idlc (the .msg spelling is valid DDS IDL); C sources built without our
# warning flags (generated code).
idlc_generate(TARGET teleop_cyclone_idl FILES ${teleop_cyclone_idls})
# The standard ROS 2 types of the mirrors (idl/ros2: already in rosidl's DDS spelling).
idlc_generate(TARGET teleop_cyclone_std_idl FILES ${CMAKE_SOURCE_DIR}/idl/ros2/StandardMsgs.idl)
add_library(teleop_cyclone_types STATIC)
target_link_libraries(teleop_cyclone_types PUBLIC teleop_cyclone_idl teleop_cyclone_std_idl
                      CycloneDDS::ddsc)

add_executable(cyclone_interop_test cyclone_interop_test.cpp
                                    ${CMAKE_SOURCE_DIR}/tests/integration/process.cpp)
target_include_directories(cyclone_interop_test PRIVATE ${CMAKE_SOURCE_DIR}/tests/integration)
target_link_libraries(cyclone_interop_test PRIVATE teleop_cyclone_types teleop_rt
                      GTest::gtest_main teleop_warnings)
set_target_properties(cyclone_interop_test PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
target_compile_definitions(cyclone_interop_test PRIVATE TELEOP_TEST_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
                                                        TELEOP_TEST_BIN_DIR="${CMAKE_BINARY_DIR}/bin")
add_dependencies(cyclone_interop_test master_node proxy_node slave_node teleop)
gtest_discover_tests(cyclone_interop_test DISCOVERY_TIMEOUT 60
  PROPERTIES TIMEOUT 60 LABELS integration RUN_SERIAL TRUE
             ENVIRONMENT "TELEOP_SOURCE_DIR=${CMAKE_SOURCE_DIR}")
