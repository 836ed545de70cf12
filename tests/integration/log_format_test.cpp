// `--log-format json` of the nodes (dds/src/node_main.cpp, docs/cli.md): every line a node writes
// is one JSON object with time, node, level and message. JsonLogLine's escaping is checked by
// parsing its output back; each node runs for a second over loopback DDS and its whole output is
// parsed line by line.
#include "process.hpp"

#include <teleop/dds/log_format.hpp>

#include <gtest/gtest.h>
#include <unistd.h>
#include <nlohmann/json.hpp>

#include <sstream>
#include <string>

namespace teleop::testing {
namespace {

using Json = nlohmann::json;

TEST(JsonLogLine, ParsesBackToTheSameFieldsWithQuotesControlsAndUtf8) {
  const std::string message = "say \"hi\"\\ to\ta\nnew line \x01 \xc3\xa9";
  // 2026-12-16T15:03:24.123456Z (date -u -d @1797433404), with 789 ns that the microseconds
  // cut off.
  const std::int64_t ns = 1'797'433'404'123'456'789LL;
  const std::string line = dds::JsonLogLine(ns, "master_node", "warning", message);
  EXPECT_EQ(line.find('\n'), std::string::npos) << line;
  const Json j = Json::parse(line);
  EXPECT_EQ(j.at("time"), "2026-12-16T15:03:24.123456Z");
  EXPECT_EQ(j.at("node"), "master_node");
  EXPECT_EQ(j.at("level"), "warning");
  EXPECT_EQ(j.at("message"), message);
  EXPECT_EQ(j.size(), 4u);
}

TEST(JsonLogLine, TimesBeforeTheEpochRoundDownToTheSecond) {
  const Json j = Json::parse(dds::JsonLogLine(-1'500'000'000LL, "n", "info", ""));
  EXPECT_EQ(j.at("time"), "1969-12-31T23:59:58.500000Z");
}

class NodeLog : public ::testing::TestWithParam<const char*> {};

TEST_P(NodeLog, EveryLineIsOneJsonObjectWithTimeNodeLevelAndMessage) {
  const std::string node = GetParam();
  const std::string tag = std::to_string(getpid()) + "_" + node;
  const std::string log = "/tmp/teleop_it_" + tag + "_json.log";
  Process p(BinDir() + "/" + node,
            {"--config", SourceDir() + "/config/demo.yaml", "--domain", "197", "--namespace",
             "logjson" + std::to_string(getpid()), "--duration", "1", "--log-format", "json"},
            log);
  ASSERT_TRUE(p.Wait(30.0)) << node << " did not stop after --duration 1:\n" << p.Log();
  EXPECT_EQ(p.ExitCode(), 0) << p.Log();
  std::istringstream lines(p.Log());
  std::string line;
  int count = 0;
  bool starting = false;
  bool stopped = false;
  while (std::getline(lines, line)) {
    SCOPED_TRACE(line);
    Json j;
    ASSERT_NO_THROW(j = Json::parse(line));
    ASSERT_TRUE(j.is_object());
    EXPECT_EQ(j.size(), 4u);
    EXPECT_EQ(j.at("node"), node);
    const std::string level = j.at("level");
    EXPECT_TRUE(level == "trace" || level == "debug" || level == "info" || level == "warning" ||
                level == "error" || level == "critical")
        << level;
    const std::string time = j.at("time");
    ASSERT_EQ(time.size(), 27u);  // YYYY-MM-DDTHH:MM:SS.uuuuuuZ
    EXPECT_EQ(time[10], 'T');
    EXPECT_EQ(time.back(), 'Z');
    const std::string message = j.at("message");
    starting = starting || message.rfind("starting:", 0) == 0;
    stopped = stopped || message == "stopped";
    ++count;
  }
  EXPECT_TRUE(starting) << p.Log();
  EXPECT_TRUE(stopped) << p.Log();
  EXPECT_GE(count, 2);
}

INSTANTIATE_TEST_SUITE_P(EveryNode, NodeLog,
                         ::testing::Values("master_node", "proxy_node", "slave_node", "link_node"));

TEST(NodeLog, RefusesAnUnknownFormatNamingTheOption) {
  const std::string log = "/tmp/teleop_it_" + std::to_string(getpid()) + "_json_bad.log";
  Process p(BinDir() + "/master_node", {"--log-format", "xml"}, log);
  ASSERT_TRUE(p.Wait(10.0)) << p.Log();
  EXPECT_EQ(p.ExitCode(), 2) << p.Log();
  EXPECT_NE(p.Log().find("--log-format"), std::string::npos) << p.Log();
  EXPECT_NE(p.Log().find("xml"), std::string::npos) << p.Log();
}

}  // namespace
}  // namespace teleop::testing
