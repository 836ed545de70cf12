# Simulated operators and the in-process lockstep simulator (headless runs, section V).
add_library(teleop_sim src/operator.cpp src/lockstep.cpp src/section5.cpp)
target_include_directories(teleop_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(teleop_sim PUBLIC teleop_core teleop_config PRIVATE teleop_warnings)
