set(teleop_cli_sources teleop_main.cpp sim_commands.cpp)
if(TELEOP_BUILD_DDS AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/dds_commands.cpp)
  list(APPEND teleop_cli_sources dds_commands.cpp)
  set(teleop_cli_dds ON)
endif()
add_executable(teleop ${teleop_cli_sources})
target_link_libraries(teleop PRIVATE teleop_sim teleop_config CLI11::CLI11 teleop_warnings)
if(teleop_cli_dds)
  target_link_libraries(teleop PRIVATE teleop_dds)
  target_compile_definitions(teleop PRIVATE TELEOP_WITH_DDS=1)
endif()
target_compile_definitions(teleop PRIVATE
  TELEOP_CONFIG_DIR="${CMAKE_SOURCE_DIR}/config"
  TELEOP_TOOLS_DIR="${CMAKE_SOURCE_DIR}/tools")
