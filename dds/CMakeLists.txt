# DDS plumbing shared by the nodes and the teleop CLI: participant, topics, QoS, typed endpoints,
# callback -> loop hand-over slots, the common node main.
find_package(spdlog REQUIRED)
find_package(Threads REQUIRED)
find_package(OpenSSL REQUIRED)
add_library(teleop_dds STATIC src/topics.cpp src/participant.cpp src/convert.cpp src/node_main.cpp
            src/security.cpp)
target_include_directories(teleop_dds PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(teleop_dds PUBLIC teleop_msgs teleop_config teleop_core fastrtps fastcdr
                      spdlog::spdlog CLI11::CLI11 Threads::Threads
                      PRIVATE OpenSSL::Crypto teleop_warnings)
