include(GoogleTest)

# One executable per test file, named after it; ctest sees every GoogleTest case.
function(teleop_add_gtest source)
  get_filename_component(name ${source} NAME_WE)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE ${ARGN} GTest::gtest_main teleop_warnings)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
  # Where the sources and binaries are (a list in ENVIRONMENT would be split by the discovery).
  target_compile_definitions(${name} PRIVATE TELEOP_TEST_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
                                             TELEOP_TEST_BIN_DIR="${CMAKE_BINARY_DIR}/bin")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60
    PROPERTIES ENVIRONMENT "TELEOP_SOURCE_DIR=${CMAKE_SOURCE_DIR}")
endfunction()

file(GLOB core_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/core/*_test.cpp)
# `core_tests` builds only these (tools/sanitize.sh --core: the pure safety logic under ASan and
# UBSan in CI).
add_custom_target(core_tests)
foreach(test ${core_tests})
  teleop_add_gtest(${test} teleop_core)
  get_filename_component(core_test_name ${test} NAME_WE)
  add_dependencies(core_tests ${core_test_name})
endforeach()

file(GLOB rt_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/rt/*_test.cpp)
foreach(test ${rt_tests})
  teleop_add_gtest(${test} teleop_rt)
endforeach()

file(GLOB link_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/link/*_test.cpp)
foreach(test ${link_tests})
  teleop_add_gtest(${test} teleop_link)
endforeach()

file(GLOB config_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/config/*_test.cpp)
foreach(test ${config_tests})
  teleop_add_gtest(${test} teleop_config)
endforeach()

# MCAP writer, reader and ros2msg schemas (docs/recording.md).
file(GLOB mcap_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/mcap/*_test.cpp)
list(FILTER mcap_tests EXCLUDE REGEX "schema_cdr_test")
foreach(test ${mcap_tests})
  teleop_add_gtest(${test} teleop_mcap)
endforeach()
if(TELEOP_BUILD_DDS)
  # The schemas against the fastddsgen type support (no DDS traffic).
  teleop_add_gtest(${CMAKE_CURRENT_SOURCE_DIR}/mcap/schema_cdr_test.cpp teleop_mcap teleop_dds)
endif()

file(GLOB sim_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/sim/*_test.cpp)
foreach(test ${sim_tests})
  teleop_add_gtest(${test} teleop_sim teleop_config)
endforeach()

# The device interface (docs/devices.md): unit tests, and a plugin built out of tree against the
# installed header (tests/device_plugin_example), loaded through the ABI and stepped.
file(GLOB device_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/device/*_test.cpp)
foreach(test ${device_tests})
  teleop_add_gtest(${test} teleop_device)
  get_filename_component(name ${test} NAME_WE)
  add_dependencies(${name} teleop_device_simulated)
  target_compile_definitions(${name} PRIVATE TELEOP_TEST_LIB_DIR="${CMAKE_BINARY_DIR}/lib")
endforeach()
add_test(NAME DevicePlugin.OutOfTreeBuild
         COMMAND ${CMAKE_COMMAND} -DPREFIX=${CMAKE_BINARY_DIR}/install_test/prefix
                 -DEXAMPLE_SOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/device_plugin_example
                 -DWORK_DIR=${CMAKE_BINARY_DIR}/device_plugin_example
                 -DDEVICE_CHECK=$<TARGET_FILE:teleop_device_check>
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/device_plugin_example/out_of_tree_test.cmake)
# The install tree is Install.Prefix's (tests/install).
set_tests_properties(DevicePlugin.OutOfTreeBuild PROPERTIES TIMEOUT 120
                     FIXTURES_SETUP device_plugin_example FIXTURES_REQUIRED teleop_install)
if(TELEOP_BUILD_DDS)
  # master_node driven by that plugin over DDS, closed by proxy_node (private network namespace).
  add_test(NAME DevicePlugin.DrivesMasterNode
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/device_plugin_example/drive_master_test.sh
                   ${CMAKE_BINARY_DIR}/bin ${CMAKE_BINARY_DIR}/device_plugin_example)
  set_tests_properties(DevicePlugin.DrivesMasterNode PROPERTIES TIMEOUT 60 RUN_SERIAL TRUE
                       LABELS integration FIXTURES_REQUIRED device_plugin_example)
endif()

# `teleop bench`'s configuration overrides (tools/bench_runs.cpp), without running a benchmark.
if(TELEOP_BUILD_DDS AND TELEOP_BUILD_BENCH)
  find_package(nlohmann_json 3 REQUIRED)
  add_executable(bench_config_test tools/bench_config_test.cpp ${CMAKE_SOURCE_DIR}/tools/bench_runs.cpp
                 ${CMAKE_SOURCE_DIR}/tools/bench_report.cpp ${CMAKE_SOURCE_DIR}/tools/hosts.cpp
                 ${CMAKE_SOURCE_DIR}/tools/bench_observers.cpp)
  target_link_libraries(bench_config_test PRIVATE teleop_config teleop_rt teleop_alloc_counter_format
                        teleop_webview
                        nlohmann_json::nlohmann_json yaml-cpp GTest::gtest_main teleop_warnings)
  set_target_properties(bench_config_test PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
  target_compile_definitions(bench_config_test PRIVATE TELEOP_TEST_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
    TELEOP_BENCH_DIR="${CMAKE_BINARY_DIR}/bench" TELEOP_BIN_DIR="${CMAKE_BINARY_DIR}/bin"
    TELEOP_CONFIG_DIR="${CMAKE_SOURCE_DIR}/config")
  gtest_discover_tests(bench_config_test DISCOVERY_TIMEOUT 60)
endif()

if(TELEOP_BUILD_DDS AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/integration/CMakeLists.txt)
  add_subdirectory(integration)
endif()

# Wire fuzzing and the corpus of known bad payloads (in process, no DDS participant).
if(TELEOP_BUILD_DDS)
  add_subdirectory(fuzz)
endif()

# The ROS 2 message package ros2/teleop_msgs kept in step with idl/ (docs/ros2.md), and its
# generator (not a test: `build/tests/ros2_msgs_generate ros2/teleop_msgs/msg`).
teleop_add_gtest(${CMAKE_CURRENT_SOURCE_DIR}/ros2/ros2_msgs_test.cpp teleop_mcap)
add_executable(ros2_msgs_generate ros2/ros2_msgs_generate.cpp)
target_link_libraries(ros2_msgs_generate PRIVATE teleop_mcap teleop_warnings)
set_target_properties(ros2_msgs_generate PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
if(TELEOP_BUILD_DDS)
  # Golden XCDR1 bytes of every type's fastddsgen serialisation (no DDS traffic).
  teleop_add_gtest(${CMAKE_CURRENT_SOURCE_DIR}/ros2/golden_cdr_test.cpp teleop_mcap teleop_msgs)
  # The standard ROS 2 types of the mirrors: names, golden bytes, conversions (no DDS traffic).
  teleop_add_gtest(${CMAKE_CURRENT_SOURCE_DIR}/ros2/mirror_cdr_test.cpp teleop_msgs
                   teleop_ros2_std_msgs)
  target_sources(mirror_cdr_test PRIVATE ${CMAKE_SOURCE_DIR}/tools/mirror.cpp)
  add_subdirectory(ros2/cyclone)  # A Cyclone DDS reader against a launch (skipped without it).
  # The launch report's round trip by stage, from hand-made stamps (no DDS traffic).
  teleop_add_gtest(${CMAKE_CURRENT_SOURCE_DIR}/tools/round_trip_stages_test.cpp teleop_dds)
endif()

# The installed package: find_package(teleop), pkg-config, the .deb (docs/install.md).
add_subdirectory(install)
include(tools/cli_tests.cmake)  # doctor, completion, docs/cli.md (issue 15).
