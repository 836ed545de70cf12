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

}  // namespace
}  // namespace teleop::tools::benchmarks
