set(teleop_cli_sources teleop_main.cpp sim_commands.cpp cli_reference.cpp)
if(TELEOP_BUILD_DDS AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/dds_commands.cpp)
  list(APPEND teleop_cli_sources dds_commands.cpp launch_command.cpp record_command.cpp
       keys_command.cpp mcap_commands.cpp link_command.cpp doctor_command.cpp doctor_checks.cpp
       mirror_command.cpp mirror.cpp hosts.cpp)
  set(teleop_cli_dds ON)
endif()
# `teleop bench` runs the programs of bench/ (and reads the allocation counter's files).
if(TELEOP_BUILD_DDS AND TELEOP_BUILD_BENCH AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench_command.cpp)
  list(APPEND teleop_cli_sources bench_command.cpp bench_runs.cpp bench_report.cpp
       bench_delay.cpp bench_observers.cpp bench_realtime.cpp bench_security.cpp)
  set(teleop_cli_bench ON)
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/experiment_commands.cpp)
  list(APPEND teleop_cli_sources experiment_commands.cpp)
  set(teleop_cli_experiments ON)
endif()
add_executable(teleop ${teleop_cli_sources})
if(teleop_cli_bench)
  find_package(nlohmann_json 3 REQUIRED)
  target_link_libraries(teleop PRIVATE nlohmann_json::nlohmann_json teleop_alloc_counter_format
                        yaml-cpp)
  target_compile_definitions(teleop PRIVATE TELEOP_WITH_BENCH=1
    TELEOP_BENCH_DIR="${CMAKE_BINARY_DIR}/bench" TELEOP_BIN_DIR="${CMAKE_BINARY_DIR}/bin")
endif()
if(teleop_cli_experiments)
  target_compile_definitions(teleop PRIVATE TELEOP_WITH_EXPERIMENTS=1)
endif()
target_link_libraries(teleop PRIVATE teleop_sim teleop_config teleop_rt CLI11::CLI11 teleop_warnings)
if(teleop_cli_dds)
  target_link_libraries(teleop PRIVATE teleop_dds teleop_recording teleop_mcap teleop_link_wire
                        teleop_ros2_std_msgs)
  target_compile_definitions(teleop PRIVATE TELEOP_WITH_DDS=1)
  if(TARGET teleop_webview)  # `teleop view` (view_command.cpp, docs/view.md).
    find_package(nlohmann_json 3 REQUIRED)
    target_sources(teleop PRIVATE view_command.cpp)
    target_link_libraries(teleop PRIVATE teleop_webview nlohmann_json::nlohmann_json)
    target_compile_definitions(teleop PRIVATE TELEOP_WITH_VIEW=1)
  endif()
endif()
# The data's folders: in the source tree, and installed relative to the program (install_dirs.hpp).
file(RELATIVE_PATH teleop_bin_to_data ${CMAKE_INSTALL_FULL_BINDIR}
     ${CMAKE_INSTALL_FULL_DATADIR}/teleop)
target_compile_definitions(teleop PRIVATE
  TELEOP_CONFIG_DIR="${CMAKE_SOURCE_DIR}/config"
  TELEOP_TOOLS_DIR="${CMAKE_SOURCE_DIR}/tools"
  TELEOP_WEB_DIR="${CMAKE_SOURCE_DIR}/web"
  TELEOP_BIN_TO_DATA_DIR="${teleop_bin_to_data}")
# docs/cli.md with placeholders for the absolute paths in the defaults (cli_reference.cpp).
target_compile_definitions(teleop PRIVATE TELEOP_CLI_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
                                          TELEOP_CLI_BINARY_DIR="${CMAKE_BINARY_DIR}")
# bash completion generated from the command line itself (cli_reference.cpp), installed where
# bash-completion looks for it (docs/cli.md).
add_custom_command(TARGET teleop POST_BUILD
  COMMAND $<TARGET_FILE:teleop> completion bash -o ${CMAKE_BINARY_DIR}/teleop.bash-completion
  VERBATIM)
install(FILES ${CMAKE_BINARY_DIR}/teleop.bash-completion
        DESTINATION ${CMAKE_INSTALL_DATADIR}/bash-completion/completions RENAME teleop)
# Every child of `teleop launch` starts through it: its host's network namespace, death with the
# launcher (tools/hosts.hpp).
add_executable(teleop_netns_exec netns_exec.cpp)
target_link_libraries(teleop_netns_exec PRIVATE teleop_warnings)
if(teleop_cli_dds)
  add_dependencies(teleop teleop_netns_exec)
endif()
