# Message types: C++ generated at build time by fastddsgen into the build tree (never committed).
# -typeros2 mangles the type names as ROS 2 does (teleop_msgs::msg::dds_::MasterState_).
find_program(FASTDDSGEN fastddsgen REQUIRED)

set(teleop_msgs_types MasterState ForceCommand ProxyState SlaveState FixtureCommand Trajectory
                      SlaveCommand
                      LinkState LinkCommand OperatorInput)
set(teleop_msgs_out ${CMAKE_CURRENT_BINARY_DIR}/generated/teleop_msgs/msg)
file(MAKE_DIRECTORY ${teleop_msgs_out})

set(teleop_msgs_sources)
foreach(type ${teleop_msgs_types})
  set(outputs ${teleop_msgs_out}/${type}.h ${teleop_msgs_out}/${type}.cxx
              ${teleop_msgs_out}/${type}PubSubTypes.h ${teleop_msgs_out}/${type}PubSubTypes.cxx)
  add_custom_command(
    OUTPUT ${outputs}
    COMMAND ${FASTDDSGEN} -typeros2 -replace -cs -d ${teleop_msgs_out}
            ${CMAKE_CURRENT_SOURCE_DIR}/${type}.idl
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${type}.idl
    COMMENT "fastddsgen ${type}.idl"
    VERBATIM)
  list(APPEND teleop_msgs_sources ${teleop_msgs_out}/${type}.cxx ${teleop_msgs_out}/${type}PubSubTypes.cxx)
endforeach()

add_library(teleop_msgs STATIC ${teleop_msgs_sources})
# Consumers include <teleop_msgs/msg/MasterStatePubSubTypes.h>; the generated files include
# each other by bare name, hence the second directory.
target_include_directories(teleop_msgs SYSTEM PUBLIC
                           $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/generated>
                           $<BUILD_INTERFACE:${teleop_msgs_out}>)
target_link_libraries(teleop_msgs PUBLIC fastrtps fastcdr)
set_target_properties(teleop_msgs PROPERTIES POSITION_INDEPENDENT_CODE ON)

# The standard ROS 2 types of the optional mirrors (idl/ros2, docs/ros2.md): already in rosidl's
# DDS spelling, so no -typeros2. A library of its own: the teleop_msgs types do not change.
set(teleop_ros2_std_out ${CMAKE_CURRENT_BINARY_DIR}/generated/ros2_std)
file(MAKE_DIRECTORY ${teleop_ros2_std_out})
set(teleop_ros2_std_sources ${teleop_ros2_std_out}/StandardMsgs.cxx
                            ${teleop_ros2_std_out}/StandardMsgsPubSubTypes.cxx)
add_custom_command(
  OUTPUT ${teleop_ros2_std_sources} ${teleop_ros2_std_out}/StandardMsgs.h
         ${teleop_ros2_std_out}/StandardMsgsPubSubTypes.h
  COMMAND ${FASTDDSGEN} -replace -cs -d ${teleop_ros2_std_out}
          ${CMAKE_CURRENT_SOURCE_DIR}/ros2/StandardMsgs.idl
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/ros2/StandardMsgs.idl
  COMMENT "fastddsgen ros2/StandardMsgs.idl"
  VERBATIM)
add_library(teleop_ros2_std_msgs STATIC ${teleop_ros2_std_sources})
target_include_directories(teleop_ros2_std_msgs SYSTEM PUBLIC ${teleop_ros2_std_out})
target_link_libraries(teleop_ros2_std_msgs PUBLIC fastrtps fastcdr)
set_target_properties(teleop_ros2_std_msgs PROPERTIES POSITION_INDEPENDENT_CODE ON)
