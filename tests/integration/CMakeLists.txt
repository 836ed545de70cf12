# Multi-process loopback tests: the real node binaries of build/bin over real Fast DDS.
# Each test uses its own domain and namespace (no crosstalk with other runs on the host); they run
# serially (RUN_SERIAL) because the step-response comparison is sensitive to CPU contention on 2
# cores: with two DDS loops in parallel its error grew from 0.1 % to 6-13 % of the travel.
function(teleop_add_integration_test name source)
  add_executable(${name} ${source} process.cpp)
  target_link_libraries(${name} PRIVATE ${ARGN} teleop_rt GTest::gtest_main teleop_warnings)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
  target_compile_definitions(${name} PRIVATE TELEOP_TEST_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
                                             TELEOP_TEST_BIN_DIR="${CMAKE_BINARY_DIR}/bin")
  add_dependencies(${name} master_node proxy_node slave_node setup_node teleop)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60
    PROPERTIES TIMEOUT 60 LABELS integration RUN_SERIAL TRUE
               ENVIRONMENT "TELEOP_SOURCE_DIR=${CMAKE_SOURCE_DIR}")
endfunction()

teleop_add_integration_test(dds_loopback_test dds_loopback_test.cpp teleop_dds teleop_sim)
# Nodes in time namespaces +-1000 s apart (issue 12, "Clocks that disagree"; root only, else skipped).
teleop_add_integration_test(clock_integration_test clock_test.cpp teleop_dds)
# The slave tool over DDS (docs/slave.md): scaling, wall, several slaves, clutch, tremor, limits,
# watchdogs.
teleop_add_integration_test(slave_integration_test slave_test.cpp teleop_dds)
# `teleop record` against real nodes (section VI.C).
teleop_add_integration_test(record_integration_test record_test.cpp teleop_config teleop_recording)

# The instruments of `teleop bench` (loop statistics, allocation counter, --stats-json outputs).
if(TELEOP_BUILD_BENCH)
  find_package(nlohmann_json 3 REQUIRED)
  add_executable(bench_stats_test bench_stats_test.cpp process.cpp)
  target_link_libraries(bench_stats_test PRIVATE teleop_rt teleop_rt nlohmann_json::nlohmann_json
                        GTest::gtest_main teleop_warnings)
  set_target_properties(bench_stats_test PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
  target_compile_definitions(bench_stats_test PRIVATE TELEOP_TEST_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
                             TELEOP_TEST_BIN_DIR="${CMAKE_BINARY_DIR}/bin"
                             TELEOP_TEST_BENCH_DIR="${CMAKE_BINARY_DIR}/bench")
  add_dependencies(bench_stats_test master_node proxy_node raw_pingpong alloc_counter_probe
                   teleop_alloc_counter)
  gtest_discover_tests(bench_stats_test DISCOVERY_TIMEOUT 60
    PROPERTIES TIMEOUT 60 LABELS integration RUN_SERIAL TRUE
               ENVIRONMENT "TELEOP_SOURCE_DIR=${CMAKE_SOURCE_DIR}")
endif()
# Malformed payloads on every topic (issue "Safe on a shared network", item 1).
teleop_add_integration_test(malformed_integration_test malformed_test.cpp teleop_dds)
# ... and the corpus of tests/fuzz (issue 11's payloads made from valid samples of each type).
target_link_libraries(malformed_integration_test PRIVATE teleop_wire_harness)
# Steering a running `teleop launch` with fixture, trajectory and slave-scale.
teleop_add_integration_test(steering_integration_test steering_test.cpp teleop_dds)
# The command line refuses non-finite numbers and a missing output folder (no DDS started).
teleop_add_integration_test(cli_integration_test cli_test.cpp)
add_dependencies(cli_integration_test link_node)  # Its node command-line checks include it.
# DDS Security with per-role permissions (issue "Safe on a shared network", item 6).
teleop_add_integration_test(security_integration_test security_test.cpp teleop_dds)
# The fault suite (issue "Safe on a shared network", item 7): flood, spoof, stalls, a foreign and
# a second master, a large trajectory, against config/demo.yaml (docs/safety.md has the figures).
teleop_add_integration_test(fault_integration_test fault_test.cpp teleop_dds)
# Time-domain passivity over a delayed network: a relay in the test delays the master's streams
# between two DDS domains (issue 13, docs/passivity.md).
teleop_add_integration_test(delay_integration_test delay_test.cpp teleop_dds)
# The trajectory description across its edges: YAML -> spec -> IDL -> spec (no DDS traffic).
teleop_add_integration_test(trajectory_convert_test trajectory_convert_test.cpp teleop_dds)
# MCAP recording of a launch, a SIGKILLed recorder, replay timing, a demonstration cut out
# (docs/recording.md, "MCAP recordings").
teleop_add_integration_test(mcap_integration_test mcap_test.cpp teleop_dds teleop_mcap
                            teleop_recording)
# The link emulator between two domains (issue 12, docs/link.md): added latency at delay 0,
# round trip 2 D at one-way delay D, `teleop link set` live, an outage at 100 % loss.
teleop_add_integration_test(link_integration_test link_test.cpp teleop_dds)
add_dependencies(link_integration_test link_node)
# `teleop view` against a launch: HTTP, the page in headless chromium, the Foxglove client
# (docs/view.md). Chromium takes up to ~30 s to start on the loaded 2-core machine: 180 s.
if(TARGET teleop_webview)
  find_package(nlohmann_json 3 REQUIRED)
  add_executable(view_integration_test view_test.cpp process.cpp)
  target_link_libraries(view_integration_test PRIVATE teleop_dds teleop_webview
                        nlohmann_json::nlohmann_json teleop_rt GTest::gtest_main teleop_warnings)
  set_target_properties(view_integration_test PROPERTIES
                        RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
  target_compile_definitions(view_integration_test PRIVATE
    TELEOP_TEST_SOURCE_DIR="${CMAKE_SOURCE_DIR}" TELEOP_TEST_BIN_DIR="${CMAKE_BINARY_DIR}/bin")
  add_dependencies(view_integration_test master_node proxy_node slave_node teleop)
  gtest_discover_tests(view_integration_test DISCOVERY_TIMEOUT 60
    PROPERTIES TIMEOUT 180 LABELS integration RUN_SERIAL TRUE
               ENVIRONMENT "TELEOP_SOURCE_DIR=${CMAKE_SOURCE_DIR}")
endif()
# `--log-format json` of the nodes: every output line parsed (docs/cli.md).
find_package(nlohmann_json 3 REQUIRED)
teleop_add_integration_test(log_format_integration_test log_format_test.cpp teleop_dds
                            nlohmann_json::nlohmann_json)
add_dependencies(log_format_integration_test link_node)

# Emulated hosts (issue 12, docs/deployment.md): network namespaces on a private bridge, their own
# clocks, the Discovery Server; an outage and recovery; clean-up after SIGKILL; 20 % loss held.
# Root only (network namespaces), else skipped.
teleop_add_integration_test(hosts_integration_test hosts_test.cpp)
add_dependencies(hosts_integration_test link_node teleop_netns_exec)
# setup_node: a complete setup in one process (its nodes' lines, its round trip, a failing node).
teleop_add_integration_test(setup_node_integration_test setup_node_test.cpp teleop_dds
                            nlohmann_json::nlohmann_json)
