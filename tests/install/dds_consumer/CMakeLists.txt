# A separate project using the INSTALLED teleop::dds (ctest Install.DdsConsumer, docs/install.md):
#   cmake -S tests/install/dds_consumer -B /tmp/d -DCMAKE_PREFIX_PATH=<teleop install prefix>
cmake_minimum_required(VERSION 3.16)
project(teleop_dds_consumer LANGUAGES CXX)

find_package(teleop 0.1 REQUIRED COMPONENTS dds)
add_executable(master_state_reader master_state_reader.cpp)
target_link_libraries(master_state_reader PRIVATE teleop::dds)
target_compile_features(master_state_reader PRIVATE cxx_std_17)
