// Steering a running `teleop launch` with every steering command of the README (`teleop fixture`,
// `teleop trajectory`, `teleop slave-scale`): each is acknowledged (exit 0), takes effect (read
// back here from ProxyState and SlaveState with the test's own reader), and the launcher keeps
// monitoring (its status line shows the streams at non-zero rates after the commands) and exits
// at --duration with code 0. Before the launcher's relay wrote from a worker thread, its
// listener re-published the fixture command from inside Fast DDS's delivery and deadlocked:
// "NOT acknowledged within 3 s", 0 Hz, no exit at --duration.
//
// The bounds are on what only processes can show (acknowledgement, exit codes, revisions, a rate
// above 10 Hz where the loops run at 1 kHz); nothing here is timing-sensitive at the ms scale.
#include "process.hpp"

#include <teleop/dds/clock.hpp>
#include <teleop/dds/participant.hpp>
#include <teleop/dds/topics.hpp>

#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <map>
#include <memory>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace teleop::testing {
namespace {

using namespace teleop_msgs::msg;

void SleepS(double s) { std::this_thread::sleep_for(std::chrono::duration<double>(s)); }

/// Latest proxy and slave states seen by the test's participant.
struct Latest {
  explicit Latest(const config::DdsConfig& d) : participant(d, "teleop_steering_test") {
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
    const std::int64_t until = dds::MonotonicNs() + static_cast<std::int64_t>(timeout_s * 1e9);
    while (dds::MonotonicNs() < until) {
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

std::string Yaml(const config::DdsConfig& d) {
  return "engine: {coupling: {stiffness: 100.0, damping: 0.35}}\n"
         "master_plant: {mass: 0.06, damping: 0.5}\n"
         "fixture: {kind: passive, speed_guidance: false}\n"
         "trajectory:\n"
         "  curve: {type: circle, centre: [0, 0, 0], normal: [0, 0, 1], radius: 0.1, "
         "reference: [1, 0, 0]}\n"
         "  speed: {type: cosine, mean: 0.21, amplitude: 0.2}\n"
         "initial_position: [0.1, 0, 0]\n"
         "operator: {type: tracking, hand_stiffness: 50.0, hand_damping: 2.0, lead_time: 0.05}\n"
         "dds: {domain: " + std::to_string(d.domain) + ", namespace: " + d.name_space + "}\n"
         "slaves:\n"
         "  - {id: 1}\n"
         "  - {id: 2}\n";
}

TEST(Steering, EveryReadmeCommandIsAcknowledgedTakesEffectAndTheLaunchKeepsMonitoring) {
  CleanSharedMemory();
  config::DdsConfig d;
  d.domain = 40 + static_cast<int>(getpid() % 180);
  d.name_space = "steer" + std::to_string(getpid());
  const std::string config = WriteTempFile("steer.yaml", Yaml(d));
  const std::string tag = "/tmp/teleop_it_" + std::to_string(getpid()) + "_steer";
  const double duration_s = 25.0;
  Latest latest(d);
  Process launch(BinDir() + "/teleop", {"launch", config, "--duration", std::to_string(duration_s)},
                 tag + "_launch.log");
  const std::int64_t launched = dds::MonotonicNs();
  ASSERT_TRUE(latest.Wait([&] { return latest.proxies > 0 && latest.slaves.size() == 2; }, 10.0))
      << launch.Log();
  const std::vector<std::string> where = {"--domain", std::to_string(d.domain), "--namespace",
                                          d.name_space};
  auto run = [&](const std::string& name, std::vector<std::string> args) {
    args.insert(args.end(), where.begin(), where.end());
    Process command(BinDir() + "/teleop", args, tag + "_" + name + ".log");
    EXPECT_TRUE(command.Wait(25.0)) << name << " did not end:\n" << command.Log();
    EXPECT_EQ(command.ExitCode(), 0) << command.Log();
    EXPECT_NE(command.Log().find(", acknowledged"), std::string::npos) << command.Log();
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
  const std::string trajectory = WriteTempFile(
      "steer_trajectory.yaml",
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

  // The launcher still monitors: status lines after the commands show every stream.
  const std::size_t lines_before = StatusLines(launch.Log()).size();
  const double left_s = duration_s - static_cast<double>(dds::MonotonicNs() - launched) * 1e-9;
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
  ASSERT_TRUE(launch.Wait(duration_s + 10.0 -
                          static_cast<double>(dds::MonotonicNs() - launched) * 1e-9))
      << "teleop launch did not end at --duration:\n"
      << launch.Log();
  EXPECT_EQ(launch.ExitCode(), 0) << launch.Log();
  EXPECT_NE(launch.Log().find("fixture revision " + std::to_string(fixture_revision)),
            std::string::npos)
      << launch.Log();
}

}  // namespace
}  // namespace teleop::testing
