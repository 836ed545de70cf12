// `teleop view` against a running `teleop launch` (docs/view.md): the page and its assets over
// HTTP, the controls' refusals, the page in Debian's chromium (headless, playwright-core: live
// values, a fixture button that changes the proxy's fixture on ProxyState, a non-blank
// screenshot), and the reference Foxglove client (@foxglove/ws-protocol) decoding the CDR
// samples with their ros2msg schemas under both subprotocol names; the mouse dragged on the scene
// pulls the simulated master (MasterState) to the pointer's target, and so does a touch drag with
// the page's spring stiffness (clamped, checked against MasterState.hand_force); the page's clutch
// decouples the slave as the device's button does; the trajectory picker sends a file of the
// view's folder and the proxy adopts it; the plotted speed of figure 4 is the master's, sample by
// sample, within the decimation. The Node checks skip, saying so, when node,
// tools/js/node_modules or chromium is missing.
#include "process.hpp"

#include <teleop/config/config.hpp>
#include <teleop/dds/convert.hpp>
#include <teleop/dds/participant.hpp>
#include <teleop/rt/clock.hpp>
#include <teleop/webview/client.hpp>

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <unistd.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace teleop::testing {
namespace {

using namespace teleop_msgs::msg;
using Json = nlohmann::json;

std::string Yaml(int domain, const std::string& ns) {
  return CircleSceneYaml(domain, ns) + "slaves:\n  - {id: 1}\n";
}

/// One HTTP/1.0 request to 127.0.0.1:port; the status code, the body in `body`. -1: no answer.
int Http(int port, const std::string& method, const std::string& path, std::string& body,
         const std::string& payload = "") {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<std::uint16_t>(port));
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) {
    close(fd);
    return -1;
  }
  const std::string request =
      method + " " + path + " HTTP/1.0\r\nHost: 127.0.0.1\r\n" +
      "Content-Type: application/json\r\nContent-Length: " + std::to_string(payload.size()) +
      "\r\n\r\n" + payload;
  if (send(fd, request.data(), request.size(), 0) != static_cast<ssize_t>(request.size())) {
    close(fd);
    return -1;
  }
  std::string reply;
  char buf[8192];
  for (ssize_t n; (n = recv(fd, buf, sizeof buf, 0)) > 0;) reply.append(buf, n);
  close(fd);
  const std::size_t end = reply.find("\r\n\r\n");
  if (reply.compare(0, 5, "HTTP/") != 0 || end == std::string::npos) return -1;
  body = reply.substr(end + 4);
  return std::atoi(reply.c_str() + reply.find(' ') + 1);
}

/// Runs `command`; its output, and the exit status in `status`.
std::string RunCommand(const std::string& command, int& status) {
  FILE* pipe = popen((command + " 2>&1").c_str(), "r");
  std::string out;
  char buf[4096];
  while (pipe != nullptr && fgets(buf, sizeof buf, pipe) != nullptr) out += buf;
  status = pipe != nullptr ? pclose(pipe) : -1;
  return out;
}

/// The last line of `out` that parses as a JSON object.
Json LastJson(const std::string& out) {
  std::size_t end = out.size();
  while (end > 0) {
    const std::size_t start = out.rfind('\n', end - 1);
    const std::size_t from = start == std::string::npos ? 0 : start + 1;
    const Json j = Json::parse(out.substr(from, end - from), nullptr, false);
    if (!j.is_discarded() && j.is_object()) return j;
    if (start == std::string::npos) break;
    end = start;
  }
  return Json();
}

std::string NodeMissing(bool browser) {
  const std::string js = SourceDir() + "/tools/js";
  if (system("command -v node >/dev/null 2>&1") != 0) return "node is not installed";
  if (access((js + "/node_modules/@foxglove/ws-protocol").c_str(), R_OK) != 0 ||
      access((js + "/node_modules/playwright-core").c_str(), R_OK) != 0)
    return js + "/node_modules is missing (tools/setup.sh runs npm ci)";
  // playwright-core 1.64 needs Node >= 20; Debian 12's nodejs is 18.
  if (browser &&
      system("node -e 'process.exit(+process.versions.node.split(\".\")[0] >= 20 ? 0 : 1)'"
             " >/dev/null 2>&1") != 0)
    return "the browser check needs Node >= 20 (playwright-core 1.64; Debian 12 has 18: "
           "NodeSource's nodejs 20 works)";
  if (browser && access("/usr/bin/chromium", X_OK) != 0)
    return "/usr/bin/chromium is missing (tools/setup.sh installs Debian's chromium)";
  return "";
}

class View : public ::testing::Test {
 protected:
  void SetUp() override {
    CleanSharedMemory();
    domain_ = 35 + static_cast<int>(getpid() % 180);
    ns_ = "view" + std::to_string(getpid());
    port_ = 20000 + static_cast<int>(getpid() % 20000);
    tag_ = "/tmp/teleop_it_" + std::to_string(getpid()) + "_view";
    config_ = WriteTempFile("view.yaml", Yaml(domain_, ns_));
  }
  void StartView(const std::vector<std::string>& extra = {}) {
    std::vector<std::string> args{"view",       "--config", config_,
                                  "--insecure", "--port",   std::to_string(port_)};
    args.insert(args.end(), extra.begin(), extra.end());
    view_ = std::make_unique<Process>(BinDir() + "/teleop", args, tag_ + "_view.log");
    std::string body;
    for (int i = 0; i < 100 && Http(port_, "GET", "/", body) != 200; ++i) SleepS(0.1);
    ASSERT_EQ(Http(port_, "GET", "/", body), 200) << view_->Log();
  }
  void StartLaunch() {
    launch_ = std::make_unique<Process>(
        BinDir() + "/teleop",
        std::vector<std::string>{"launch", config_, "--insecure", "--duration", "150"},
        tag_ + "_launch.log");
  }
  void TearDown() override {
    if (view_) view_->Stop(SIGINT, 5.0);
    if (launch_) launch_->Stop(SIGINT, 10.0);
  }
  std::string Url() const { return "http://127.0.0.1:" + std::to_string(port_) + "/"; }
  config::DdsConfig Dds() const {
    config::DdsConfig d;
    d.domain = domain_;
    d.name_space = ns_;
    return d;
  }
  /// tools/js/check_view.mjs URL ARGS: its last JSON line (the test fails without one).
  Json Check(const std::string& args) {
    int status = 0;
    const std::string out = RunCommand(
        "node " + SourceDir() + "/tools/js/check_view.mjs " + Url() + " " + args, status);
    EXPECT_EQ(status, 0) << out << "\n" << view_->Log() << (launch_ ? launch_->Log() : "");
    const Json r = LastJson(out);
    EXPECT_TRUE(r.is_object()) << out;
    if (r.is_object()) {
      EXPECT_TRUE(r["consoleErrors"].empty()) << out;
    }
    return r.is_object() ? r : Json::object();
  }

  int domain_ = 0, port_ = 0;
  std::string ns_, tag_, config_;
  std::unique_ptr<Process> view_, launch_;
};

// The view's pointer keeper (docs/view.md): a held drag goes out again at 50 Hz only while a
// page is connected (a WebSocket client) and its last request is under 3 s old; a release goes
// out at once and ends it. Read on OperatorInput over DDS; no browser, no system needed.
TEST_F(View, AHeldPointerIsResentOnlyWhileAPageIsConnectedAndUntilReleasedOrSilent) {
  StartView();
  dds::Participant participant(Dds(), "teleop_monitor");
  std::mutex mutex;
  std::vector<std::pair<std::int64_t, OperatorInput>> inputs;  // (arrival ns, sample)
  auto reader = participant.MakeReader<OperatorInput>([&](const OperatorInput& m) {
    std::lock_guard<std::mutex> lock(mutex);
    inputs.push_back({rt::MonotonicNs(), m});
  });
  SleepS(1.0);  // Discovery.
  auto since = [&](std::int64_t from_ns) {
    std::lock_guard<std::mutex> lock(mutex);
    std::vector<OperatorInput> out;
    for (const auto& [at, m] : inputs) {
      if (at >= from_ns) out.push_back(m);
    }
    return out;
  };
  const std::string held = R"({"active":true,"target":[0.01,0.02,0.0],"stiffness":50})";
  std::string body;

  // No page connected: the request is written once, never again.
  std::int64_t t = rt::MonotonicNs();
  ASSERT_EQ(Http(port_, "POST", "/api/pointer", body, held), 200) << body;
  SleepS(1.0);
  EXPECT_EQ(since(t).size(), 1u) << "re-sent with no page connected";

  // A page connected: re-sent, newly stamped and numbered, with the request's content.
  webview::SubscribingClient page("ws://127.0.0.1:" + std::to_string(port_));
  std::string error;
  ASSERT_TRUE(page.Start(10.0, error)) << error;
  SleepS(0.3);
  t = rt::MonotonicNs();
  ASSERT_EQ(Http(port_, "POST", "/api/pointer", body, held), 200) << body;
  SleepS(1.0);
  const std::vector<OperatorInput> kept = since(t);
  EXPECT_GT(kept.size(), 10u) << "50 Hz for 1 s (10: a loaded machine)";
  for (std::size_t i = 0; i < kept.size(); ++i) {
    EXPECT_TRUE(kept[i].active());
    EXPECT_EQ(kept[i].target()[1], 0.02);
    EXPECT_EQ(kept[i].stiffness(), 50.0);
    if (i > 0) {
      EXPECT_EQ(kept[i].seq(), kept[i - 1].seq() + 1);
      EXPECT_GT(kept[i].stamp_ns(), kept[i - 1].stamp_ns());
    }
  }

  // Released: the release goes out and nothing active follows it.
  ASSERT_EQ(Http(port_, "POST", "/api/pointer", body, R"({"active":false})"), 200) << body;
  t = rt::MonotonicNs();
  SleepS(0.5);
  for (const OperatorInput& m : since(t)) EXPECT_FALSE(m.active()) << "re-sent after release";

  // Held again, then silent: the re-sending ends 3 s after the page's last request.
  ASSERT_EQ(Http(port_, "POST", "/api/pointer", body, held), 200) << body;
  const std::int64_t last_request = rt::MonotonicNs();
  SleepS(4.0);
  EXPECT_GT(since(last_request + 2'500'000'000).size(), 0u) << "not kept for 3 s";
  EXPECT_EQ(since(last_request + 3'200'000'000).size(), 0u) << "kept beyond 3 s of silence";
}

TEST_F(View, ServesThePageAndRefusesBadCommands) {
  StartView();
  std::string body;
  EXPECT_EQ(Http(port_, "GET", "/", body), 200);
  EXPECT_NE(body.find("teleop view"), std::string::npos);
  EXPECT_EQ(Http(port_, "GET", "/app.js", body), 200);
  EXPECT_NE(body.find("connectFoxglove"), std::string::npos);
  EXPECT_EQ(Http(port_, "GET", "/nothing.js", body), 404);
  EXPECT_EQ(Http(port_, "GET", "/../CMakeLists.txt", body), 404);
  if (access((SourceDir() + "/tools/js/node_modules/uplot").c_str(), R_OK) == 0) {
    EXPECT_EQ(Http(port_, "GET", "/vendor/uplot/uPlot.esm.js", body), 200);
    EXPECT_GT(body.size(), 10000u);
  }
  EXPECT_EQ(Http(port_, "POST", "/api/fixture", body, R"({"kind":"sticky","speed_guidance":true})"),
            400);
  EXPECT_NE(body.find("kind: expected freehand, direct_active, active or passive, found 'sticky'"),
            std::string::npos)
      << body;
  EXPECT_EQ(Http(port_, "POST", "/api/slave-scale", body, R"({"scale":-2})"), 400);
  EXPECT_NE(body.find("scale: expected a number in (0, 100], found -2"), std::string::npos) << body;
  EXPECT_EQ(Http(port_, "POST", "/api/fixture", body, "not json"), 400);
  EXPECT_EQ(Http(port_, "POST", "/api/pointer", body, R"({"active":true,"target":[0,"x",0]})"),
            400);
  EXPECT_NE(body.find("target: expected [x, y, z] in m"), std::string::npos) << body;
  EXPECT_EQ(Http(port_, "POST", "/api/pointer", body,
                 R"({"active":true,"target":[0,0,0],"stiffness":1000})"),
            400);
  EXPECT_NE(body.find("stiffness: expected N/m in [0, 200], found 1000"), std::string::npos)
      << body;
  EXPECT_EQ(Http(port_, "POST", "/api/pointer", body, R"({"active":false})"), 200) << body;
  EXPECT_EQ(Http(port_, "POST", "/api/pointer", body, R"({"active":false,"clutch":"yes"})"), 400);
  EXPECT_NE(body.find(R"(clutch: expected true or false, found \"yes\")"), std::string::npos)
      << body;
  EXPECT_EQ(Http(port_, "POST", "/api/pointer", body, R"({"active":false,"clutch":true})"), 200);
}

// The trajectory picker offers the plain .yaml files of the view's folder, says which cannot be
// sent, and accepts nothing but a listed, sendable name: no path, no other folder.
TEST_F(View, TrajectoryPickerOffersOnlyTheFolderAndRefusesPaths) {
  namespace fs = std::filesystem;
  const fs::path folder = tag_ + "_trajectories";
  fs::remove_all(folder);
  fs::create_directories(folder / "sub");
  std::ofstream(folder / "good.yaml")
      << "trajectory:\n  curve: {type: circle, centre: [0, 0, 0], normal: [0, 0, 1], "
         "radius: 0.05, reference: [1, 0, 0]}\n  speed: {type: constant, speed: 0.05}\n";
  std::ofstream(folder / "bad.yaml") << "trajectory:\n  curve: {type: circle, radius: -1}\n";
  std::ofstream(folder / "notes.txt") << "not yaml\n";
  std::ofstream(folder / ".hidden.yaml") << "trajectory: {}\n";
  std::ofstream(folder / "sub" / "deep.yaml") << "trajectory: {}\n";
  StartView({"--trajectories", folder.string()});
  std::string body;
  ASSERT_EQ(Http(port_, "POST", "/api/trajectories", body, "{}"), 200) << body;
  const Json list = Json::parse(body, nullptr, false);
  ASSERT_TRUE(list.is_object()) << body;
  ASSERT_EQ(list["files"].size(), 2u) << body;  // bad.yaml, good.yaml: nothing else.
  EXPECT_EQ(list["files"][0]["name"], "bad.yaml");
  EXPECT_NE(list["files"][0]["problem"].get<std::string>().find("radius"), std::string::npos)
      << body;
  EXPECT_EQ(list["files"][1]["name"], "good.yaml");
  EXPECT_EQ(list["files"][1]["curve"], "circle");
  EXPECT_EQ(list["files"][1]["problem"], "");
  for (const char* refused :
       {R"({"file":"bad.yaml"})", R"({"file":"../view.yaml"})", R"({"file":"sub/deep.yaml"})",
        R"({"file":".hidden.yaml"})", R"({"file":"/etc/passwd"})", R"({"file":"notes.txt"})",
        R"({"file":3})", R"({})"}) {
    EXPECT_EQ(Http(port_, "POST", "/api/trajectory", body, refused), 400) << refused;
    EXPECT_NE(body.find("file: expected one of the trajectory files of " + folder.string() +
                        " (good.yaml), found "),
              std::string::npos)
        << refused << ": " << body;
  }
  EXPECT_EQ(Http(port_, "POST", "/api/trajectory", body, R"({"file":"good.yaml"})"), 200) << body;
  EXPECT_NE(body.find("\"revision\":"), std::string::npos) << body;
  fs::remove_all(folder);
}

TEST_F(View, PageInChromiumShowsLiveDataAndSwitchesTheFixture) {
  const std::string missing = NodeMissing(true);
  if (!missing.empty()) GTEST_SKIP() << "the browser check needs node and chromium: " << missing;
  StartLaunch();
  StartView();
  config::DdsConfig dds_cfg;
  dds_cfg.domain = domain_;
  dds_cfg.name_space = ns_;
  dds::Participant participant(dds_cfg, "teleop_monitor");
  std::atomic<int> fixture{-1};
  std::atomic<double> scale{0.0};
  auto reader =
      participant.MakeReader<ProxyState>([&](const ProxyState& p) { fixture.store(p.fixture()); });
  auto slave_reader =
      participant.MakeReader<SlaveState>([&](const SlaveState& s) { scale.store(s.scale()[0]); });

  const std::string shot = tag_ + "_page.png";
  int status = 0;
  const std::string out = RunCommand("node " + SourceDir() + "/tools/js/check_view.mjs " + Url() +
                                         " " + shot + " --fixture active",
                                     status);
  ASSERT_EQ(status, 0) << out << "\n" << view_->Log() << launch_->Log();
  const Json r = LastJson(out);
  ASSERT_TRUE(r.is_object()) << out;
  EXPECT_GT(r["frames"].get<int>(), 30) << out;
  EXPECT_TRUE(r["changed"].get<bool>()) << out;
  EXPECT_TRUE(r["masterAlive"].get<bool>()) << out;
  EXPECT_TRUE(r["plots"].get<bool>()) << out;
  EXPECT_EQ(r["fixture"], "active") << out;
  EXPECT_TRUE(r["consoleErrors"].empty()) << out;
  // A blank page has a couple of colours; the plots, curve and markers bring hundreds.
  EXPECT_GT(r["colours"].get<int>(), 50) << out;
  EXPECT_GT(r["nonWhite"].get<double>(),
            0.05 * r["width"].get<double>() * r["height"].get<double>())
      << out;
  // The proxy itself reports the fixture the button asked for.
  core::FixtureKind kind;
  ASSERT_GE(fixture.load(), 0) << "no ProxyState received";
  ASSERT_TRUE(dds::FixtureFromCode(static_cast<std::uint8_t>(fixture.load()), kind));
  EXPECT_EQ(kind, core::FixtureKind::kActive);
  std::cerr << "screenshot: " << shot << "\n";
  // The slave-scale control reaches the slave (SlaveState.scale), as `teleop slave-scale 2`.
  std::string body;
  ASSERT_EQ(Http(port_, "POST", "/api/slave-scale", body, R"({"scale":2.0,"slave_id":0})"), 200)
      << body;
  for (int i = 0; i < 100 && scale.load() != 2.0; ++i) SleepS(0.1);
  EXPECT_EQ(scale.load(), 2.0);
}

TEST_F(View, MouseDragPullsTheSimulatedMaster) {
  const std::string missing = NodeMissing(true);
  if (!missing.empty()) GTEST_SKIP() << "the browser check needs node and chromium: " << missing;
  StartLaunch();
  StartView();
  config::DdsConfig dds_cfg;
  dds_cfg.domain = domain_;
  dds_cfg.name_space = ns_;
  dds::Participant participant(dds_cfg, "teleop_monitor");
  std::mutex mutex;
  std::vector<std::array<double, 3>> positions;  // Every MasterState received, m.
  auto reader = participant.MakeReader<MasterState>([&](const MasterState& m) {
    std::lock_guard<std::mutex> lock(mutex);
    positions.push_back(m.position());
  });
  int status = 0;
  const std::string out =
      RunCommand("node " + SourceDir() + "/tools/js/check_view.mjs " + Url() + " --drive", status);
  ASSERT_EQ(status, 0) << out << "\n" << view_->Log() << launch_->Log();
  const Json r = LastJson(out);
  ASSERT_TRUE(r.is_object()) << out;
  EXPECT_TRUE(r["consoleErrors"].empty()) << out;
  EXPECT_EQ(r["failed"].get<int>(), 0) << out;
  // ~60 Hz over 1.5 s with one request in flight: 15 alone on a quiet VM, 1-27 under ctest -j2
  // on a VM with 50 % steal time (2026-12-16); the view's keeper re-sends the held input at
  // 50 Hz (docs/view.md). The pull itself is checked below on the master's states.
  EXPECT_GE(r["sent"].get<int>(), 1) << out;
  // The canvas point taken back onto z = z_m is where the test aimed (a few pixels, ~1 mm each).
  EXPECT_LT(r["aimError"].get<double>(), 0.006) << out;
  // The master started on the circle, 0.1 m from its centre, and was pulled to the target.
  const double before = r["distanceBefore"].get<double>();
  EXPECT_GT(before, 0.06) << out;
  EXPECT_LT(r["distanceHeld"].get<double>(), 0.3 * before) << out;
  // On MasterState itself: the master came within 30 % of the starting distance of the target.
  const std::array<double, 3> target = {r["target"][0].get<double>(), r["target"][1].get<double>(),
                                        r["target"][2].get<double>()};
  double closest = 1e9;
  {
    std::lock_guard<std::mutex> lock(mutex);
    ASSERT_GT(positions.size(), 1000u);
    for (const auto& p : positions) {
      closest = std::min(closest, std::hypot(p[0] - target[0], p[1] - target[1], p[2] - target[2]));
    }
  }
  EXPECT_LT(closest, 0.3 * before) << out;
  // Released, the scripted (tracking) hand takes the master back to the circle.
  EXPECT_GT(r["movedAfterRelease"].get<double>(), 0.03) << out;
  std::cerr << "drive: " << r.dump() << "\nclosest on MasterState: " << closest << " m\n";
}

// Touch (pointer events of pointerType "touch") drives the master as the mouse does, with the
// page's spring stiffness: 350 typed, 200 N/m sent (the page clamps as the master does). The
// force the master felt is the spring's: MasterState.hand_force = k (p - x) - b v clipped to
// master.force_limit, with k = 200 N/m and b = 2 N s/m, from the same Read as x and v.
TEST_F(View, TouchDragPullsTheMasterWithThePagesClampedStiffness) {
  const std::string missing = NodeMissing(true);
  if (!missing.empty()) GTEST_SKIP() << "the browser check needs node and chromium: " << missing;
  StartLaunch();
  StartView();
  dds::Participant participant(Dds(), "teleop_monitor");
  std::mutex mutex;
  std::vector<MasterState> states;
  std::vector<OperatorInput> inputs;
  auto reader = participant.MakeReader<MasterState>([&](const MasterState& m) {
    std::lock_guard<std::mutex> lock(mutex);
    states.push_back(m);
  });
  auto input_reader = participant.MakeReader<OperatorInput>([&](const OperatorInput& m) {
    std::lock_guard<std::mutex> lock(mutex);
    inputs.push_back(m);
  });
  const Json r = Check("--touch");
  ASSERT_TRUE(r.contains("target")) << r;
  EXPECT_EQ(r["pointerType"], "touch") << r;
  EXPECT_EQ(r["stiffness"], 200.0) << r;
  EXPECT_EQ(r["stiffnessBox"], "200") << r;
  EXPECT_EQ(r["failed"].get<int>(), 0) << r;
  EXPECT_LT(r["aimError"].get<double>(), 0.006) << r;
  EXPECT_LT(r["distanceHeld"].get<double>(), 0.3 * r["distanceBefore"].get<double>()) << r;
  EXPECT_GT(r["movedAfterRelease"].get<double>(), 0.03) << r;
  const std::array<double, 3> target = {r["target"][0].get<double>(), r["target"][1].get<double>(),
                                        r["target"][2].get<double>()};
  const double limit = config::LoadConfigFile(config_).master.force_limit;
  std::lock_guard<std::mutex> lock(mutex);
  int active = 0;
  for (const OperatorInput& in : inputs) {
    if (!in.active()) continue;
    ++active;
    EXPECT_EQ(in.stiffness(), 200.0);
    EXPECT_EQ(in.damping(), 2.0);
  }
  EXPECT_GT(active, 5);
  // Samples whose hand force is the spring at k = 200 toward the final target, below the clip
  // (near the target, where k = 100 would give half the force) and clipped (further away).
  int spring = 0, clipped = 0, at_half = 0;
  for (const MasterState& m : states) {
    std::array<double, 3> f{}, half{};
    double norm = 0, norm_half = 0;
    for (int i = 0; i < 3; ++i) {
      f[i] = 200.0 * (target[i] - m.position()[i]) - 2.0 * m.velocity()[i];
      half[i] = 100.0 * (target[i] - m.position()[i]) - 2.0 * m.velocity()[i];
      norm += f[i] * f[i];
      norm_half += half[i] * half[i];
    }
    norm = std::sqrt(norm);
    norm_half = std::sqrt(norm_half);
    if (norm < 0.05) continue;  // At rest on the target: k cannot be told.
    const double scale = norm > limit ? limit / norm : 1.0;
    const double scale_half = norm_half > limit ? limit / norm_half : 1.0;
    double error = 0, error_half = 0;
    for (int i = 0; i < 3; ++i) {
      error = std::max(error, std::abs(m.hand_force()[i] - scale * f[i]));
      error_half = std::max(error_half, std::abs(m.hand_force()[i] - scale_half * half[i]));
    }
    if (error < 1e-9) (scale < 1.0 ? clipped : spring)++;
    if (error_half < 1e-9 && norm_half < limit) ++at_half;
  }
  std::cerr << "touch: " << r.dump() << "\nhand force = spring at k = 200: " << spring
            << " samples unclipped, " << clipped << " clipped; at k = 100: " << at_half << "\n";
  EXPECT_GT(spring, 100);  // ~1 s near the target at 0.3-1 kHz.
  EXPECT_EQ(at_half, 0);
}

// The page's clutch button holds the simulated device's clutch (MasterState.buttons bit 0, over
// DDS), the proxy forwards it, and the slave decouples exactly as for the device's button: it
// reports clutched and holds still while the master moves on; released, it follows again.
// It failed 3 of 3 on the first run of the merged tree (the slave's target moved 1.6-2.2 mm over
// the samples that said clutched): the page's requests came with gaps longer than the master's
// 200 ms freshness rule, so the clutch lapsed and the slave re-anchored. The view now keeps the
// held input alive (docs/view.md).
TEST_F(View, ClutchButtonDecouplesTheSlaveAsTheDeviceButtonDoes) {
  const std::string missing = NodeMissing(true);
  if (!missing.empty()) GTEST_SKIP() << "the browser check needs node and chromium: " << missing;
  // A constant 0.1 m/s along the circle: with the scene's cosine profile (0.01-0.41 m/s) the
  // master's travel while clutched depended on where in the circle the page pressed the clutch,
  // and on a quiet machine (the page faster) it fell in the slow part: 1.8-2.0 cm in 3 of 3
  // runs of a clean-clone CI (2026-12-16), under the 3 cm this test asks of the scene.
  std::string yaml = Yaml(domain_, ns_);
  const std::string cosine = "speed: {type: cosine, mean: 0.21, amplitude: 0.2}";
  ASSERT_NE(yaml.find(cosine), std::string::npos);
  yaml.replace(yaml.find(cosine), cosine.size(), "speed: {type: constant, speed: 0.1}");
  config_ = WriteTempFile("view_clutch.yaml", yaml);
  StartLaunch();
  StartView();
  dds::Participant participant(Dds(), "teleop_monitor");
  std::mutex mutex;
  std::vector<std::pair<std::int64_t, bool>> master_clutch;  // (stamp, bit 0)
  std::vector<std::array<double, 3>> master_during;          // positions while clutched
  std::vector<std::array<double, 3>> slave_clutched;         // slave targets while clutched
  int slave_following_after = 0, clutch_episodes = 0;
  std::vector<std::pair<int, int>> status_runs;  // (SlaveState.status, samples in a row)
  bool was_clutched = false, clutched_now = false;
  auto reader = participant.MakeReader<MasterState>([&](const MasterState& m) {
    std::lock_guard<std::mutex> lock(mutex);
    const bool c = (m.buttons() & dds::kClutchButton) != 0;
    master_clutch.push_back({m.stamp_ns(), c});
    if (c) master_during.push_back(m.position());
  });
  auto slave_reader = participant.MakeReader<SlaveState>([&](const SlaveState& s) {
    std::lock_guard<std::mutex> lock(mutex);
    if (status_runs.empty() || status_runs.back().first != s.status()) {
      status_runs.push_back({s.status(), 0});
    }
    ++status_runs.back().second;
    // An episode starts where the slave enters the clutch from following; proxy_lost in
    // between (a stalled process, the target held all along) does not end it.
    const bool clutched = s.status() == static_cast<std::uint8_t>(dds::SlaveStatus::kClutched);
    const bool following = s.status() == static_cast<std::uint8_t>(dds::SlaveStatus::kFollowing);
    if (clutched && !clutched_now) ++clutch_episodes;
    if (clutched) clutched_now = true;
    if (following) clutched_now = false;
    if (clutched) {
      slave_clutched.push_back(s.target());
      was_clutched = true;
    } else if (was_clutched &&
               s.status() == static_cast<std::uint8_t>(dds::SlaveStatus::kFollowing)) {
      ++slave_following_after;
    }
  });
  const Json r = Check("--clutch");
  ASSERT_TRUE(r.contains("held")) << r;
  EXPECT_TRUE(r["held"].get<bool>()) << r;
  EXPECT_TRUE(r["forwarded"].get<bool>()) << r;
  EXPECT_EQ(r["failed"].get<int>(), 0) << r;
  EXPECT_EQ(r["badge"], "clutch: held") << r;
  SleepS(1.0);  // The slave follows again after the release.
  std::lock_guard<std::mutex> lock(mutex);
  // Held for the 1.5 s of the check and more: at least ~0.4 s of states at a loaded 300 Hz.
  EXPECT_GT(master_during.size(), 300u);
  ASSERT_GT(slave_clutched.size(), 100u);
  auto spread = [](const std::vector<std::array<double, 3>>& v) {
    double most = 0;
    for (const auto& p : v)
      most = std::max(most, std::hypot(p[0] - v[0][0], p[1] - v[0][1], p[2] - v[0][2]));
    return most;
  };
  // The tracking hand keeps the master going round the circle (0.1 m radius) while the slave's
  // target holds where it was (its force on the proxy is zero then, core/slave.cpp).
  EXPECT_GT(spread(master_during), 0.03);
  // One hold: a clutch that lapsed and came back re-anchors the slave elsewhere (2.2 mm seen
  // before the view kept the page's input alive, docs/view.md).
  std::string runs;
  for (const auto& [status, n] : status_runs) {
    runs += std::to_string(status) + "x" + std::to_string(n) + " ";
  }
  std::string bits;
  for (std::size_t i = 0, n = 0; i < master_clutch.size(); ++i) {
    ++n;
    if (i + 1 == master_clutch.size() || master_clutch[i + 1].second != master_clutch[i].second) {
      bits +=
          std::string(master_clutch[i].second ? "held" : "free") + "x" + std::to_string(n) + " ";
      n = 0;
    }
  }
  EXPECT_EQ(clutch_episodes, 1) << "the slave left the clutch and came back; its statuses "
                                << "(status x samples): " << runs
                                << "; the master's clutch: " << bits;
  EXPECT_LT(spread(slave_clutched), 1e-6);
  EXPECT_GT(slave_following_after, 100);
  // Released: the last master states are without the clutch.
  ASSERT_FALSE(master_clutch.empty());
  EXPECT_FALSE(master_clutch.back().second);
  std::cerr << "clutch: " << r.dump() << "\nmaster moved " << spread(master_during)
            << " m while clutched, slave target " << spread(slave_clutched) << " m\n";
}

// The trajectory picker lists config/trajectories/, sends square.yaml as `teleop trajectory`
// does (a Trajectory sample on DDS: a closed 4-point polyline), the proxy adopts that revision
// (ProxyState over DDS) and the page draws the new curve.
TEST_F(View, TrajectoryPickerSendsAFileAndTheProxyAdoptsIt) {
  const std::string missing = NodeMissing(true);
  if (!missing.empty()) GTEST_SKIP() << "the browser check needs node and chromium: " << missing;
  StartLaunch();
  StartView();
  dds::Participant participant(Dds(), "teleop_monitor");
  std::atomic<unsigned long long> proxy_revision{0};
  std::mutex mutex;
  std::vector<Trajectory> sent;
  auto reader = participant.MakeReader<ProxyState>(
      [&](const ProxyState& p) { proxy_revision.store(p.trajectory_revision()); });
  auto trajectory_reader = participant.MakeReader<Trajectory>([&](const Trajectory& t) {
    std::lock_guard<std::mutex> lock(mutex);
    sent.push_back(t);
  });
  const Json r = Check("--trajectory square.yaml");
  ASSERT_TRUE(r.contains("revision")) << r;
  std::vector<std::string> names;
  for (const Json& f : r["files"]) {
    names.push_back(f["name"]);
    EXPECT_EQ(f["problem"], "") << f;
  }
  EXPECT_EQ(names, (std::vector<std::string>{"circle_demo.yaml", "circle_small_slow.yaml",
                                             "square.yaml"}));
  const auto revision = r["revision"].get<unsigned long long>();
  EXPECT_EQ(r["sentFile"], "square.yaml");
  EXPECT_EQ(r["proxyRevision"].get<unsigned long long>(), revision);
  EXPECT_EQ(r["curveSource"], "trajectory revision " + std::to_string(revision));
  EXPECT_GT(r["curvePoints"].get<int>(), 100);
  EXPECT_EQ(proxy_revision.load(), revision);
  std::lock_guard<std::mutex> lock(mutex);
  const auto it = std::find_if(sent.begin(), sent.end(),
                               [&](const Trajectory& t) { return t.revision() == revision; });
  ASSERT_NE(it, sent.end());
  core::TrajectorySpec spec;
  ASSERT_EQ(dds::FromMessage(*it, spec), "");
  EXPECT_EQ(spec.curve.kind, core::CurveKind::kPolyline);
  EXPECT_EQ(spec.curve.points.size(), 4u);
  EXPECT_TRUE(spec.curve.closed);
}

// Figure 4's plotted speed is the master's: every point the page pushed into the plot is
// (ProxyState.s, ProxyState.v_d, MasterState.velocity . ProxyState.delta_d) of the very samples
// it names (read over DDS by this test, to the last bit), the samples are at most a few view
// periods old when plotted, and held between frames they follow the 1 kHz speed (the hold error
// over the run is small against the speed's own variation).
TEST_F(View, PlottedSpeedIsTheMastersWithinTheDecimation) {
  const std::string missing = NodeMissing(true);
  if (!missing.empty()) GTEST_SKIP() << "the browser check needs node and chromium: " << missing;
  StartLaunch();
  StartView();
  dds::Participant participant(Dds(), "teleop_monitor");
  struct Proxy {
    double s, v_d;
    std::array<double, 3> delta_d;
    std::uint64_t master_seq;
  };
  std::mutex mutex;
  std::map<std::uint64_t, MasterState> masters;            // by seq (one master)
  std::map<std::uint64_t, Proxy> proxies;                  // by seq
  std::map<std::uint64_t, std::uint64_t> proxy_of_master;  // master seq -> proxy seq
  auto reader = participant.MakeReader<MasterState>([&](const MasterState& m) {
    std::lock_guard<std::mutex> lock(mutex);
    masters[m.seq()] = m;
  });
  auto proxy_reader = participant.MakeReader<ProxyState>([&](const ProxyState& p) {
    std::lock_guard<std::mutex> lock(mutex);
    proxies[p.seq()] = {p.s(), p.v_d(), p.delta_d(), p.master_seq()};
    proxy_of_master[p.master_seq()] = p.seq();
  });
  const Json r = Check("--follow 5");
  ASSERT_TRUE(r.contains("plotted")) << r;
  const Json& plotted = r["plotted"];
  ASSERT_GT(plotted.size(), 60u) << "5 s at 30 Hz (a loaded machine draws fewer)";
  std::lock_guard<std::mutex> lock(mutex);
  auto dot = [](const std::array<double, 3>& a, const std::array<double, 3>& b) {
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
  };
  std::size_t matched = 0;
  std::vector<double> ages_ms;
  std::vector<std::pair<std::int64_t, double>> held;  // (master stamp, plotted speed)
  for (const Json& p : plotted) {
    const double s = p[0], v_d = p[1], along = p[2];
    const auto mseq = p[3].get<std::uint64_t>(), pseq = p[4].get<std::uint64_t>();
    const auto t_ns = p[6].get<std::int64_t>(), mstamp = p[7].get<std::int64_t>();
    ages_ms.push_back(static_cast<double>(t_ns - mstamp) * 1e-6);
    held.push_back({mstamp, along});
    const auto m = masters.find(mseq);
    const auto q = proxies.find(pseq);
    if (m == masters.end() || q == proxies.end()) continue;  // Best effort: this reader missed it.
    ++matched;
    EXPECT_EQ(m->second.stamp_ns(), mstamp);
    EXPECT_EQ(q->second.master_seq, p[5].get<std::uint64_t>());
    EXPECT_EQ(q->second.s, s);
    EXPECT_EQ(q->second.v_d, v_d);
    EXPECT_NEAR(dot(m->second.velocity(), q->second.delta_d), along, 1e-12);
  }
  EXPECT_GT(matched, plotted.size() * 9 / 10) << "most plotted samples found over DDS";
  std::sort(ages_ms.begin(), ages_ms.end());
  const double median_age = ages_ms[ages_ms.size() / 2];
  const double p90_age = ages_ms[ages_ms.size() * 9 / 10];
  // The view takes the newest sample at each 33 ms tick: a sample is a few ms old when plotted.
  EXPECT_LT(median_age, 100.0);
  EXPECT_LT(p90_age, 500.0);
  // Held between plotted points, the page's speed against every 1 kHz master sample in the run.
  double sum_error = 0, sum = 0, sum_sq = 0;
  std::size_t n = 0, h = 0;
  for (const auto& [seq, m] : masters) {
    if (m.stamp_ns() < held.front().first || m.stamp_ns() > held.back().first) continue;
    const auto pq = proxy_of_master.find(seq);
    if (pq == proxy_of_master.end()) continue;
    const double truth = dot(m.velocity(), proxies[pq->second].delta_d);
    while (h + 1 < held.size() && held[h + 1].first <= m.stamp_ns()) ++h;
    sum_error += (held[h].second - truth) * (held[h].second - truth);
    sum += truth;
    sum_sq += truth * truth;
    ++n;
  }
  ASSERT_GT(n, 1000u);
  const double rms_error = std::sqrt(sum_error / n);
  const double spread = std::sqrt(std::max(0.0, sum_sq / n - (sum / n) * (sum / n)));
  std::cerr << "follow: " << plotted.size() << " plotted, " << matched << " found over DDS, age ms "
            << "median " << median_age << " p90 " << p90_age << " max " << ages_ms.back()
            << "; held speed vs " << n << " master samples: rms error " << rms_error
            << " m/s, speed std " << spread << " m/s\n";
  // The cosine profile: the speed does vary (0.011 m/s seen under ctest -j2 on a VM with 50 %
  // steal time, 2026-12-16, where the tracking hand follows the profile less).
  EXPECT_GT(spread, 0.005);
  EXPECT_LT(rms_error, 0.35 * spread);
}

TEST_F(View, PageSaysNoMasterAndReconnectsWithoutReload) {
  const std::string missing = NodeMissing(true);
  if (!missing.empty()) GTEST_SKIP() << "the browser check needs node and chromium: " << missing;
  StartView();  // No system: nothing arrives.
  const std::string log = tag_ + "_reconnect.log";
  Process page("/usr/bin/env",
               {"node", SourceDir() + "/tools/js/check_view.mjs", Url(), "--reconnect"}, log);
  bool phase1 = false;
  for (int i = 0; i < 900 && !phase1 && page.running(); ++i) {
    SleepS(0.1);
    phase1 = page.Log().find("\"phase\":\"no master\"") != std::string::npos;
  }
  ASSERT_TRUE(phase1) << page.Log();
  EXPECT_NE(page.Log().find("\"master\":\"no master\""), std::string::npos) << page.Log();
  view_->Stop(SIGINT, 5.0);
  SleepS(3.0);  // The page retries in the meantime (connection refused).
  StartView();
  ASSERT_TRUE(page.Wait(60.0)) << page.Log();
  EXPECT_EQ(page.ExitCode(), 0) << page.Log();
  const Json r = LastJson(page.Log());
  ASSERT_TRUE(r.is_object()) << page.Log();
  EXPECT_TRUE(r["reconnected"].get<bool>());
  EXPECT_EQ(r["lost"], "view server lost: reconnecting") << page.Log();
  EXPECT_EQ(r["status"], "connected") << page.Log();
  EXPECT_EQ(r["master"], "no master") << page.Log();
  EXPECT_GT(r["framesAfter"].get<int>(), r["framesBefore"].get<int>());
}

TEST_F(View, FoxgloveClientDecodesTheCdrSamples) {
  const std::string missing = NodeMissing(false);
  if (!missing.empty()) GTEST_SKIP() << "the Foxglove client check needs node: " << missing;
  StartLaunch();
  StartView();
  for (const char* subprotocol : {"foxglove.websocket.v1", "foxglove.sdk.v1"}) {
    int status = 0;
    const std::string out =
        RunCommand("node " + SourceDir() + "/tools/js/check_foxglove.mjs ws://127.0.0.1:" +
                       std::to_string(port_) + " --samples 40 --subprotocol " + subprotocol,
                   status);
    ASSERT_EQ(status, 0) << out << "\n" << view_->Log() << launch_->Log();
    const Json r = LastJson(out);
    ASSERT_TRUE(r.is_object()) << out;
    EXPECT_EQ(r["protocol"], subprotocol);
    int cdr = 0;
    for (const Json& c : r["channels"]) {
      if (c["encoding"] != "cdr") continue;
      ++cdr;
      EXPECT_EQ(c["schemaEncoding"], "ros2msg") << c;
      EXPECT_EQ(c["schemaName"].get<std::string>().rfind("teleop_msgs/msg/", 0), 0u) << c;
      EXPECT_EQ(c["topic"].get<std::string>().rfind("/" + ns_ + "/teleop/", 0), 0u) << c;
    }
    EXPECT_EQ(cdr, 8) << out;  // The seven of the recorder's default and operator_input.
    EXPECT_GE(r["decoded"]["master"].get<int>(), 40);
    EXPECT_GE(r["decoded"]["proxy"].get<int>(), 40);
    EXPECT_TRUE(r["seqRising"].get<bool>()) << out;
    EXPECT_TRUE(r["finite"].get<bool>()) << out;
    // The configuration's fixture, decoded from the CDR bytes.
    EXPECT_EQ(r["fixtures"], Json::array({dds::FixtureCode(core::FixtureKind::kPassive)})) << out;
  }
}

}  // namespace
}  // namespace teleop::testing
