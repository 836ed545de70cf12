# A separate project using the INSTALLED core only (ctest Install.CoreConsumer, docs/install.md):
#   cmake -S tests/install/core_consumer -B /tmp/c -DCMAKE_PREFIX_PATH=<teleop install prefix>
cmake_minimum_required(VERSION 3.16)
project(teleop_core_consumer LANGUAGES CXX)

find_package(teleop 0.1 REQUIRED COMPONENTS core)
add_executable(passive_decay passive_decay.cpp)
target_link_libraries(passive_decay PRIVATE teleop::core)
target_compile_features(passive_decay PRIVATE cxx_std_17)
