# DDS plumbing shared by the nodes and the teleop CLI: participant, topics, QoS, typed endpoints,
# callback -> loop hand-over slots, the common node main.

# The DDS settings (DdsConfig, the namespace rule) without Fast DDS: the configuration loader
# checks them at load time, also in a build without the nodes.
add_library(teleop_dds_settings STATIC src/settings.cpp)
target_include_directories(teleop_dds_settings PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(teleop_dds_settings PUBLIC teleop_core PRIVATE teleop_warnings)
if(NOT TELEOP_BUILD_DDS)
  return()
endif()

find_package(spdlog REQUIRED)
find_package(Threads REQUIRED)
find_package(OpenSSL REQUIRED)
add_library(teleop_dds STATIC src/topics.cpp src/participant.cpp src/convert.cpp src/node_main.cpp
            src/security.cpp src/keystore.cpp src/pki.cpp src/log_format.cpp)
target_include_directories(teleop_dds PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(teleop_dds PUBLIC teleop_rt teleop_msgs teleop_dds_settings teleop_config teleop_core fastrtps fastcdr
                      spdlog::spdlog CLI11::CLI11 Threads::Threads
                      PRIVATE OpenSSL::Crypto teleop_warnings)
