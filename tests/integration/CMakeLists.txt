# Multi-process loopback tests: the real node binaries of build/bin over real Fast DDS.
# Each test uses its own domain and namespace (no crosstalk with other runs on the host); they run
# serially (RUN_SERIAL) because the step-response comparison is sensitive to CPU contention on 2
# cores: with two DDS loops in parallel its error grew from 0.1 % to 6-13 % of the travel.
add_executable(dds_loopback_test dds_loopback_test.cpp process.cpp)
target_link_libraries(dds_loopback_test PRIVATE teleop_dds teleop_sim GTest::gtest_main teleop_warnings)
set_target_properties(dds_loopback_test PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
target_compile_definitions(dds_loopback_test PRIVATE TELEOP_TEST_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
                                                     TELEOP_TEST_BIN_DIR="${CMAKE_BINARY_DIR}/bin")
add_dependencies(dds_loopback_test master_node proxy_node slave_node teleop)
gtest_discover_tests(dds_loopback_test DISCOVERY_TIMEOUT 60
  PROPERTIES TIMEOUT 60 LABELS integration RUN_SERIAL TRUE
             ENVIRONMENT "TELEOP_SOURCE_DIR=${CMAKE_SOURCE_DIR}")
