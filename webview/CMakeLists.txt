# The live view's server (docs/view.md): HTTP for the page of web/ and the Foxglove WebSocket
# protocol v1 on the same port. websocketpp (standalone asio) and nlohmann_json stay inside
# src/ (pimpl): the public header includes neither.
# Without libwebsocketpp-dev (tools/setup.sh installs it) `teleop view` is not built.
find_package(websocketpp QUIET)
find_package(nlohmann_json 3 QUIET)
find_path(TELEOP_ASIO_INCLUDE asio.hpp)
if(NOT websocketpp_FOUND OR NOT nlohmann_json_FOUND OR NOT TELEOP_ASIO_INCLUDE)
  message(STATUS "webview: libwebsocketpp-dev, libasio-dev or nlohmann-json3-dev missing: "
                 "`teleop view` is not built")
  return()
endif()
find_package(Threads REQUIRED)
add_library(teleop_webview src/server.cpp src/client.cpp)
target_include_directories(teleop_webview PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(teleop_webview PRIVATE websocketpp::websocketpp nlohmann_json::nlohmann_json
                      Threads::Threads teleop_warnings)
target_compile_definitions(teleop_webview PRIVATE ASIO_STANDALONE)
