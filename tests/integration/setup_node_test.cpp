// setup_node (setup_node/main.cpp, docs/deployment.md "One process per setup"): the master, the
// proxy and the slaves of one configuration in one process, each its own participant and thread.
// Checked here: every line names the node that wrote it; the master's loop is closed by the
// in-process proxy (its round-trip statistics); the master ending (--stats-cycles) ends the
// setup; a node that fails to start (a missing replay file) stops the others, with its error
// named and the exit code of a bad configuration. Steering from other processes:
// steering_test.cpp (launch --one-process).
#include "process.hpp"

#include <teleop/config/config.hpp>
#include <teleop/dds/participant.hpp>
#include <teleop/dds/security.hpp>
#include <teleop/rt/realtime.hpp>

#include <gtest/gtest.h>
#include <unistd.h>
#include <nlohmann/json.hpp>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>

namespace teleop::testing {
namespace {

using Json = nlohmann::json;

std::string Tag(const std::string& what) {
  return "/tmp/teleop_it_" + std::to_string(getpid()) + "_setup_" + what;
}

TEST(SetupNode, RunsTheWholeSetupInOneProcessEachLineNamingItsNode) {
  CleanSharedMemory();
  const int domain = 60 + static_cast<int>(getpid() % 150);
  const std::string ns = "setup" + std::to_string(getpid());
  const std::string config = WriteTempFile(
      "setup.yaml",
      CircleSceneYaml(domain, ns, "{kind: passive, speed_guidance: true}", "udp_only: true") +
          "slaves:\n  - {id: 1}\n  - {id: 2, scaling: {scale: 0.5}, initial_position: [0.0, 0.1, "
          "0.0]}\n");
  const std::string stats = Tag("stats.json");
  std::filesystem::remove(stats);
  const unsigned cycles = 1500;
  Process p(BinDir() + "/setup_node",
            {"--config", config, "--log-format", "json", "--duration", "30", "--stats-json", stats,
             "--stats-cycles", std::to_string(cycles)},
            Tag("run.log"));
  ASSERT_TRUE(p.Wait(40.0)) << "setup_node did not end:\n" << p.Log();
  EXPECT_EQ(p.ExitCode(), 0) << p.Log();

  // Every line is one JSON object naming its node; each node of the setup logged.
  std::set<std::string> nodes;
  bool both_slaves = false, stopped = false, master_stats = false;
  std::istringstream lines(p.Log());
  std::string line;
  while (std::getline(lines, line)) {
    SCOPED_TRACE(line);
    Json j;
    ASSERT_NO_THROW(j = Json::parse(line));
    const std::string node = j.at("node");
    const std::string message = j.at("message");
    nodes.insert(node);
    if (node == "slave_node" && message.rfind("slave 2: scale [0.5, 0.5, 0.5]", 0) == 0) {
      both_slaves = true;
    }
    if (node == "master_node" && message.rfind("stats: ", 0) == 0) master_stats = true;
    if (node == "setup_node" && message == "stopped") stopped = true;
  }
  EXPECT_EQ(nodes, (std::set<std::string>{"setup_node", "master_node", "proxy_node", "slave_node"}))
      << p.Log();
  EXPECT_TRUE(both_slaves) << p.Log();
  EXPECT_TRUE(master_stats) << p.Log();
  EXPECT_TRUE(stopped) << p.Log();

  // The master's loop was closed by the proxy of its own process: answers to at least half the
  // measured cycles (a loop not closed has none; the loaded 2-core VM lost up to 22 % of them,
  // 2026-12-17), and the setup ended with the master's measurement, long before --duration.
  std::ifstream in(stats);
  ASSERT_TRUE(in.good()) << p.Log();
  const Json s = Json::parse(in);
  EXPECT_EQ(s.at("cycles").get<unsigned>(), cycles);
  EXPECT_GE(s.at("round_trip").at("count").get<double>(), 0.5 * cycles) << s.dump();
  EXPECT_LT(s.at("wall_ns").get<double>(), 10e9) << s.dump();
  std::filesystem::remove(stats);
}

TEST(SetupNode, ANodeThatFailsToStartStopsTheOthersAndNamesItsError) {
  CleanSharedMemory();
  const int domain = 60 + static_cast<int>((getpid() + 1) % 150);
  const std::string ns = "setupfail" + std::to_string(getpid());
  const std::string missing = Tag("no_such_recording.csv");
  std::filesystem::remove(missing);
  // The master's device is a replay of a file that does not exist: only the master fails, in
  // its constructor, while the proxy and the slave are starting or running.
  const std::string config =
      WriteTempFile("setup_fail.yaml", CircleSceneYaml(domain, ns) +
                                           "master: {device: replay, replay_file: " + missing +
                                           "}\nslaves:\n  - id: 1\n");
  Process p(BinDir() + "/setup_node", {"--config", config, "--duration", "30"}, Tag("fail.log"));
  ASSERT_TRUE(p.Wait(20.0)) << "the setup went on without its master:\n" << p.Log();
  EXPECT_NE(p.ExitCode(), 0) << p.Log();
  const std::string log = p.Log();
  // The failing node is named with the file, and the others logged their end.
  const std::size_t master_error = log.find("] [master_node] [error] ");
  ASSERT_NE(master_error, std::string::npos) << log;
  EXPECT_NE(log.find(missing, master_error), std::string::npos) << log;
  EXPECT_NE(log.find("] [proxy_node] [info] steps "), std::string::npos) << log;
  EXPECT_NE(log.find("] [slave_node] [info] slave 1: cycles "), std::string::npos) << log;
  EXPECT_NE(log.find("] [setup_node] [info] stopped"), std::string::npos) << log;
}

// Secure: each node of the process authenticates with its own role of the keystore, the loop
// closes, and a participant without the keystore hears none of it.
TEST(SetupNode, RunsSecureWithEachNodesRoleAndAnInsecurePeerHearsNothing) {
  CleanSharedMemory();
  const std::string keys = Tag("keys");
  std::filesystem::remove_all(keys);
  dds::KeystoreOptions options;
  options.valid_days = 2.0;
  dds::CreateKeystore(keys, options);  // Roles master, proxy, launch, cli, monitor, slave_1.
  config::DdsConfig d;
  d.domain = 60 + static_cast<int>((getpid() + 3) % 150);
  d.name_space = "setupsec" + std::to_string(getpid());
  const std::string config = WriteTempFile(
      "setup_secure.yaml", CircleSceneYaml(d.domain, d.name_space) + "slaves:\n  - {id: 1}\n");
  std::atomic<int> overheard{0};
  dds::Participant outsider(d, "teleop_outsider");
  auto reader = outsider.MakeReader<teleop_msgs::msg::MasterState>(
      [&](const teleop_msgs::msg::MasterState&) { ++overheard; });
  const std::string stats = Tag("secure_stats.json");
  std::filesystem::remove(stats);
  const unsigned cycles = 1000;
  Process p(BinDir() + "/setup_node",
            {"--config", config, "--secure", keys, "--duration", "30", "--stats-json", stats,
             "--stats-cycles", std::to_string(cycles)},
            Tag("secure.log"));
  ASSERT_TRUE(p.Wait(40.0)) << p.Log();
  EXPECT_EQ(p.ExitCode(), 0) << p.Log();
  EXPECT_NE(p.Log().find("security on ("), std::string::npos) << p.Log();
  std::ifstream in(stats);
  ASSERT_TRUE(in.good()) << p.Log();
  const Json s = Json::parse(in);
  EXPECT_GE(s.at("round_trip").at("count").get<double>(), 0.5 * cycles) << s.dump();
  EXPECT_EQ(overheard.load(), 0);
  reader.reset();
  std::filesystem::remove(stats);
  std::filesystem::remove_all(keys);
}

// With --realtime the loops run SCHED_FIFO and every Fast DDS thread SCHED_OTHER: at SCHED_FIFO
// two of them livelocked with five participants in one process (docs/realtime.md).
TEST(SetupNode, UnderRealtimeOnlyTheLoopsRunFifoAndTheDdsThreadsDoNot) {
  if (!rt::WhyFifoRefused(rt::ReadRealtimeLimits(), 80).empty()) {
    GTEST_SKIP() << "SCHED_FIFO 80 not allowed here: "
                 << rt::WhyFifoRefused(rt::ReadRealtimeLimits(), 80);
  }
  CleanSharedMemory();
  const int domain = 60 + static_cast<int>((getpid() + 2) % 150);
  const std::string ns = "setuprt" + std::to_string(getpid());
  const std::string config = WriteTempFile(
      "setup_rt.yaml",
      CircleSceneYaml(domain, ns, "{kind: passive, speed_guidance: true}", "udp_only: true") +
          "slaves:\n  - {id: 1}\n  - {id: 2}\n  - {id: 3}\n  - {id: 4}\n");
  Process p(BinDir() + "/setup_node", {"--config", config, "--realtime", "--duration", "4"},
            Tag("rt.log"));
  SleepS(2.5);  // Every loop has entered (EnterLoop) by then.
  int fifo_loops = 0, fifo_others = 0, threads = 0;
  std::string seen;
  for (const rt::ThreadSchedule& t : rt::ReadThreadSchedules(p.pid())) {
    ++threads;
    seen += " " + std::to_string(t.tid) + ":" + std::to_string(t.policy) + "/" +
            std::to_string(t.rt_priority);
    if (t.policy == 0) continue;
    if (t.rt_priority == 80) {
      ++fifo_loops;
    } else {
      ++fifo_others;
    }
  }
  ASSERT_TRUE(p.Wait(30.0)) << "setup_node did not end at --duration:\n" << p.Log();
  EXPECT_EQ(p.ExitCode(), 0) << p.Log();
  // Master, proxy and 4 slaves: 6 loops at the default priority 80, nothing else at SCHED_FIFO.
  EXPECT_EQ(fifo_loops, 6) << seen << "\n" << p.Log();
  EXPECT_EQ(fifo_others, 0) << seen << "\n" << p.Log();
  EXPECT_GT(threads, 20) << seen;  // The Fast DDS threads of six participants were there.
  EXPECT_NE(p.Log().find("the DDS threads stay SCHED_OTHER in this process"), std::string::npos)
      << p.Log();
}

TEST(SetupNode, RefusesTheMastersBenchmarkOptionsWithoutAValue) {
  Process p(BinDir() + "/setup_node", {"--stats-cycles"}, Tag("bad.log"));
  ASSERT_TRUE(p.Wait(10.0)) << p.Log();
  EXPECT_EQ(p.ExitCode(), 2) << p.Log();
  EXPECT_NE(p.Log().find("setup_node: --stats-cycles needs a value"), std::string::npos) << p.Log();
}

TEST(SetupNode, LaunchRefusesOneProcessWhereNodesMustBeApart) {
  const std::string base = CircleSceneYaml(59, "setupapart") + "slaves:\n  - {id: 1}\n";
  const std::string link = WriteTempFile("setup_link.yaml", base + "link: {enabled: true}\n");
  Process p(BinDir() + "/teleop",
            {"launch", link, "--insecure", "--one-process", "--duration", "1"}, Tag("apart.log"));
  ASSERT_TRUE(p.Wait(20.0)) << p.Log();
  EXPECT_EQ(p.ExitCode(), 2) << p.Log();
  EXPECT_NE(p.Log().find("--one-process: expected link.enabled: false"), std::string::npos)
      << p.Log();
  EXPECT_EQ(p.Log().find("setup_node exit code"), std::string::npos) << p.Log();
}

}  // namespace
}  // namespace teleop::testing
