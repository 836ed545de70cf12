// `teleop view [--port N]`: the live browser view and the Foxglove WebSocket protocol on one
// port (docs/view.md).
// Over 500 lines: one View object whose HTTP handlers, Foxglove channels and frame builder share
// its subscriptions and slots; the page is in web/, the HTTP and WebSocket server in webview/.
//
// Threads: the monitor participant's DDS listeners only copy each sample into a LatestSlot of its
// topic (a per-slave table for slave/state) and count it; one view thread wakes at --rate Hz,
// takes the newest samples, serialises them for the Foxglove channels (the CDR bytes Fast DDS
// sends, from the fastddsgen type support) and builds the page's JSON frame; the server's I/O
// thread sends. Nothing here runs in, or waits for, a control loop. The page's controls arrive
// as HTTP POSTs and are published by a second participant with the CLI's role, as the same
// FixtureCommand / SlaveCommand / Trajectory samples `teleop fixture`, `teleop slave-scale` and
// `teleop trajectory` send (a trajectory only from a file of the --trajectories folder, named by
// the page, never a path); the scene's pointer and the clutch button (POST /api/pointer, ~60 Hz
// while either is held) become one OperatorInput per request, which a master with the simulated
// device takes as its operator's hand and clutch button (sim/pointer_hand.hpp).
// Over 500 lines on purpose: the monitor's slots, the frame it serialises and the HTTP controls
// are one server's state; docs/view.md describes them together.
#include "commands.hpp"
#include "dds_options.hpp"
#include "install_dirs.hpp"
#include "mcap_commands.hpp"

#include <teleop/core/trajectory_spec.hpp>
#include <teleop/dds/convert.hpp>
#include <teleop/dds/participant.hpp>
#include <teleop/mcap/ros2msg.hpp>
#include <teleop/recording/trajectory.hpp>
#include <teleop/rt/clock.hpp>
#include <teleop/rt/signals.hpp>
#include <teleop/rt/slots.hpp>
#include <teleop/webview/server.hpp>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <memory>
#include <mutex>
#include <sstream>
#include <thread>
#include <vector>

namespace teleop::tools {

namespace {

using namespace teleop_msgs::msg;
using dds::TopicId;
using Json = nlohmann::json;

constexpr TopicId kTopics[] = {TopicId::kMasterState,    TopicId::kForceCommand,
                               TopicId::kProxyState,     TopicId::kSlaveState,
                               TopicId::kFixtureCommand, TopicId::kTrajectory,
                               TopicId::kSlaveCommand,   TopicId::kOperatorInput};
constexpr std::uint32_t kFrameChannel = 100;  // The page's JSON frame.
constexpr std::size_t kMaxSlaves = 16;
constexpr double kAliveS = 0.5;  // A stream is "alive" when its last sample is this recent.

std::uint32_t ChannelOf(TopicId id) { return static_cast<std::uint32_t>(id) + 1; }

struct ViewOptions {
  int port = 8765;
  std::string host = "127.0.0.1";
  double rate = 30.0;
  std::string web_root;
  std::string trajectories;  ///< The folder whose .yaml files the page may send.
};

/// A trajectory file the page may pick: its name in the folder, the curve kind, and why it cannot
/// be sent ("" when it loads, resolves and builds as `teleop trajectory` would).
struct TrajectoryFile {
  std::string name, curve, problem;
};

/// A name the page may send: a plain file name (no folder, not hidden) ending in .yaml or .yml.
bool PlainYamlName(const std::string& name) {
  const auto ends = [&](const std::string& tail) {
    return name.size() > tail.size() &&
           name.compare(name.size() - tail.size(), tail.size(), tail) == 0;
  };
  return !name.empty() && name.size() <= 200 && name[0] != '.' &&
         name.find_first_of("/\\:") == std::string::npos && name.find('\0') == std::string::npos &&
         (ends(".yaml") || ends(".yml"));
}

/// Loads `path` as `teleop trajectory` does: the configuration, the recording resolved, the
/// field built (so a bad trajectory is refused before it is published). Throws naming the file.
core::TrajectorySpec LoadTrajectoryFile(const std::string& path) {
  const config::TeleopConfig loaded = config::LoadConfigFile(path);
  core::TrajectorySpec spec = recording::ResolveRecording(loaded.trajectory);
  core::BuildGuidanceField(spec);
  return spec;
}

/// The regular .yaml files directly in `dir`, by name, each tried (LoadTrajectoryFile).
std::vector<TrajectoryFile> ListTrajectories(const std::string& dir) {
  namespace fs = std::filesystem;
  std::vector<TrajectoryFile> files;
  std::error_code ec;
  for (const fs::directory_entry& e : fs::directory_iterator(dir, ec)) {
    const std::string name = e.path().filename().string();
    if (!PlainYamlName(name) || !e.is_regular_file(ec)) continue;
    TrajectoryFile f;
    f.name = name;
    try {
      const core::TrajectorySpec spec = LoadTrajectoryFile(e.path().string());
      f.curve = std::string(core::ToString(spec.curve.kind));
    } catch (const std::exception& error) {
      f.problem = error.what();
    }
    files.push_back(f);
  }
  std::sort(files.begin(), files.end(),
            [](const TrajectoryFile& a, const TrajectoryFile& b) { return a.name < b.name; });
  return files;
}

/// The newest sample of one topic and a count of what arrived. Producer: the reader's listener.
template <typename Msg>
struct Tap {
  rt::LatestSlot<Msg> slot;
  std::atomic<std::uint64_t> received{0};
  void Put(const Msg& m) {
    slot.Store(m);
    received.fetch_add(1, std::memory_order_relaxed);
  }
  // View thread only:
  unsigned long version = 0;
  Msg last{};
  bool have = false;
  std::int64_t last_ns = 0;
  std::uint64_t counted = 0;
  double rate_hz = 0.0;
  /// Takes a newer sample; true when one came.
  bool Take(std::int64_t now) {
    if (!slot.TryLoadNewer(last, version)) return false;
    have = true;
    last_ns = now;
    return true;
  }
  bool Alive(std::int64_t now) const {
    return have && static_cast<double>(now - last_ns) * 1e-9 < kAliveS;
  }
  void UpdateRate(double dt) {
    const std::uint64_t n = received.load(std::memory_order_relaxed);
    rate_hz = static_cast<double>(n - counted) / dt;
    counted = n;
  }
};

/// slave/state: one slot per slave_id, claimed by the first sample of that id.
struct SlaveTable {
  std::array<std::atomic<std::uint32_t>, kMaxSlaves> ids{};
  std::array<Tap<SlaveState>, kMaxSlaves> taps;
  std::atomic<std::uint64_t> received{0}, overflow{0};
  std::uint64_t counted = 0;
  double rate_hz = 0.0;
  void Put(const SlaveState& m) {
    received.fetch_add(1, std::memory_order_relaxed);
    const std::uint32_t id = m.slave_id() == 0 ? 0xffffffffu : m.slave_id();
    for (std::size_t i = 0; i < kMaxSlaves; ++i) {
      std::uint32_t current = ids[i].load(std::memory_order_acquire);
      if (current == 0 && ids[i].compare_exchange_strong(current, id)) current = id;
      if (current == id) {
        taps[i].Put(m);
        return;
      }
    }
    overflow.fetch_add(1, std::memory_order_relaxed);
  }
};

/// Serialises samples as Fast DDS does (encapsulation header included).
template <typename Msg>
class CdrEncoder {
 public:
  CdrEncoder() : payload_(std::max<std::uint32_t>(type_.m_typeSize, 1024)) {}
  bool Encode(const Msg& m) {
    const std::uint32_t size = type_.getSerializedSizeProvider(const_cast<Msg*>(&m))();
    if (payload_.max_size < size) payload_.reserve(size);
    payload_.length = 0;
    payload_.pos = 0;
    return type_.serialize(const_cast<Msg*>(&m), &payload_);
  }
  const void* data() const { return payload_.data; }
  std::size_t size() const { return payload_.length; }

 private:
  typename dds::MessageTraits<Msg>::PubSubType type_;
  eprosima::fastrtps::rtps::SerializedPayload_t payload_;
};

Json Vec(const std::array<double, 3>& a) { return Json::array({a[0], a[1], a[2]}); }
double Dot(const std::array<double, 3>& a, const std::array<double, 3>& b) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}
double Norm(const std::array<double, 3>& a) { return std::sqrt(Dot(a, a)); }

std::string FixtureName(std::uint8_t code) {
  core::FixtureKind kind;
  return dds::FixtureFromCode(code, kind) ? std::string(core::ToString(kind)) : "unknown";
}

/// The guidance curve sampled for the scene, m.
Json SampleCurve(const core::GuidanceField& field) {
  Json points = Json::array();
  constexpr int kPoints = 240;
  for (int i = 0; i <= kPoints; ++i) {
    const core::Vec3 p = field.curve().Position(static_cast<double>(i) / kPoints);
    points.push_back({p.x(), p.y(), p.z()});
  }
  return points;
}

class View {
 public:
  View(const ViewOptions& options, const config::TeleopConfig& loaded,
       const config::DdsConfig& dds_cfg)
      : options_(options), dds_(dds_cfg) {
    try {
      curve_ = SampleCurve(*recording::BuildGuidanceField(loaded.trajectory));
      curve_source_ = "configuration";
    } catch (const std::exception& e) {
      std::cerr << "teleop view: no curve from the configuration (" << e.what() << ")\n";
    }
    monitor_ = std::make_unique<dds::Participant>(dds_, "teleop_monitor");
    readers_.master =
        monitor_->MakeReader<MasterState>([this](const MasterState& m) { master_.Put(m); });
    readers_.force =
        monitor_->MakeReader<ForceCommand>([this](const ForceCommand& m) { force_.Put(m); });
    readers_.proxy =
        monitor_->MakeReader<ProxyState>([this](const ProxyState& m) { proxy_.Put(m); });
    readers_.slave =
        monitor_->MakeReader<SlaveState>([this](const SlaveState& m) { slaves_.Put(m); });
    readers_.fixture =
        monitor_->MakeReader<FixtureCommand>([this](const FixtureCommand& m) { fixture_.Put(m); });
    readers_.trajectory =
        monitor_->MakeReader<Trajectory>([this](const Trajectory& m) { trajectory_.Put(m); });
    readers_.slave_command = monitor_->MakeReader<SlaveCommand>(
        [this](const SlaveCommand& m) { slave_command_.Put(m); });
    try {
      readers_.operator_input = monitor_->MakeReader<OperatorInput>(
          [this](const OperatorInput& m) { operator_input_.Put(m); });
    } catch (const std::exception& e) {
      std::cerr << "teleop view: " << e.what() << ": operator_input is not relayed\n";
    }
    commands_ = std::make_unique<dds::Participant>(dds_, "teleop_cli");
    fixture_writer_ = commands_->MakeWriter<FixtureCommand>();
    scale_writer_ = commands_->MakeWriter<SlaveCommand>();
    trajectory_writer_ = commands_->MakeWriter<Trajectory>();
    try {
      pointer_writer_ = commands_->MakeWriter<OperatorInput>();
    } catch (const std::exception& e) {
      std::cerr << "teleop view: " << e.what() << ": no mouse drive (under DDS Security, "
                << "recreate the keystore: `teleop keys create DIR --force`)\n";
    }

    std::vector<webview::Channel> channels;
    for (TopicId id : kTopics) {
      const std::string type = std::string("teleop_msgs/msg/") + TopicTypeName(id);
      channels.push_back({ChannelOf(id), RosTopicName(dds_.name_space, id), "cdr", type,
                          mcap::Ros2MsgSchema(type, mcap::ProjectStructs()), "ros2msg"});
    }
    channels.push_back({kFrameChannel, "/teleop_view/frame", "json", "teleop_view/Frame",
                        R"({"type":"object"})", "jsonschema"});
    webview::ServerOptions server_options;
    server_options.host = options.host;
    server_options.port = options.port;
    server_options.name = "teleop view (" + Describe(dds_) + ")";
    server_options.web_root = options.web_root;
    server_options.mounts["/vendor/uplot/"] = UplotDir();
    server_ = std::make_unique<webview::Server>(
        server_options, channels,
        [this](const std::string& p, const std::string& body) { return OnPost(p, body); });
  }

  int Run() {
    server_->Start();
    std::thread keeper([this] { KeepPointer(); });
    struct JoinKeeper {
      std::atomic<bool>& stop;
      std::thread& thread;
      ~JoinKeeper() {
        stop.store(true);
        thread.join();
      }
    } join_keeper{keeper_stop_, keeper};
    std::cerr << "teleop view: http://" << options_.host << ":" << options_.port
              << "/ (page) and ws://" << options_.host << ":" << options_.port
              << " (Foxglove WebSocket) on " << Describe(dds_) << "; Ctrl-C stops\n";
    const auto period = std::chrono::duration<double>(1.0 / options_.rate);
    auto next = std::chrono::steady_clock::now();
    std::int64_t last_rate_ns = rt::MonotonicNs();
    while (!rt::StopRequested()) {
      next += std::chrono::duration_cast<std::chrono::steady_clock::duration>(period);
      std::this_thread::sleep_until(next);
      const std::int64_t now = rt::MonotonicNs();
      if (now - last_rate_ns >= 1'000'000'000) {
        const double dt = static_cast<double>(now - last_rate_ns) * 1e-9;
        master_.UpdateRate(dt);
        force_.UpdateRate(dt);
        proxy_.UpdateRate(dt);
        const std::uint64_t n = slaves_.received.load();
        slaves_.rate_hz = static_cast<double>(n - slaves_.counted) / dt;
        slaves_.counted = n;
        last_rate_ns = now;
      }
      Tick(now);
      if (std::chrono::steady_clock::now() > next + std::chrono::seconds(1))
        next = std::chrono::steady_clock::now();  // Suspended: do not catch up.
    }
    server_->Stop();
    return 0;
  }

 private:
  template <typename Msg>
  void Forward(Tap<Msg>& tap, CdrEncoder<Msg>& enc, std::int64_t now, std::uint64_t wall) {
    if (!tap.Take(now)) return;
    const std::uint32_t channel = ChannelOf(dds::MessageTraits<Msg>::kTopic);
    if (server_->Subscribed(channel) && enc.Encode(tap.last))
      server_->Publish(channel, wall, enc.data(), enc.size());
  }

  void Tick(std::int64_t now) {
    const auto wall =
        static_cast<std::uint64_t>(std::chrono::duration_cast<std::chrono::nanoseconds>(
                                       std::chrono::system_clock::now().time_since_epoch())
                                       .count());
    Forward(master_, enc_master_, now, wall);
    Forward(force_, enc_force_, now, wall);
    Forward(proxy_, enc_proxy_, now, wall);
    for (auto& tap : slaves_.taps) Forward(tap, enc_slave_, now, wall);
    Forward(fixture_, enc_fixture_, now, wall);
    Forward(slave_command_, enc_slave_command_, now, wall);
    Forward(operator_input_, enc_operator_input_, now, wall);
    if (trajectory_.slot.TryLoadNewer(trajectory_.last, trajectory_.version)) {
      trajectory_.have = true;
      trajectory_.last_ns = now;
      if (server_->Subscribed(ChannelOf(TopicId::kTrajectory)) &&
          enc_trajectory_.Encode(trajectory_.last)) {
        server_->Publish(ChannelOf(TopicId::kTrajectory), wall, enc_trajectory_.data(),
                         enc_trajectory_.size());
      }
      core::TrajectorySpec spec;
      const std::string problem = dds::FromMessage(trajectory_.last, spec);
      if (problem.empty()) {
        try {
          curve_ = SampleCurve(core::BuildGuidanceField(spec));
          curve_source_ = "trajectory revision " + std::to_string(trajectory_.last.revision());
          ++curve_revision_;
        } catch (const std::exception& e) {
          std::cerr << "teleop view: trajectory not drawn: " << e.what() << "\n";
        }
      }
    }
    if (!server_->Subscribed(kFrameChannel)) return;
    const std::string text = Frame(now).dump();
    server_->Publish(kFrameChannel, wall, text.data(), text.size());
  }

  Json Frame(std::int64_t now) {
    Json f;
    f["t"] = static_cast<double>(now) * 1e-9;
    f["t_ns"] = now;  // CLOCK_MONOTONIC of the view's host, as the nodes' stamps on one host.
    f["dds"] = Describe(dds_);
    const MasterState& m = master_.last;
    f["master"] = {{"alive", master_.Alive(now)},
                   {"seen", master_.have},
                   {"seq", m.seq()},
                   {"stamp_ns", m.stamp_ns()},
                   {"position", Vec(m.position())},
                   {"velocity", Vec(m.velocity())},
                   {"applied_force", Vec(m.applied_force())},
                   {"force", Norm(m.applied_force())},
                   {"status", dds::ToString(static_cast<dds::MasterStatus>(m.status()))},
                   {"clutch", (m.buttons() & dds::kClutchButton) != 0},
                   {"round_trip_ms", static_cast<double>(m.round_trip_ns()) * 1e-6},
                   {"saturated", m.force_saturated()},
                   {"rate_hz", master_.rate_hz}};
    const ProxyState& p = proxy_.last;
    const double along = Dot(m.velocity(), p.delta_d());
    Json closest = Json::array();
    if (proxy_.have) {
      // Closest point: the curve at the proxy's s (from the sampled curve, linear).
      const std::size_t n = curve_.size();
      if (n >= 2) {
        const double u = std::clamp(p.s(), 0.0, 1.0) * static_cast<double>(n - 1);
        const std::size_t i = std::min<std::size_t>(static_cast<std::size_t>(u), n - 2);
        const double w = u - static_cast<double>(i);
        for (int k = 0; k < 3; ++k)
          closest.push_back((1 - w) * curve_[i][k].get<double>() +
                            w * curve_[i + 1][k].get<double>());
      }
    }
    f["proxy"] = {{"alive", proxy_.Alive(now)},
                  {"seen", proxy_.have},
                  {"seq", p.seq()},
                  {"master_seq", p.master_seq()},
                  {"trajectory_revision", p.trajectory_revision()},
                  {"clutch", (p.master_buttons() & dds::kClutchButton) != 0},
                  {"position", Vec(p.position())},
                  {"s", p.s()},
                  {"v_d", p.v_d()},
                  {"delta_d", Vec(p.delta_d())},
                  {"closest", closest},
                  {"speed_along", along},
                  {"speed_error", along - p.v_d()},
                  {"force_on_master", Norm(p.force_on_master())},
                  {"fixture", FixtureName(p.fixture())},
                  {"speed_guidance", p.speed_guidance()},
                  {"status", dds::ToString(static_cast<dds::ProxyStatus>(p.status()))},
                  {"slaves_active", p.slaves_active()},
                  {"rate_hz", proxy_.rate_hz}};
    f["force_rate_hz"] = force_.rate_hz;
    f["slave_rate_hz"] = slaves_.rate_hz;
    Json slaves = Json::array();
    for (std::size_t i = 0; i < kMaxSlaves; ++i) {
      const Tap<SlaveState>& tap = slaves_.taps[i];
      if (!tap.have) continue;
      slaves.push_back(
          {{"id", tap.last.slave_id()},
           {"alive", tap.Alive(now)},
           {"position", Vec(tap.last.position())},
           {"status", dds::ToString(static_cast<dds::SlaveStatus>(tap.last.status()))}});
    }
    f["slaves"] = slaves;
    const OperatorInput& in = operator_input_.last;
    f["operator_input"] = {{"alive", operator_input_.Alive(now)},
                           {"active", in.active()},
                           {"clutch", in.clutch()},
                           {"stiffness", in.stiffness()}};
    f["curve_revision"] = curve_revision_;
    f["curve_source"] = curve_source_;
    // The curve goes with a new revision and once a second (a page that just connected).
    if (++frames_ % static_cast<std::uint64_t>(std::max(1.0, options_.rate)) == 1 ||
        curve_revision_ != sent_curve_revision_) {
      f["curve"] = curve_;
      sent_curve_revision_ = curve_revision_;
    }
    const webview::ServerCounts c = server_->Counts();
    f["server"] = {{"clients", c.clients}, {"frames_dropped", c.frames_dropped}};
    return f;
  }

  webview::HttpReply Error(const std::string& text) {
    return {400, "application/json", Json{{"ok", false}, {"error", text}}.dump()};
  }

  /// The page's controls (I/O thread).
  webview::HttpReply OnPost(const std::string& path, const std::string& body) {
    const Json req = Json::parse(body, nullptr, false);
    if (req.is_discarded() || !req.is_object())
      return Error(path + ": expected a JSON object, found '" + body + "'");
    const auto revision = static_cast<unsigned long long>(rt::MonotonicNs());
    if (path == "/api/fixture") {
      core::FixtureSelection selection;
      const std::string kind = req.value("kind", std::string());
      if (!core::ParseFixtureKind(kind, selection.kind))
        return Error("kind: expected freehand, direct_active, active or passive, found '" + kind +
                     "'");
      if (!req.contains("speed_guidance") || !req["speed_guidance"].is_boolean())
        return Error("speed_guidance: expected true or false");
      selection.speed_guidance = req["speed_guidance"].get<bool>();
      if (!fixture_writer_->Write(dds::ToMessage(selection, revision)))
        return {500, "application/json", R"({"ok":false,"error":"write failed"})"};
      std::cerr << "teleop view: fixture " << kind << ", speed guidance "
                << (selection.speed_guidance ? "on" : "off") << "\n";
      return {200, "application/json", R"({"ok":true})"};
    }
    if (path == "/api/slave-scale") {
      const double scale = req.value("scale", -1.0);
      if (!std::isfinite(scale) || scale <= 0.0 || scale > 100.0)
        return Error("scale: expected a number in (0, 100], found " +
                     req.value("scale", Json()).dump());
      SlaveCommand msg;
      msg.revision(revision);
      msg.stamp_ns(rt::MonotonicNs());
      msg.slave_id(req.value("slave_id", 0u));
      msg.scale({scale, scale, scale});
      if (!scale_writer_->Write(msg))
        return {500, "application/json", R"({"ok":false,"error":"write failed"})"};
      return {200, "application/json", R"({"ok":true})"};
    }
    if (path == "/api/pointer") return OnPointer(req);
    if (path == "/api/trajectories") return OnTrajectories();
    if (path == "/api/trajectory") return OnTrajectory(req, revision);
    return {404, "application/json", R"({"ok":false,"error":"unknown command"})"};
  }

  /// {} -> {"ok", "folder", "files": [{"name", "curve", "problem"}]}: what the page may pick.
  webview::HttpReply OnTrajectories() {
    Json files = Json::array();
    if (!options_.trajectories.empty()) {
      for (const TrajectoryFile& f : ListTrajectories(options_.trajectories))
        files.push_back({{"name", f.name}, {"curve", f.curve}, {"problem", f.problem}});
    }
    return {200, "application/json",
            Json{{"ok", true}, {"folder", options_.trajectories}, {"files", files}}.dump()};
  }

  /// {"file": NAME}: NAME must be one of the folder's listed files (a name, never a path); it is
  /// loaded and sent as `teleop trajectory FOLDER/NAME` sends it.
  webview::HttpReply OnTrajectory(const Json& req, unsigned long long revision) {
    const Json name = req.value("file", Json());
    std::vector<TrajectoryFile> files;
    if (!options_.trajectories.empty()) files = ListTrajectories(options_.trajectories);
    std::string names;
    for (const TrajectoryFile& f : files)
      if (f.problem.empty()) names += (names.empty() ? "" : ", ") + f.name;
    const auto found = std::find_if(files.begin(), files.end(), [&](const TrajectoryFile& f) {
      return name.is_string() && f.name == name.get<std::string>();
    });
    if (found == files.end() || !found->problem.empty()) {
      return Error(
          "file: expected one of the trajectory files of " +
          (options_.trajectories.empty() ? std::string("(no folder)") : options_.trajectories) +
          " (" + (names.empty() ? std::string("none") : names) + "), found " + name.dump());
    }
    const std::string path = (std::filesystem::path(options_.trajectories) / found->name).string();
    Trajectory msg;
    try {
      msg = dds::ToMessage(LoadTrajectoryFile(path), revision);
    } catch (const std::exception& e) {
      return Error(std::string("file: ") + e.what());
    }
    if (!trajectory_writer_->Write(msg))
      return {500, "application/json", R"({"ok":false,"error":"write failed"})"};
    std::cerr << "teleop view: trajectory " << path << ", revision " << revision << "\n";
    return {200, "application/json",
            Json{{"ok", true}, {"file", found->name}, {"revision", revision}}.dump()};
  }

  /// {"active": true, "target": [x, y, z] m, "stiffness": N/m, "damping": N s/m, "clutch": b} or
  /// {"active": false, "clutch": b}: one OperatorInput (the master clamps k and b again, and
  /// bounds |f_h|; `clutch`, default false, holds the simulated device's clutch button).
  webview::HttpReply OnPointer(const Json& req) {
    if (!req.contains("active") || !req["active"].is_boolean())
      return Error("active: expected true or false, found " + req.value("active", Json()).dump());
    if (req.contains("clutch") && !req["clutch"].is_boolean())
      return Error("clutch: expected true or false, found " + req["clutch"].dump());
    if (!pointer_writer_)
      return {503, "application/json", R"({"ok":false,"error":"no OperatorInput writer"})"};
    OperatorInput msg;
    msg.active(req["active"].get<bool>());
    msg.clutch(req.value("clutch", false));
    if (msg.active()) {
      const Json target = req.value("target", Json());
      bool ok = target.is_array() && target.size() == 3;
      for (std::size_t i = 0; ok && i < 3; ++i) {
        ok = target[i].is_number() && std::isfinite(target[i].get<double>()) &&
             std::abs(target[i].get<double>()) <= kMaxPointerTarget;
      }
      if (!ok)
        return Error("target: expected [x, y, z] in m, each finite and within +-10, found " +
                     target.dump());
      msg.target({target[0].get<double>(), target[1].get<double>(), target[2].get<double>()});
      const double k = req.value("stiffness", kPointerStiffness);
      if (!std::isfinite(k) || k < 0.0 || k > kMaxPointerStiffness)
        return Error("stiffness: expected N/m in [0, 200], found " +
                     req.value("stiffness", Json()).dump());
      const double b = req.value("damping", kPointerDamping);
      if (!std::isfinite(b) || b < 0.0 || b > kMaxPointerDamping)
        return Error("damping: expected N s/m in [0, 5], found " +
                     req.value("damping", Json()).dump());
      msg.stiffness(k);
      msg.damping(b);
    }
    const std::int64_t now = rt::MonotonicNs();
    std::lock_guard<std::mutex> lock(pointer_mutex_);
    msg.stamp_ns(now);
    msg.source_id(pointer_source_);
    msg.seq(++pointer_seq_);
    held_pointer_ = msg;
    last_page_pointer_ns_ = now;
    last_pointer_write_ns_ = now;
    if (!pointer_writer_->Write(msg))
      return {500, "application/json", R"({"ok":false,"error":"write failed"})"};
    return {200, "application/json", R"({"ok":true})"};
  }

  /// The pointer keeper's thread: while the page's newest request holds the drag or the clutch,
  /// came less than kPageSilenceNs ago and some page is connected (a WebSocket client), the same
  /// input goes out again, newly stamped, every kPointerResendNs. A browser whose timers and
  /// fetches a loaded machine slows (5-20 requests a second seen, gaps over 1 s under ctest -j2)
  /// then never lets the master's 200 ms freshness rule drop a held drag or clutch. A release
  /// goes out at once; a closed page lets go when its WebSocket closes, a frozen one
  /// kPageSilenceNs after its last request (docs/view.md).
  void KeepPointer() {
    while (!keeper_stop_.load()) {
      std::this_thread::sleep_for(std::chrono::nanoseconds(kPointerResendNs / 4));
      const bool page_connected = server_->Counts().clients > 0;
      const std::int64_t now = rt::MonotonicNs();
      std::lock_guard<std::mutex> lock(pointer_mutex_);
      if (!pointer_writer_ || !(held_pointer_.active() || held_pointer_.clutch())) continue;
      if (now - last_page_pointer_ns_ > kPageSilenceNs || !page_connected) continue;
      if (now - last_pointer_write_ns_ < kPointerResendNs) continue;
      held_pointer_.stamp_ns(now);
      held_pointer_.seq(++pointer_seq_);
      pointer_writer_->Write(held_pointer_);
      last_pointer_write_ns_ = now;
    }
  }

  static constexpr double kMaxPointerTarget = 10.0;   // m.
  static constexpr double kPointerStiffness = 100.0;  // N/m (sim::PointerHandParams: max 200).
  static constexpr double kPointerDamping = 2.0;      // N s/m (max 5).
  static constexpr double kMaxPointerStiffness = 200.0;
  static constexpr double kMaxPointerDamping = 5.0;

  ViewOptions options_;
  config::DdsConfig dds_;
  const std::uint32_t pointer_source_ = dds::NewSourceId();
  static constexpr std::int64_t kPointerResendNs = 20'000'000;  // 50 Hz.
  static constexpr std::int64_t kPageSilenceNs = 3'000'000'000;
  std::mutex pointer_mutex_;  // The I/O thread's requests and the keeper.
  std::uint64_t pointer_seq_ = 0;
  OperatorInput held_pointer_;  // The page's newest input, as written.
  std::int64_t last_page_pointer_ns_ = 0, last_pointer_write_ns_ = 0;
  std::atomic<bool> keeper_stop_{false};
  Json curve_ = Json::array();
  std::string curve_source_ = "none";
  std::uint64_t curve_revision_ = 0, sent_curve_revision_ = 0, frames_ = 0;

  Tap<MasterState> master_;
  Tap<ForceCommand> force_;
  Tap<ProxyState> proxy_;
  SlaveTable slaves_;
  Tap<FixtureCommand> fixture_;
  Tap<Trajectory> trajectory_;
  Tap<SlaveCommand> slave_command_;
  Tap<OperatorInput> operator_input_;
  CdrEncoder<MasterState> enc_master_;
  CdrEncoder<ForceCommand> enc_force_;
  CdrEncoder<ProxyState> enc_proxy_;
  CdrEncoder<SlaveState> enc_slave_;
  CdrEncoder<FixtureCommand> enc_fixture_;
  CdrEncoder<Trajectory> enc_trajectory_;
  CdrEncoder<SlaveCommand> enc_slave_command_;
  CdrEncoder<OperatorInput> enc_operator_input_;

  std::unique_ptr<dds::Participant> monitor_, commands_;
  struct {
    std::unique_ptr<dds::Reader<MasterState>> master;
    std::unique_ptr<dds::Reader<ForceCommand>> force;
    std::unique_ptr<dds::Reader<ProxyState>> proxy;
    std::unique_ptr<dds::Reader<SlaveState>> slave;
    std::unique_ptr<dds::Reader<FixtureCommand>> fixture;
    std::unique_ptr<dds::Reader<Trajectory>> trajectory;
    std::unique_ptr<dds::Reader<SlaveCommand>> slave_command;
    std::unique_ptr<dds::Reader<OperatorInput>> operator_input;
  } readers_;
  std::unique_ptr<dds::Writer<FixtureCommand>> fixture_writer_;
  std::unique_ptr<dds::Writer<SlaveCommand>> scale_writer_;
  std::unique_ptr<dds::Writer<Trajectory>> trajectory_writer_;
  std::unique_ptr<dds::Writer<OperatorInput>> pointer_writer_;
  std::unique_ptr<webview::Server> server_;
};

}  // namespace

void RegisterViewCommand(CLI::App& app, int& exit_code) {
  auto* cmd = app.add_subcommand(
      "view", "Live browser view and Foxglove WebSocket server of a running system (docs/view.md)");
  auto options = std::make_shared<ViewOptions>();
  auto dds_options = std::make_shared<DdsOptions>();
  options->web_root = WebDir();
  options->trajectories = (std::filesystem::path(ConfigDir()) / "trajectories").string();
  cmd->add_option("--port", options->port, "TCP port of the page and the WebSocket (default 8765)")
      ->check(CLI::Range(1, 65535));
  cmd->add_option("--host", options->host,
                  "Address to listen on (default 127.0.0.1; use an SSH tunnel from another host)");
  cmd->add_option("--rate", options->rate, "Frames per second sent to clients (default 30)")
      ->check(CLI::Range(1.0, 100.0));
  cmd->add_option("--web-root", options->web_root,
                  "Folder of the page (default: the installed page, or web/ of the source)")
      ->check(CLI::ExistingDirectory);
  cmd->add_option("--trajectories", options->trajectories,
                  "Folder whose .yaml files the page offers to `teleop trajectory` (default "
                  "config/trajectories/ of the source; only names in it are accepted)")
      ->check(CLI::ExistingDirectory);
  dds_options->Add(cmd, true);
  cmd->callback([options, dds_options, &exit_code] {
    rt::InstallStopHandlers();
    std::string path = dds_options->config_path;
    if (path.empty()) {
      path = "config/demo.yaml";
      if (!std::filesystem::exists(path)) path = ConfigDir() + "/demo.yaml";
    }
    const config::TeleopConfig loaded = config::LoadConfigFile(path);
    View view(*options, loaded, dds_options->Resolve(loaded, path));
    exit_code = view.Run();
  });
}

}  // namespace teleop::tools
