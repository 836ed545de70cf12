#pragma once
// A Foxglove WebSocket client that subscribes to every channel a server advertises and counts
// what arrives: the "connected client" beside `teleop view` when `teleop bench` measures what the
// view costs the control loops (docs/benchmarks.md). Its own I/O thread; nothing else.

#include <cstdint>
#include <memory>
#include <string>

namespace teleop::webview {

struct ClientCounts {
  bool connected = false;
  std::uint64_t channels = 0;  ///< Channels advertised (and subscribed).
  std::uint64_t frames = 0;    ///< MessageData frames received.
  std::uint64_t bytes = 0;     ///< Their payload bytes.
};

class SubscribingClient {
 public:
  /// `url` such as ws://127.0.0.1:8765; `subprotocol` foxglove.websocket.v1 or foxglove.sdk.v1.
  explicit SubscribingClient(std::string url, std::string subprotocol = "foxglove.websocket.v1");
  ~SubscribingClient();  ///< Stops.
  SubscribingClient(const SubscribingClient&) = delete;
  SubscribingClient& operator=(const SubscribingClient&) = delete;

  /// Connects (retrying for up to `timeout_s` while the server starts) and starts the I/O
  /// thread; false when no connection was made, with the reason in `error`.
  bool Start(double timeout_s, std::string& error);
  void Stop();
  ClientCounts Counts() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace teleop::webview
