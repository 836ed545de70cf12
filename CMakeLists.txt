cmake_minimum_required(VERSION 3.25)
project(teleop_vf VERSION 0.1.0 LANGUAGES CXX)

# Dynamic Guidance with Pseudoadmittance Virtual Fixtures: a DDS-distributed haptic
# teleoperation system. See README.md.

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
# Every library may end up in a device plugin (a shared object): all code is position independent.
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# Every executable lands in build/bin.
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)

option(TELEOP_BUILD_TESTS "Build the unit and integration tests" ON)
option(TELEOP_BUILD_BENCH "Build the Google Benchmark targets" ON)
option(TELEOP_BUILD_DDS "Build the Fast DDS nodes" ON)
option(TELEOP_SANITIZE "Build with address and undefined-behaviour sanitizers" OFF)
# The install layout (GNU standard places; cmake/TeleopInstall.cmake, docs/install.md): install()
# rules that name no COMPONENT belong to the runtime package.
include(GNUInstallDirs)
set(CMAKE_INSTALL_DEFAULT_COMPONENT_NAME runtime)

# Warnings as errors for our own code only (generated code gets its own flags).
add_library(teleop_warnings INTERFACE)
# (Build tree only: exported with the static libraries that name it, it is empty when installed.)
target_compile_options(teleop_warnings INTERFACE
                       "$<BUILD_INTERFACE:-Wall;-Wextra;-Wpedantic;-Werror>")
if(TELEOP_SANITIZE)
  # The allocation-counting tests replace operator new/delete with malloc/free; with the
  # sanitizers' inlining GCC 12 then reports a false -Wmismatched-new-delete.
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined -Wno-mismatched-new-delete)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(CLI11 REQUIRED)

add_subdirectory(rt)
add_subdirectory(core)
add_subdirectory(link)  # The link emulator's impairment model (pure; docs/link.md).
add_subdirectory(recording)
add_subdirectory(mcap)  # MCAP recordings (docs/recording.md).
add_subdirectory(config_loader)
add_subdirectory(sim)
add_subdirectory(device)
if(TELEOP_BUILD_DDS)
  find_package(fastcdr REQUIRED)
  find_package(fastrtps 2.9 REQUIRED)
  add_subdirectory(idl)
endif()
add_subdirectory(dds)  # DdsConfig always; the Fast DDS plumbing with TELEOP_BUILD_DDS.
if(TELEOP_BUILD_DDS)
  add_subdirectory(master_node)
  add_subdirectory(proxy_node)
  add_subdirectory(slave_node)
  add_subdirectory(setup_node)  # master + proxy + slave in one process (docs/deployment.md).
  add_subdirectory(link_node)  # The link emulator (docs/link.md).
endif()
add_subdirectory(webview)  # `teleop view`'s HTTP + Foxglove WebSocket server (docs/view.md).
add_subdirectory(tools)

if(TELEOP_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
if(TELEOP_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()

# install(), find_package(teleop), pkg-config and the .deb (docs/install.md).
include(cmake/TeleopInstall.cmake)
