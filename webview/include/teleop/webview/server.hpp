#pragma once
// One port, two services (docs/view.md): HTTP GET of static files (the page of web/ and
// mounted folders such as the npm assets), HTTP POST handed to the owner (the page's controls),
// and the Foxglove WebSocket protocol v1 (subprotocols foxglove.websocket.v1 and
// foxglove.sdk.v1): serverInfo, advertise of fixed channels, subscribe / unsubscribe, binary
// MessageData frames (0x01 | u32 subscription id | u64 receive time ns | payload).
//
// The server runs its own I/O thread. Publish() may be called from any thread: it copies the
// payload and posts it to the I/O thread; a client whose send buffer exceeds a bound drops frames
// (counted) instead of queueing without end.

#include <cstddef>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace teleop::webview {

/// A Foxglove channel: e.g. encoding "cdr", schema_encoding "ros2msg", or "json" / "jsonschema".
struct Channel {
  std::uint32_t id = 0;
  std::string topic;
  std::string encoding;
  std::string schema_name;
  std::string schema;
  std::string schema_encoding;
};

struct HttpReply {
  int status = 200;
  std::string content_type = "application/json";
  std::string body;
};
/// POST `path` with `body`; called in the server's I/O thread (keep it short).
using PostHandler = std::function<HttpReply(const std::string& path, const std::string& body)>;

struct ServerOptions {
  std::string host = "127.0.0.1";  ///< Address to bind ("0.0.0.0": every interface).
  int port = 8765;                 ///< TCP port (Foxglove bridge's default).
  std::string name = "teleop view";
  std::string web_root;  ///< GET / serves web_root/index.html; "" serves nothing.
  /// URL prefix ("/vendor/uplot/") -> folder; only regular files below the folder are served.
  std::map<std::string, std::string> mounts;
};

struct ServerCounts {
  std::uint64_t clients = 0;         ///< WebSocket clients connected now.
  std::uint64_t subscriptions = 0;   ///< Subscriptions held now, all clients.
  std::uint64_t frames_sent = 0;     ///< MessageData frames sent since start.
  std::uint64_t frames_dropped = 0;  ///< Frames dropped on a full client buffer.
  std::uint64_t http_requests = 0;
};

class Server {
 public:
  Server(ServerOptions options, std::vector<Channel> channels, PostHandler post);
  ~Server();  ///< Stops the server.
  Server(const Server&) = delete;
  Server& operator=(const Server&) = delete;

  /// Binds and starts the I/O thread. Throws std::runtime_error naming the address and port
  /// when it cannot listen.
  void Start();
  void Stop();

  /// True when some client subscribes to `channel` (lets the caller skip serialising).
  bool Subscribed(std::uint32_t channel) const;
  /// Sends `size` bytes as a MessageData frame to every subscriber of `channel`.
  void Publish(std::uint32_t channel, std::uint64_t time_ns, const void* data, std::size_t size);
  ServerCounts Counts() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace teleop::webview
