# Google Benchmark targets: speed goals live here, never in unit tests.
file(GLOB core_benches CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_bench.cpp)
foreach(source ${core_benches})
  get_filename_component(name ${source} NAME_WE)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE teleop_core teleop_sim teleop_config teleop_link
                        benchmark::benchmark teleop_warnings)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bench)
endforeach()

find_package(Threads REQUIRED)

# Heap-allocation counter (LD_PRELOAD), its file format and the probe that proves it counts.
add_subdirectory(alloc_counter)

# A bare clock_nanosleep loop at 1 kHz: the machine's own wake-up lateness (no DDS).
add_executable(bare_loop bare_loop.cpp)
target_link_libraries(bare_loop PRIVATE teleop_rt teleop_warnings)
set_target_properties(bare_loop PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bench)

if(TELEOP_BUILD_DDS)
  # The transport's own round trip with the nodes' types, QoS and transports.
  add_executable(raw_pingpong raw_pingpong.cpp)
  target_link_libraries(raw_pingpong PRIVATE teleop_dds teleop_rt teleop_warnings)
  set_target_properties(raw_pingpong PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bench)
endif()
