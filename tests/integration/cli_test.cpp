// The command line of build/bin/teleop refuses bad numbers and a missing output folder up front:
// every floating-point option is finite and in its range (CLI11's own range checks let NaN
// through: `teleop launch --duration nan` never ended), the message names the option, what was
// expected and what was found; `teleop record` into a missing folder is refused before it waits
// for a master; the security options are refused where they contradict each other or name no
// keystore. None of these starts a DDS participant.
#include "process.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

namespace teleop::testing {
namespace {

struct BadOption {
  std::vector<std::string> args;
  std::string option;  // Named in the message.
  std::string found;   // The value echoed back.
};

class CommandLine : public ::testing::TestWithParam<BadOption> {};

TEST_P(CommandLine, RefusesANonFiniteOrOutOfRangeNumberNamingTheOption) {
  const BadOption& bad = GetParam();
  const std::string log = "/tmp/teleop_it_" + std::to_string(getpid()) + "_cli.log";
  Process teleop(BinDir() + "/teleop", bad.args, log);
  // A refused command line ends at once; the bound only catches a command that started running.
  ASSERT_TRUE(teleop.Wait(10.0)) << "still running:\n" << teleop.Log();
  EXPECT_NE(teleop.ExitCode(), 0) << teleop.Log();
  const std::string text = teleop.Log();
  EXPECT_NE(text.find(bad.option + ": expected a finite number in "), std::string::npos) << text;
  EXPECT_NE(text.find("found " + bad.found), std::string::npos) << text;
}

INSTANTIATE_TEST_SUITE_P(
    EverySubcommand, CommandLine,
    ::testing::Values(BadOption{{"launch", "--duration", "nan"}, "--duration", "nan"},
                      BadOption{{"launch", "--duration", "inf"}, "--duration", "inf"},
                      BadOption{{"launch", "--duration", "-1"}, "--duration", "-1"},
                      BadOption{{"record", "x.rec", "--duration", "nan"}, "--duration", "nan"},
                      BadOption{{"record", "x.rec", "--wait", "inf"}, "--wait", "inf"},
                      BadOption{{"record", "x.rec", "--rate", "nan"}, "--rate", "nan"},
                      BadOption{{"echo", "master_state", "--timeout", "nan"}, "--timeout", "nan"},
                      BadOption{{"status", "--listen", "inf"}, "--listen", "inf"},
                      BadOption{{"slave-scale", "nan"}, "scale", "nan"},
                      BadOption{{"sim", "step", "--duration", "nan"}, "--duration", "nan"},
                      BadOption{{"sim", "step", "--release-at", "inf"}, "--release-at", "inf"},
                      BadOption{{"sim", "figures", "--duration", "inf"}, "--duration", "inf"},
                      BadOption{
                          {"sim", "experiment", "pause", "--duration", "nan"}, "--duration", "nan"},
                      BadOption{{"link", "set", "--delay-ms", "nan"}, "--delay-ms", "nan"},
                      BadOption{{"link", "set", "--loss", "1.5"}, "--loss", "1.5"},
                      BadOption{{"link", "set", "--jitter-ms", "-1"}, "--jitter-ms", "-1"}));

TEST(Record, RefusesAMissingFolderBeforeItWaitsForAMaster) {
  const std::string dir = "/tmp/teleop_it_" + std::to_string(getpid()) + "_missing/sub";
  std::filesystem::remove_all(dir);
  const std::string log = "/tmp/teleop_it_" + std::to_string(getpid()) + "_cli_record.log";
  // With a folder it would wait up to 60 s for a master (none runs on this domain).
  Process record(BinDir() + "/teleop",
                 {"record", dir + "/demo.rec", "--wait", "60", "--domain", "231", "--namespace",
                  "cli" + std::to_string(getpid())},
                 log);
  ASSERT_TRUE(record.Wait(10.0)) << "teleop record waited instead of refusing:\n" << record.Log();
  EXPECT_EQ(record.ExitCode(), 2) << record.Log();
  EXPECT_NE(record.Log().find(dir), std::string::npos) << record.Log();
  EXPECT_EQ(record.Log().find("waiting for"), std::string::npos) << record.Log();
  EXPECT_FALSE(std::filesystem::exists(dir));
}

TEST(NodeCommandLine, RefusesANonFiniteDurationNamingTheOption) {
  for (const char* node : {"master_node", "proxy_node", "slave_node", "link_node"}) {
    for (const char* bad : {"nan", "inf", "-1"}) {
      const std::string log = "/tmp/teleop_it_" + std::to_string(getpid()) + "_node_cli.log";
      Process p(BinDir() + "/" + node, {"--duration", bad}, log);
      ASSERT_TRUE(p.Wait(10.0)) << node << " --duration " << bad << " started:\n" << p.Log();
      EXPECT_EQ(p.ExitCode(), 2) << p.Log();
      EXPECT_NE(p.Log().find("--duration: expected a finite number in [0, 1e+06] s, found " +
                             std::string(bad)),
                std::string::npos)
          << p.Log();
    }
  }
}

// link_node's own options (docs/link.md): each refusal names the option or variable, what was
// expected and what was found, and nothing starts.
TEST(NodeCommandLine, LinkNodeRefusesBadRelayOptions) {
  struct Case {
    std::vector<std::string> args;
    std::vector<std::string> env;
    std::string message;
    int exit_code = 2;  // 2: a bad command line or configuration; 1: a failure at start.
  };
  const std::vector<Case> cases = {
      {{"--datagrams", "p1"},
       {},
       "--datagrams: expected two interface names PORT_A,PORT_B, "
       "found 'p1'"},
      {{"--datagrams", "a,b,c"}, {}, "found 'a,b,c'"},
      {{"--dds-netns", "../x"}, {}, "--dds-netns: expected a name of /run/netns, found '../x'"},
      {{"--domain-b", "300"}, {}, "--domain-b: expected a DDS domain id in [0, 232], found '300'"},
      {{"--datagrams", "nosuch0,nosuch1", "--duration", "1"},
       {},
       "datagram relay, port nosuch0: no such interface",
       1},
      {{"--domain", "3", "--domain-b", "4", "--duration", "1"},
       {"ROS_DISCOVERY_SERVER=127.0.0.1:11811"},
       "ROS_DISCOVERY_SERVER: expected unset for the topic relay"},
  };
  for (const Case& c : cases) {
    const std::string log = "/tmp/teleop_it_" + std::to_string(getpid()) + "_link_cli.log";
    rt::ChildProcess p(BinDir() + "/link_node", c.args, log, c.env);
    ASSERT_TRUE(p.Wait(10.0)) << "link_node started";
    std::ifstream in(log);
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    EXPECT_EQ(p.ExitCode(), c.exit_code) << text;
    EXPECT_NE(text.find(c.message), std::string::npos) << "expected: " << c.message << "\n" << text;
  }
}

/// Runs `teleop args`, expects a refusal (non-zero exit, at once) whose text holds `message`.
void ExpectRefused(const std::vector<std::string>& args, const std::string& message) {
  const std::string log = "/tmp/teleop_it_" + std::to_string(getpid()) + "_cli_security.log";
  Process teleop(BinDir() + "/teleop", args, log);
  ASSERT_TRUE(teleop.Wait(10.0)) << "still running:\n" << teleop.Log();
  EXPECT_NE(teleop.ExitCode(), 0) << teleop.Log();
  EXPECT_NE(teleop.Log().find(message), std::string::npos) << teleop.Log();
}

TEST(SecurityOptions, AreRefusedWhereTheyContradictOrNameNoKeystore) {
  const std::string where = "cli" + std::to_string(getpid());
  ExpectRefused({"fixture", "active", "--secure", "/tmp", "--insecure", "--namespace", where},
                "--secure excludes --insecure");
  ExpectRefused({"status", "--secure", "/nonexistent/keys", "--namespace", where},
                "expected a keystore directory of `teleop keys create`, found "
                "'/nonexistent/keys' (not a directory)");
  ExpectRefused({"launch", "--secure", "/nonexistent/keys", "--namespace", where},
                "found '/nonexistent/keys' (not a directory)");
  // A file that sets dds.security_dir: --insecure cannot switch the nodes' security off.
  const std::string config = WriteTempFile(
      "cli_secure_" + std::to_string(getpid()) + ".yaml",
      "dds: {domain: 231, namespace: " + where + ", security_dir: keys}\nslaves:\n  - {id: 1}\n");
  ExpectRefused({"launch", config, "--insecure", "--duration", "1"},
                "--insecure: the configuration sets dds.security_dir: 'keys'");
  // Emulated hosts through a Discovery Server with security (the launch's default): Fast DDS
  // 2.9 has no secure Discovery Server, so the launch refuses before it makes a keystore or a
  // namespace (static peers, the default discovery, run secure: hosts_test.cpp).
  const std::string hosts = WriteTempFile(
      "cli_hosts_" + std::to_string(getpid()) + ".yaml",
      "dds: {domain: 231, namespace: " + where +
          "}\nslaves:\n  - {id: 1}\nhosts:\n  discovery: server\n  list:\n"
          "    - {name: a, nodes: [master]}\n    - {name: b, nodes: [proxy, slaves]}\n");
  ExpectRefused({"launch", hosts, "--duration", "1"},
                "hosts.discovery: expected peers for a secure launch (DDS Security through a "
                "Discovery Server needs Fast DDS 2.10; Debian 12 has 2.9), found 'server'");
}

}  // namespace
}  // namespace teleop::testing
