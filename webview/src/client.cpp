// SubscribingClient (client.hpp) on websocketpp 0.8's asio client, standalone asio.
#include <teleop/webview/client.hpp>

#include <nlohmann/json.hpp>
#include <websocketpp/client.hpp>
#include <websocketpp/config/asio_no_tls_client.hpp>

#include <atomic>
#include <chrono>
#include <thread>

namespace teleop::webview {

namespace {
using WsClient = websocketpp::client<websocketpp::config::asio_client>;
using Json = nlohmann::json;
}  // namespace

struct SubscribingClient::Impl {
  std::string url, subprotocol;
  WsClient ws;
  std::thread thread;
  bool started = false;
  websocketpp::connection_hdl handle;
  std::atomic<bool> connected{false}, failed{false};
  std::atomic<std::uint64_t> channels{0}, frames{0}, bytes{0};

  void OnMessage(websocketpp::connection_hdl h, WsClient::message_ptr msg) {
    if (msg->get_opcode() == websocketpp::frame::opcode::binary) {
      frames.fetch_add(1, std::memory_order_relaxed);
      const std::size_t n = msg->get_payload().size();
      bytes.fetch_add(n > 13 ? n - 13 : 0, std::memory_order_relaxed);
      return;
    }
    const Json j = Json::parse(msg->get_payload(), nullptr, false);
    if (j.is_discarded() || j.value("op", "") != "advertise" || !j.contains("channels")) return;
    Json subscriptions = Json::array();
    for (const Json& c : j["channels"]) {
      const std::uint64_t id = channels.fetch_add(1) + 1;
      subscriptions.push_back({{"id", id}, {"channelId", c.value("id", 0u)}});
    }
    std::error_code ec;
    ws.send(h, Json{{"op", "subscribe"}, {"subscriptions", subscriptions}}.dump(),
            websocketpp::frame::opcode::text, ec);
  }
};

SubscribingClient::SubscribingClient(std::string url, std::string subprotocol)
    : impl_(std::make_unique<Impl>()) {
  impl_->url = std::move(url);
  impl_->subprotocol = std::move(subprotocol);
}

SubscribingClient::~SubscribingClient() { Stop(); }

bool SubscribingClient::Start(double timeout_s, std::string& error) {
  Impl& s = *impl_;
  s.ws.clear_access_channels(websocketpp::log::alevel::all);
  s.ws.clear_error_channels(websocketpp::log::elevel::all);
  s.ws.init_asio();
  s.ws.start_perpetual();
  s.ws.set_open_handler([&s](websocketpp::connection_hdl) { s.connected = true; });
  s.ws.set_fail_handler([&s](websocketpp::connection_hdl) { s.failed = true; });
  s.ws.set_close_handler([&s](websocketpp::connection_hdl) { s.connected = false; });
  s.ws.set_message_handler(
      [&s](websocketpp::connection_hdl h, WsClient::message_ptr m) { s.OnMessage(h, m); });
  s.thread = std::thread([&s] {
    try {
      s.ws.run();
    } catch (const std::exception&) {
      // Stopped.
    }
  });
  s.started = true;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (std::chrono::steady_clock::now() < deadline) {
    std::error_code ec;
    WsClient::connection_ptr con = s.ws.get_connection(s.url, ec);
    if (ec) {
      error = "cannot connect to " + s.url + ": " + ec.message();
      return false;
    }
    con->add_subprotocol(s.subprotocol, ec);
    s.failed = false;
    s.handle = con->get_handle();
    s.ws.connect(con);
    for (int i = 0; i < 100 && !s.connected && !s.failed; ++i)
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    if (s.connected) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(200));  // The server is starting.
  }
  error = "no WebSocket connection to " + s.url + " within " + std::to_string(timeout_s) + " s";
  return false;
}

void SubscribingClient::Stop() {
  Impl& s = *impl_;
  if (!s.started) return;
  s.started = false;
  s.ws.stop_perpetual();
  if (s.connected) {
    std::error_code ec;
    s.ws.close(s.handle, websocketpp::close::status::going_away, "", ec);
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  s.ws.stop();
  if (s.thread.joinable()) s.thread.join();
}

ClientCounts SubscribingClient::Counts() const {
  const Impl& s = *impl_;
  return {s.connected.load(), s.channels.load(), s.frames.load(), s.bytes.load()};
}

}  // namespace teleop::webview
