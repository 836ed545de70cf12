// `teleop view` against a running `teleop launch` (docs/view.md): the page and its assets over
// HTTP, the controls' refusals, the page in Debian's chromium (headless, playwright-core: live
// values, a fixture button that changes the proxy's fixture on ProxyState, a non-blank
// screenshot), and the reference Foxglove client (@foxglove/ws-protocol) decoding the CDR
// samples with their ros2msg schemas under both subprotocol names; the mouse dragged on the scene
// pulls the simulated master (MasterState) to the pointer's target. The Node checks skip, saying
// so, when node, tools/js/node_modules or chromium is missing.
#include "process.hpp"

#include <teleop/dds/participant.hpp>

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
#include <iostream>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace teleop::testing {
namespace {

using namespace teleop_msgs::msg;
using Json = nlohmann::json;

void SleepS(double s) { std::this_thread::sleep_for(std::chrono::duration<double>(s)); }

std::string Yaml(int domain, const std::string& ns) {
  return "fixture: {kind: passive, speed_guidance: true}\n"
         "engine: {coupling: {stiffness: 100.0}}\n"
         "master_plant: {mass: 0.06, damping: 0.5}\n"
         "trajectory:\n"
         "  curve: {type: circle, centre: [0, 0, 0], normal: [0, 0, 1], radius: 0.1, "
         "reference: [1, 0, 0]}\n"
         "  speed: {type: cosine, mean: 0.21, amplitude: 0.2}\n"
         "initial_position: [0.1, 0, 0]\n"
         "operator: {type: tracking, hand_stiffness: 50.0, hand_damping: 2.0, lead_time: 0.05}\n"
         "dds: {domain: " +
         std::to_string(domain) + ", namespace: " + ns +
         "}\n"
         "slaves:\n"
         "  - {id: 1}\n";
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
  void StartView() {
    view_ = std::make_unique<Process>(
        BinDir() + "/teleop",
        std::vector<std::string>{"view", "--config", config_, "--insecure", "--port",
                                 std::to_string(port_)},
        tag_ + "_view.log");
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

  int domain_ = 0, port_ = 0;
  std::string ns_, tag_, config_;
  std::unique_ptr<Process> view_, launch_;
};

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
  // ~60 Hz over 1.5 s with one request in flight: 16-28 under ctest -j2 beside other
  // multi-process tests. The pull itself is checked below on the master's states.
  EXPECT_GT(r["sent"].get<int>(), 5) << out;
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
    EXPECT_EQ(cdr, 7) << out;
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
