# The conveniences of issue 15 part 5 (docs/cli.md): `teleop doctor`'s checks, the bash
# completion and docs/cli.md generated from the command line.
teleop_add_gtest(${CMAKE_CURRENT_SOURCE_DIR}/tools/doctor_checks_test.cpp)
target_sources(doctor_checks_test PRIVATE ${CMAKE_SOURCE_DIR}/tools/doctor_checks.cpp)

# The completion script sourced in bash, completing words as bash would ask it to.
add_test(NAME Completion.Bash
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/completion_test.sh $<TARGET_FILE:teleop>)
# docs/cli.md equals what `teleop cli-docs` prints: only where every command is built (the file
# documents them all).
if(TELEOP_BUILD_DDS AND TELEOP_BUILD_BENCH AND TARGET teleop_webview)
  add_test(NAME CliDocs.UpToDate
           COMMAND $<TARGET_FILE:teleop> cli-docs --check ${CMAKE_SOURCE_DIR}/docs/cli.md)
endif()
teleop_add_gtest(${CMAKE_CURRENT_SOURCE_DIR}/tools/progress_test.cpp)
find_package(Threads REQUIRED)
target_link_libraries(progress_test PRIVATE Threads::Threads)
