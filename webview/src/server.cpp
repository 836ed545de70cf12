// The view's HTTP + Foxglove WebSocket server on websocketpp 0.8 with standalone asio
// (server.hpp). Every connection and subscription is touched in the I/O thread only; other
// threads post to it.
#include <teleop/webview/server.hpp>

#include <nlohmann/json.hpp>
#include <websocketpp/config/asio_no_tls.hpp>
#include <websocketpp/server.hpp>

#include <atomic>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <stdexcept>
#include <thread>

namespace teleop::webview {

namespace {

using WsServer = websocketpp::server<websocketpp::config::asio>;
using Handle = websocketpp::connection_hdl;
using Json = nlohmann::json;

constexpr std::size_t kMaxBuffered = 8u << 20;  // bytes queued per client before dropping frames.
const char* const kSubprotocols[] = {"foxglove.sdk.v1", "foxglove.websocket.v1"};

std::string ContentType(const std::filesystem::path& path) {
  const std::string ext = path.extension().string();
  if (ext == ".html") return "text/html; charset=utf-8";
  if (ext == ".js" || ext == ".mjs") return "text/javascript; charset=utf-8";
  if (ext == ".css") return "text/css; charset=utf-8";
  if (ext == ".json") return "application/json";
  if (ext == ".png") return "image/png";
  if (ext == ".svg") return "image/svg+xml";
  return "application/octet-stream";
}

/// `relative` under `root`, or "" when it leaves the root or is no regular file.
std::string Resolve(const std::string& root, const std::string& relative) {
  namespace fs = std::filesystem;
  if (root.empty() || relative.find("..") != std::string::npos) return "";
  std::error_code ec;
  const fs::path base = fs::canonical(root, ec);
  if (ec) return "";
  const fs::path file = fs::weakly_canonical(base / relative, ec);
  if (ec || !fs::is_regular_file(file, ec)) return "";
  const std::string b = base.string(), f = file.string();
  if (f.compare(0, b.size(), b) != 0) return "";
  return f;
}

}  // namespace

struct Server::Impl {
  struct Client {
    std::map<std::uint32_t, std::uint32_t> subscriptions;  // subscription id -> channel id.
  };

  ServerOptions options;
  std::vector<Channel> channels;
  PostHandler post;
  WsServer ws;
  std::thread thread;
  bool started = false;
  std::map<Handle, Client, std::owner_less<Handle>> clients;  // I/O thread only.
  std::unique_ptr<std::atomic<int>[]> subscribers;  // per channel index, read by any thread.
  std::atomic<std::uint64_t> n_clients{0}, n_subscriptions{0}, frames_sent{0}, frames_dropped{0},
      http_requests{0};

  int ChannelIndex(std::uint32_t id) const {
    for (std::size_t i = 0; i < channels.size(); ++i)
      if (channels[i].id == id) return static_cast<int>(i);
    return -1;
  }

  std::string ServerInfo() const {
    Json info = {
        {"op", "serverInfo"},
        {"name", options.name},
        {"capabilities", Json::array()},
        {"supportedEncodings", Json::array()},
        {"metadata", Json::object()},
        {"sessionId", std::to_string(std::chrono::steady_clock::now().time_since_epoch().count())}};
    return info.dump();
  }
  std::string Advertise() const {
    Json list = Json::array();
    for (const Channel& c : channels) {
      list.push_back({{"id", c.id},
                      {"topic", c.topic},
                      {"encoding", c.encoding},
                      {"schemaName", c.schema_name},
                      {"schema", c.schema},
                      {"schemaEncoding", c.schema_encoding}});
    }
    return Json{{"op", "advertise"}, {"channels", list}}.dump();
  }
  void SendStatus(Handle h, int level, const std::string& message) {
    std::error_code ec;
    ws.send(h, Json{{"op", "status"}, {"level", level}, {"message", message}}.dump(),
            websocketpp::frame::opcode::text, ec);
  }

  void Unsubscribe(Client& client, std::uint32_t subscription) {
    auto it = client.subscriptions.find(subscription);
    if (it == client.subscriptions.end()) return;
    const int index = ChannelIndex(it->second);
    if (index >= 0) subscribers[index].fetch_sub(1);
    n_subscriptions.fetch_sub(1);
    client.subscriptions.erase(it);
  }

  void OnMessage(Handle h, WsServer::message_ptr msg) {
    auto found = clients.find(h);
    if (found == clients.end()) return;
    Client& client = found->second;
    if (msg->get_opcode() != websocketpp::frame::opcode::text) {
      SendStatus(h, 1, "binary client messages are not supported (no clientPublish)");
      return;
    }
    const Json request = Json::parse(msg->get_payload(), nullptr, false);
    if (request.is_discarded() || !request.is_object() || !request.contains("op")) {
      SendStatus(h, 2, "expected a JSON object with an 'op', found: " + msg->get_payload());
      return;
    }
    const std::string op = request.value("op", "");
    if (op == "subscribe" && request.contains("subscriptions") &&
        request["subscriptions"].is_array()) {
      for (const Json& s : request["subscriptions"]) {
        if (!s.contains("id") || !s.contains("channelId") || !s["id"].is_number_unsigned() ||
            !s["channelId"].is_number_unsigned()) {
          SendStatus(h, 2, "subscribe: expected {id, channelId} unsigned, found " + s.dump());
          continue;
        }
        const auto id = s["id"].get<std::uint32_t>();
        const auto channel = s["channelId"].get<std::uint32_t>();
        const int index = ChannelIndex(channel);
        if (index < 0) {
          SendStatus(h, 2, "subscribe: unknown channelId " + std::to_string(channel));
          continue;
        }
        Unsubscribe(client, id);
        client.subscriptions[id] = channel;
        subscribers[index].fetch_add(1);
        n_subscriptions.fetch_add(1);
      }
    } else if (op == "unsubscribe" && request.contains("subscriptionIds") &&
               request["subscriptionIds"].is_array()) {
      for (const Json& id : request["subscriptionIds"])
        if (id.is_number_unsigned()) Unsubscribe(client, id.get<std::uint32_t>());
    } else {
      SendStatus(h, 1, "unsupported op '" + op + "'");
    }
  }

  void OnHttp(Handle h) {
    http_requests.fetch_add(1);
    WsServer::connection_ptr con = ws.get_con_from_hdl(h);
    const std::string method = con->get_request().get_method();
    std::string resource = con->get_resource();
    const std::size_t query = resource.find('?');
    if (query != std::string::npos) resource.resize(query);
    con->append_header("Cache-Control", "no-store");
    if (method == "POST") {
      if (!post) {
        con->set_status(websocketpp::http::status_code::not_found);
        return;
      }
      const HttpReply reply = post(resource, con->get_request_body());
      con->set_status(static_cast<websocketpp::http::status_code::value>(reply.status));
      con->append_header("Content-Type", reply.content_type);
      con->set_body(reply.body);
      return;
    }
    if (method != "GET" && method != "HEAD") {
      con->set_status(websocketpp::http::status_code::method_not_allowed);
      return;
    }
    std::string file;
    for (const auto& [prefix, folder] : options.mounts) {
      if (resource.compare(0, prefix.size(), prefix) == 0) {
        file = Resolve(folder, resource.substr(prefix.size()));
        break;
      }
    }
    if (file.empty() && !resource.empty() && resource[0] == '/') {
      file = Resolve(options.web_root, resource == "/" ? "index.html" : resource.substr(1));
    }
    if (file.empty()) {
      con->set_status(websocketpp::http::status_code::not_found);
      con->append_header("Content-Type", "text/plain");
      con->set_body("not found: " + resource + "\n");
      return;
    }
    std::ifstream in(file, std::ios::binary);
    std::ostringstream body;
    body << in.rdbuf();
    con->set_status(websocketpp::http::status_code::ok);
    con->append_header("Content-Type", ContentType(file));
    con->set_body(body.str());
  }

  bool OnValidate(Handle h) {
    WsServer::connection_ptr con = ws.get_con_from_hdl(h);
    const std::vector<std::string>& offered = con->get_requested_subprotocols();
    if (offered.empty()) return true;  // A plain WebSocket (health check): no protocol.
    for (const char* ours : kSubprotocols) {
      for (const std::string& o : offered) {
        if (o == ours) {
          con->select_subprotocol(o);
          return true;
        }
      }
    }
    con->set_status(websocketpp::http::status_code::bad_request);
    return false;
  }

  void OnOpen(Handle h) {
    clients.emplace(h, Client{});
    n_clients.fetch_add(1);
    std::error_code ec;
    ws.send(h, ServerInfo(), websocketpp::frame::opcode::text, ec);
    if (!ec) ws.send(h, Advertise(), websocketpp::frame::opcode::text, ec);
  }
  void OnClose(Handle h) {
    auto it = clients.find(h);
    if (it == clients.end()) return;
    while (!it->second.subscriptions.empty())
      Unsubscribe(it->second, it->second.subscriptions.begin()->first);
    clients.erase(it);
    n_clients.fetch_sub(1);
  }

  /// I/O thread: one frame (header room at the front of `frame`) to every subscriber.
  void Send(std::uint32_t channel, const std::shared_ptr<std::string>& frame) {
    for (auto& [h, client] : clients) {
      for (const auto& [subscription, ch] : client.subscriptions) {
        if (ch != channel) continue;
        std::error_code ec;
        WsServer::connection_ptr con = ws.get_con_from_hdl(h, ec);
        if (ec || !con) continue;
        if (con->get_buffered_amount() > kMaxBuffered) {
          frames_dropped.fetch_add(1);
          continue;
        }
        std::memcpy(&(*frame)[1], &subscription, 4);  // Little-endian hosts only (x86, arm).
        con->send(frame->data(), frame->size(), websocketpp::frame::opcode::binary);
        frames_sent.fetch_add(1);
      }
    }
  }
};

Server::Server(ServerOptions options, std::vector<Channel> channels, PostHandler post)
    : impl_(std::make_unique<Impl>()) {
  impl_->options = std::move(options);
  impl_->channels = std::move(channels);
  impl_->post = std::move(post);
  impl_->subscribers = std::make_unique<std::atomic<int>[]>(impl_->channels.size());
  for (std::size_t i = 0; i < impl_->channels.size(); ++i) impl_->subscribers[i] = 0;
}

Server::~Server() { Stop(); }

void Server::Start() {
  Impl& s = *impl_;
  s.ws.clear_access_channels(websocketpp::log::alevel::all);
  s.ws.clear_error_channels(websocketpp::log::elevel::all);
  s.ws.init_asio();
  s.ws.set_reuse_addr(true);
  s.ws.set_validate_handler([&s](Handle h) { return s.OnValidate(h); });
  s.ws.set_open_handler([&s](Handle h) { s.OnOpen(h); });
  s.ws.set_close_handler([&s](Handle h) { s.OnClose(h); });
  s.ws.set_fail_handler([&s](Handle h) { s.OnClose(h); });
  s.ws.set_http_handler([&s](Handle h) { s.OnHttp(h); });
  s.ws.set_message_handler([&s](Handle h, WsServer::message_ptr m) { s.OnMessage(h, m); });
  std::error_code ec;
  asio::ip::tcp::endpoint endpoint(asio::ip::make_address(s.options.host, ec),
                                   static_cast<unsigned short>(s.options.port));
  if (ec) {
    throw std::runtime_error("view: --host: expected an IP address, found '" + s.options.host +
                             "'");
  }
  s.ws.listen(endpoint, ec);
  if (ec) {
    throw std::runtime_error("view: cannot listen on " + s.options.host + ":" +
                             std::to_string(s.options.port) + ": " + ec.message());
  }
  s.ws.start_accept(ec);
  if (ec) throw std::runtime_error("view: cannot accept connections: " + ec.message());
  s.started = true;
  s.thread = std::thread([&s] {
    try {
      s.ws.run();
    } catch (const std::exception&) {
      // Stopped.
    }
  });
}

void Server::Stop() {
  Impl& s = *impl_;
  if (!s.started) return;
  s.started = false;
  asio::post(s.ws.get_io_service(), [&s] {
    std::error_code ec;
    s.ws.stop_listening(ec);
    for (auto& [h, client] : s.clients)
      s.ws.close(h, websocketpp::close::status::going_away, "", ec);
  });
  // Give the close frames a moment, then stop the loop.
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  s.ws.stop();
  if (s.thread.joinable()) s.thread.join();
}

bool Server::Subscribed(std::uint32_t channel) const {
  const int index = impl_->ChannelIndex(channel);
  return index >= 0 && impl_->subscribers[index].load(std::memory_order_relaxed) > 0;
}

void Server::Publish(std::uint32_t channel, std::uint64_t time_ns, const void* data,
                     std::size_t size) {
  if (!impl_->started || !Subscribed(channel)) return;
  auto frame = std::make_shared<std::string>(13 + size, '\0');
  (*frame)[0] = 0x01;
  std::memcpy(&(*frame)[5], &time_ns, 8);
  if (size > 0) std::memcpy(&(*frame)[13], data, size);
  Impl* s = impl_.get();
  asio::post(s->ws.get_io_service(), [s, channel, frame] { s->Send(channel, frame); });
}

ServerCounts Server::Counts() const {
  const Impl& s = *impl_;
  return {s.n_clients.load(), s.n_subscriptions.load(), s.frames_sent.load(),
          s.frames_dropped.load(), s.http_requests.load()};
}

}  // namespace teleop::webview
