# The heap-allocation counter: an LD_PRELOAD shim (libteleop_alloc_counter.so) that counts each
# process's allocations into a shared file, the layout of that file and its reader
# (teleop_alloc_counter_format: <teleop/bench/alloc_counter.hpp>, used by `teleop bench`), and the
# probe that proves it counts (bench_stats_test).
find_package(Threads REQUIRED)
add_library(teleop_alloc_counter_format INTERFACE)
target_include_directories(teleop_alloc_counter_format INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)

add_library(teleop_alloc_counter SHARED alloc_counter.cpp)
set_target_properties(teleop_alloc_counter PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bench)
target_link_libraries(teleop_alloc_counter PRIVATE teleop_alloc_counter_format teleop_warnings)
add_executable(alloc_counter_probe alloc_counter_probe.cpp)
target_link_libraries(alloc_counter_probe PRIVATE teleop_alloc_counter_format Threads::Threads
                      teleop_warnings)
set_target_properties(alloc_counter_probe PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bench)
