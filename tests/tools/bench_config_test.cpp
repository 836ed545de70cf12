// `teleop bench` writes each run's configuration as config/demo.yaml with YAML node overrides
// (tools/bench_runs.cpp, BenchConfigYaml): the dds section and the slaves replaced, everything
// else as loaded from the file.
#include "../../tools/bench.hpp"

#include <teleop/config/config.hpp>

#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

namespace teleop::tools::benchmarks {
namespace {

std::string DemoPath() { return std::string(TELEOP_TEST_SOURCE_DIR) + "/config/demo.yaml"; }

TEST(BenchConfig, ReplacesTheDdsSectionAndTheSlavesAndKeepsTheRest) {
  const std::string base = ReadText(DemoPath());
  ASSERT_FALSE(base.empty());
  const config::TeleopConfig demo = config::LoadConfigFile(DemoPath());
  const config::TeleopConfig run =
      config::LoadConfigText(BenchConfigYaml(base, DemoPath(), 171, "bench_7_3", false, 3));
  EXPECT_EQ(run.dds.domain, 171);
  EXPECT_EQ(run.dds.name_space, "bench_7_3");
  EXPECT_FALSE(run.dds.udp_only);
  ASSERT_EQ(run.slaves.size(), 3u);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(run.slaves[i].id, i + 1);
  // The rest is the file's.
  EXPECT_EQ(run.fixture.kind, demo.fixture.kind);
  EXPECT_EQ(run.fixture.speed_guidance, demo.fixture.speed_guidance);
  EXPECT_EQ(run.engine.coupling.stiffness, demo.engine.coupling.stiffness);
  EXPECT_EQ(run.master.rate_hz, demo.master.rate_hz);
  EXPECT_EQ(run.trajectory.curve.kind, demo.trajectory.curve.kind);
}

TEST(BenchConfig, WithoutSlavesTheFileKeepsItsOwn) {
  const std::string base = "slaves:\n  - {id: 4}\n  - {id: 9}\n";
  const config::TeleopConfig run =
      config::LoadConfigText(BenchConfigYaml(base, "<test>", 150, "b", true, 0));
  ASSERT_EQ(run.slaves.size(), 2u);
  EXPECT_EQ(run.slaves[1].id, 9);
  EXPECT_TRUE(run.dds.udp_only);
}

TEST(BenchConfig, ABadBaseFileIsAnErrorBeforeAnyProcessStarts) {
  EXPECT_THROW(BenchConfigYaml("no_such_section: 1\n", "<test>", 150, "b", true, 1),
               config::ConfigError);
}

// The slave's proxy losses of a setup run: only those logged before the master's "stats:" line
// (the measurement's end). This log is what the nodes wrote in a 1-setup run of
// `teleop bench --sections setups` (2026-12-16): the one loss 61 ms after the master stopped,
// which every run showed, made a perfect run fail the rule.
TEST(BenchLogs, AProxyLossAfterTheMasterEndedIsNotALossOfTheRun) {
  const std::string master =
      "[21:37:00.500] [master_node] [info] started\n"
      "[21:37:11.567] [master_node] [info] stats: 10000 cycles, round trip p50 149 us\n"
      "[21:37:11.571] [master_node] [info] stopped\n";
  const std::string slave =
      "[21:37:00.820] [slave_node] [info] status: following\n"
      "[21:37:11.632] [slave_node] [warning] proxy lost: no tracking proxy state for 50 ms\n"
      "[21:37:11.834] [slave_node] [info] slave 1: cycles 11021 proxy losses 1\n";
  EXPECT_EQ(CountLoggedBefore(slave, "proxy lost:", master, "stats: "), 0);
  const std::string during =
      "[21:37:05.100] [slave_node] [warning] proxy lost: no tracking proxy state for 50 ms\n"
      "[21:37:05.300] [slave_node] [warning] proxy lost: no tracking proxy state for 50 ms\n" +
      slave;
  EXPECT_EQ(CountLoggedBefore(during, "proxy lost:", master, "stats: "), 2);
  // No end line (the master failed): unknown, not zero.
  EXPECT_EQ(CountLoggedBefore(during, "proxy lost:", "[21:37:00.500] started\n", "stats: "), -1);
  // An unstamped line is not counted.
  EXPECT_EQ(CountLoggedBefore("proxy lost: x\n", "proxy lost:", master, "stats: "), 0);
}

}  // namespace
}  // namespace teleop::tools::benchmarks
