# Wire fuzzing (issue "Safe on a shared network", item 1): the seven wire types through
# GuardedType, the nodes' conversion and validation, without DDS participants (no network).
add_library(teleop_wire_harness STATIC wire_harness.cpp)
target_link_libraries(teleop_wire_harness PUBLIC teleop_dds teleop_config teleop_recording teleop_core
                      PRIVATE teleop_warnings)

add_executable(wire_fuzz wire_fuzz.cpp)
target_link_libraries(wire_fuzz PRIVATE teleop_wire_harness teleop_warnings)
set_target_properties(wire_fuzz PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
# The short run of CI: 2 s per type (about 15 s). The long run: `build/tests/wire_fuzz --seconds 60`.
add_test(NAME WireFuzz.ShortRun COMMAND wire_fuzz --seconds 2 --seed 1)
set_tests_properties(WireFuzz.ShortRun PROPERTIES TIMEOUT 60 LABELS fuzz)

add_executable(wire_corpus_test wire_corpus_test.cpp)
target_link_libraries(wire_corpus_test PRIVATE teleop_wire_harness GTest::gtest_main teleop_warnings)
set_target_properties(wire_corpus_test PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
gtest_discover_tests(wire_corpus_test DISCOVERY_TIMEOUT 60)
