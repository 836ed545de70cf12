// Steering a running `teleop launch` with every steering command of the README (`teleop fixture`,
// `teleop trajectory`, `teleop slave-scale`): each is acknowledged (exit 0), takes effect (read
// back here from ProxyState and SlaveState with the test's own reader), and the launcher keeps
// monitoring (its status line shows the streams at non-zero rates after the commands) and exits
// at --duration with code 0. Before the launcher's relay wrote from a worker thread, its
// listener re-published the fixture command from inside Fast DDS's delivery and deadlocked:
// "NOT acknowledged within 3 s", 0 Hz, no exit at --duration.
//
// The launch runs secure by default (docs/security.md): it creates the keystore of its domain
// and namespace under $XDG_STATE_HOME (a private one per test here), and every command, the
// inspection ones (`status`, `echo`, `record`) included, finds that keystore without being told.
// `--insecure` runs and steers the system without DDS Security, and says so.
//
// The bounds are on what only processes can show (acknowledgement, exit codes, revisions, a rate
// above 10 Hz where the loops run at 1 kHz); nothing here is timing-sensitive at the ms scale.
#include "process.hpp"

#include <teleop/config/config.hpp>
#include <teleop/dds/participant.hpp>
#include <teleop/dds/security.hpp>
#include <teleop/dds/topics.hpp>
#include <teleop/rt/clock.hpp>

#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <utility>
#include <vector>

namespace teleop::testing {
namespace {

using namespace teleop_msgs::msg;

namespace fs = std::filesystem;

/// Latest proxy and slave states seen by the test's participant (a monitor when secure).
struct Latest {
  explicit Latest(const config::DdsConfig& d)
      : participant(d, "teleop_steering_test", dds::SecurityRole{dds::RoleKind::kMonitor, 0}) {
    proxy_reader = participant.MakeReader<ProxyState>([this](const ProxyState& p) {
      std::lock_guard<std::mutex> lock(mutex);
      proxy = p;
      ++proxies;
    });
    slave_reader = participant.MakeReader<SlaveState>([this](const SlaveState& s) {
      std::lock_guard<std::mutex> lock(mutex);
      slaves[s.slave_id()] = s;
    });
  }
  ~Latest() {
    slave_reader.reset();
    proxy_reader.reset();
  }
  /// Waits until `pred()` holds (evaluated under the lock); false on timeout.
  template <typename Pred>
  bool Wait(Pred pred, double timeout_s) {
    const std::int64_t until = rt::MonotonicNs() + static_cast<std::int64_t>(timeout_s * 1e9);
    while (rt::MonotonicNs() < until) {
      {
        std::lock_guard<std::mutex> lock(mutex);
        if (pred()) return true;
      }
      SleepS(0.01);
    }
    return false;
  }

  dds::Participant participant;
  std::mutex mutex;
  ProxyState proxy;
  std::uint64_t proxies = 0;
  std::map<std::uint32_t, SlaveState> slaves;
  std::unique_ptr<dds::Reader<ProxyState>> proxy_reader;
  std::unique_ptr<dds::Reader<SlaveState>> slave_reader;
};

/// Rates of one status line of the launcher ("[3 s] master 1000 Hz  cmd 1000 Hz  proxy ...").
struct StatusRates {
  double master = -1, command = -1, proxy = -1, slave = -1;
};
std::vector<StatusRates> StatusLines(const std::string& log) {
  std::vector<StatusRates> lines;
  std::istringstream in(log);
  std::string line;
  while (std::getline(in, line)) {
    const std::size_t at = line.find("] master ");
    if (line.rfind("[", 0) != 0 || at == std::string::npos) continue;
    StatusRates r;
    if (std::sscanf(line.c_str() + at, "] master %lf Hz cmd %lf Hz proxy %lf Hz slave %lf Hz",
                    &r.master, &r.command, &r.proxy, &r.slave) == 4) {
      lines.push_back(r);
    }
  }
  return lines;
}

/// The number of status lines of the launcher, and whether every one ends with `mode`.
std::pair<int, bool> StatusLinesEndWith(const std::string& log, const std::string& mode) {
  std::istringstream in(log);
  std::string line;
  int lines = 0;
  bool all = true;
  while (std::getline(in, line)) {
    // "[12 s] master ...", not the nodes' log lines ("[09:52:37.865] [proxy_node] ...").
    const std::size_t digits = line.find_first_not_of("0123456789", 1);
    if (line.rfind("[", 0) != 0 || digits == 1 || digits == std::string::npos ||
        line.compare(digits, 10, " s] master") != 0) {
      continue;
    }
    ++lines;
    all = all && line.size() >= mode.size() &&
          line.compare(line.size() - mode.size(), mode.size(), mode) == 0;
  }
  return {lines, all};
}

std::string Yaml(const config::DdsConfig& d) {
  return CircleSceneYaml(d.domain, d.name_space, "{kind: passive, speed_guidance: false}") +
         "slaves:\n  - {id: 1}\n  - {id: 2}\n";
}

/// Runs `teleop args... --domain D --namespace NS`, expects exit 0 within 25 s; its output.
std::string RunTool(const std::string& log_path, std::vector<std::string> args,
                    const config::DdsConfig& d) {
  args.insert(args.end(), {"--domain", std::to_string(d.domain), "--namespace", d.name_space});
  Process command(BinDir() + "/teleop", args, log_path);
  EXPECT_TRUE(command.Wait(25.0)) << args[0] << " did not end:\n" << command.Log();
  EXPECT_EQ(command.ExitCode(), 0) << command.Log();
  return command.Log();
}

TEST(Steering, EveryReadmeCommandIsAcknowledgedTakesEffectAndTheLaunchKeepsMonitoring) {
  CleanSharedMemory();
  StateHome state("steer");
  config::DdsConfig d;
  d.domain = 40 + static_cast<int>(getpid() % 180);
  d.name_space = "steer" + std::to_string(getpid());
  const std::string config = WriteTempFile("steer.yaml", Yaml(d));
  const std::string tag = "/tmp/teleop_it_" + std::to_string(getpid()) + "_steer";
  const double duration_s = 30.0;
  // The default: secure, with the keystore the launch creates for its domain and namespace.
  const std::string keystore = dds::DefaultKeystoreDir(d.domain, d.name_space);
  ASSERT_FALSE(fs::exists(keystore));
  Process launch(BinDir() + "/teleop", {"launch", config, "--duration", std::to_string(duration_s)},
                 tag + "_launch.log");
  const std::int64_t launched = rt::MonotonicNs();
  const std::int64_t keys_until = launched + 20'000'000'000LL;
  while (!dds::IsKeystore(keystore) && rt::MonotonicNs() < keys_until && launch.running()) {
    SleepS(0.05);
  }
  ASSERT_TRUE(dds::IsKeystore(keystore)) << launch.Log();
  config::DdsConfig secure = d;
  secure.security_dir = keystore;
  Latest latest(secure);
  ASSERT_TRUE(latest.Wait([&] { return latest.proxies > 0 && latest.slaves.size() == 2; }, 15.0))
      << launch.Log();
  auto run = [&](const std::string& name, std::vector<std::string> args) {
    const std::string log = RunTool(tag + "_" + name + ".log", std::move(args), d);
    EXPECT_NE(log.find(", acknowledged"), std::string::npos) << log;
    EXPECT_NE(log.find("secure (keystore " + keystore + ")"), std::string::npos) << log;
  };

  // 1. teleop fixture active --speed-guidance on.
  std::uint64_t fixture_revision = 0;
  {
    std::lock_guard<std::mutex> lock(latest.mutex);
    EXPECT_EQ(latest.proxy.fixture(), dds::FixtureCode(core::FixtureKind::kPassive));
    EXPECT_FALSE(latest.proxy.speed_guidance());
    EXPECT_EQ(latest.proxy.fixture_revision(), 0u);
  }
  run("fixture", {"fixture", "active", "--speed-guidance", "on"});
  EXPECT_TRUE(latest.Wait(
      [&] {
        fixture_revision = latest.proxy.fixture_revision();
        return latest.proxy.fixture() == dds::FixtureCode(core::FixtureKind::kActive) &&
               latest.proxy.speed_guidance() && fixture_revision > 0;
      },
      3.0));

  // 2. teleop trajectory FILE: another circle (radius 0.12 m), the proxy's trajectory revision
  // becomes the command's.
  const std::string trajectory =
      WriteTempFile("steer_trajectory.yaml",
                    "trajectory:\n"
                    "  curve: {type: circle, centre: [0, 0, 0], normal: [0, 0, 1], radius: 0.12, "
                    "reference: [1, 0, 0]}\n"
                    "  speed: {type: constant, speed: 0.1}\n");
  run("trajectory", {"trajectory", trajectory});
  EXPECT_TRUE(latest.Wait([&] { return latest.proxy.trajectory_revision() > 0; }, 3.0));

  // 3. teleop slave-scale 0.5 --slave-id 2: slave 2 scales by 0.5, slave 1 keeps 1.
  run("slave_scale", {"slave-scale", "0.5", "--slave-id", "2"});
  EXPECT_TRUE(latest.Wait(
      [&] {
        const auto& s = latest.slaves[2].scale();
        return s[0] == 0.5 && s[1] == 0.5 && s[2] == 0.5;
      },
      3.0));
  {
    std::lock_guard<std::mutex> lock(latest.mutex);
    EXPECT_EQ(latest.slaves[1].scale()[0], 1.0);
  }

  // The inspection commands find the launch's keystore too: status, echo, record.
  const std::string status = RunTool(tag + "_status.log", {"status", "--listen", "1"}, d);
  EXPECT_NE(status.find("secure (keystore " + keystore + ")"), std::string::npos) << status;
  EXPECT_NE(status.find("master/state"), std::string::npos) << status;
  const std::string echo =
      RunTool(tag + "_echo.log", {"echo", "proxy_state", "--count", "3", "--timeout", "10"}, d);
  EXPECT_NE(echo.find("traj_rev"), std::string::npos) << echo;
  const std::string demo = tag + "_demo.rec";
  fs::remove(demo);
  const std::string record =
      RunTool(tag + "_record.log", {"record", demo, "--duration", "1", "--wait", "10"}, d);
  EXPECT_TRUE(fs::exists(demo)) << record;
  fs::remove(demo);

  // The launcher still monitors: status lines after the commands show every stream.
  const std::size_t lines_before = StatusLines(launch.Log()).size();
  const double left_s = duration_s - static_cast<double>(rt::MonotonicNs() - launched) * 1e-9;
  ASSERT_GT(left_s, 2.5) << "the commands took too long to leave a monitoring window";
  SleepS(2.5);
  const std::vector<StatusRates> lines = StatusLines(launch.Log());
  ASSERT_GE(lines.size(), lines_before + 1) << launch.Log();
  for (std::size_t i = lines_before; i < lines.size(); ++i) {
    EXPECT_GT(lines[i].master, 10.0) << launch.Log();
    EXPECT_GT(lines[i].command, 10.0) << launch.Log();
    EXPECT_GT(lines[i].proxy, 10.0) << launch.Log();
    EXPECT_GT(lines[i].slave, 10.0) << launch.Log();
  }

  // ... and ends at --duration with code 0, its report naming the fixture revision set.
  ASSERT_TRUE(
      launch.Wait(duration_s + 10.0 - static_cast<double>(rt::MonotonicNs() - launched) * 1e-9))
      << "teleop launch did not end at --duration:\n"
      << launch.Log();
  EXPECT_EQ(launch.ExitCode(), 0) << launch.Log();
  EXPECT_NE(launch.Log().find("fixture revision " + std::to_string(fixture_revision)),
            std::string::npos)
      << launch.Log();
  // The report's round trip by stage (tools/round_trip_stages.hpp): one host, so every stage.
  EXPECT_NE(launch.Log().find("  round trip by stage (us, p50 / p99 / max, "), std::string::npos)
      << launch.Log();
  EXPECT_NE(launch.Log().find("; proxy -> master callback "), std::string::npos) << launch.Log();
  // It said it ran secure: at the start, on every status line and in the report.
  EXPECT_NE(
      launch.Log().find("teleop launch: security on: keystore " + keystore + " (created now)"),
      std::string::npos)
      << launch.Log();
  const auto [secure_lines, all_secure] = StatusLinesEndWith(launch.Log(), " | secure");
  EXPECT_GT(secure_lines, 10) << launch.Log();
  EXPECT_TRUE(all_secure) << launch.Log();
  EXPECT_NE(launch.Log().find("\n  security on: keystore " + keystore), std::string::npos)
      << launch.Log();
}

/// Parameter: `teleop launch --one-process` (one setup_node, its participants joined
/// in-process, seen and steered from the other processes over the network) or not.
class SteeringDeployment : public ::testing::TestWithParam<bool> {};

TEST_P(SteeringDeployment, AnInsecureLaunchSaysSoAndIsSteeredWithInsecure) {
  const bool one_process = GetParam();
  CleanSharedMemory();
  StateHome state("insecure");
  config::DdsConfig d;
  d.domain = 40 + static_cast<int>((getpid() + 7 + (one_process ? 3 : 0)) % 180);
  d.name_space = "insecure" + std::to_string(getpid()) + (one_process ? "one" : "");
  const std::string config = WriteTempFile("insecure.yaml", Yaml(d));
  const std::string tag = "/tmp/teleop_it_" + std::to_string(getpid()) + "_insecure" +
                          (one_process ? "_one_process" : "");
  const double duration_s = 12.0;
  Latest latest(d);
  std::vector<std::string> args = {"launch", config, "--insecure", "--duration",
                                   std::to_string(duration_s)};
  if (one_process) args.push_back("--one-process");
  Process launch(BinDir() + "/teleop", args, tag + "_launch.log");
  ASSERT_TRUE(latest.Wait([&] { return latest.proxies > 0 && latest.slaves.size() == 2; }, 10.0))
      << launch.Log();
  const std::string fixture = RunTool(tag + "_fixture.log", {"fixture", "active", "--insecure"}, d);
  EXPECT_NE(fixture.find(", insecure, acknowledged"), std::string::npos) << fixture;
  EXPECT_TRUE(latest.Wait(
      [&] { return latest.proxy.fixture() == dds::FixtureCode(core::FixtureKind::kActive); }, 3.0));
  // Without --insecure, a command finds no keystore for the domain and namespace and says it
  // joins insecure.
  const std::string status = RunTool(tag + "_status.log", {"status", "--listen", "1"}, d);
  EXPECT_NE(status.find("joining insecure"), std::string::npos) << status;
  ASSERT_TRUE(launch.Wait(duration_s + 10.0)) << launch.Log();
  EXPECT_EQ(launch.ExitCode(), 0) << launch.Log();
  EXPECT_NE(launch.Log().find("teleop launch: security OFF (--insecure)"), std::string::npos)
      << launch.Log();
  const auto [insecure_lines, all_insecure] = StatusLinesEndWith(launch.Log(), " | INSECURE");
  EXPECT_GT(insecure_lines, 5) << launch.Log();
  EXPECT_TRUE(all_insecure) << launch.Log();
  EXPECT_FALSE(fs::exists(dds::DefaultKeystoreDir(d.domain, d.name_space)));
  // The launcher's own report heard the master and both slaves (from another process).
  EXPECT_NE(launch.Log().find(one_process ? "children: setup_node exit code 0;"
                                          : "master_node exit code 0;"),
            std::string::npos)
      << launch.Log();
  if (!one_process) {
    EXPECT_EQ(launch.Log().find("setup_node"), std::string::npos) << launch.Log();
  }
}

INSTANTIATE_TEST_SUITE_P(Launch, SteeringDeployment, ::testing::Values(false, true),
                         [](const ::testing::TestParamInfo<bool>& info) {
                           return info.param ? std::string("OneProcess")
                                             : std::string("ProcessPerNode");
                         });

}  // namespace
}  // namespace teleop::testing
