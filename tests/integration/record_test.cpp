// `teleop record` against real nodes over DDS: an expert (the simulated tracking operator, no
// guidance) demonstrates, the file is read back and becomes guidance (section VI.C).
#include "process.hpp"

#include <teleop/config/config.hpp>
#include <teleop/recording/recording.hpp>
#include <teleop/recording/trajectory.hpp>

#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

namespace teleop::testing {
namespace {

std::string Config(int domain, const std::string& name_space) {
  return CircleSceneYaml(domain, name_space, "{kind: freehand, speed_guidance: false}");
}

TEST(Record, RecordsTheMastersMotionAt100HzAndItBecomesGuidance) {
  const int domain = 30 + static_cast<int>(getpid() % 180);
  const std::string ns = "rec" + std::to_string(getpid());
  const std::string config = WriteTempFile("record.yaml", Config(domain, ns));
  const std::string tag = "/tmp/teleop_it_" + std::to_string(getpid());
  Process proxy(BinDir() + "/proxy_node", {"--config", config}, tag + "_rec_proxy.log");
  Process master(BinDir() + "/master_node", {"--config", config}, tag + "_rec_master.log");
  const std::string file = tag + "_demo.rec";
  Process record(BinDir() + "/teleop",
                 {"record", file, "--rate", "100", "--duration", "1.5", "-c", config, "--source",
                  "integration test"},
                 tag + "_rec_record.log");
  ASSERT_TRUE(record.Wait(20.0)) << record.Log();
  EXPECT_EQ(record.ExitCode(), 0) << record.Log();
  master.Signal(SIGTERM);
  proxy.Signal(SIGTERM);
  ASSERT_TRUE(master.Wait(5.0));
  ASSERT_TRUE(proxy.Wait(5.0));

  const recording::Recording rec = recording::ReadRecording(file);
  EXPECT_DOUBLE_EQ(rec.metadata.rate_hz, 100.0);
  EXPECT_NE(rec.metadata.source.find("integration test"), std::string::npos);
  const auto& samples = rec.samples;
  ASSERT_GT(samples.size(), 130u);
  ASSERT_LT(samples.size(), 160u);
  std::vector<double> spacing;
  for (std::size_t i = 1; i < samples.size(); ++i) {
    spacing.push_back(samples[i].time - samples[i - 1].time);
  }
  std::nth_element(spacing.begin(), spacing.begin() + spacing.size() / 2, spacing.end());
  EXPECT_NEAR(spacing[spacing.size() / 2], 0.01, 0.0015);
  // The expert traced the circle of radius 0.1 m in the z = 0 plane.
  for (const auto& s : samples) {
    EXPECT_NEAR(std::hypot(s.position.x(), s.position.y()), 0.1, 0.01);
    EXPECT_NEAR(s.position.z(), 0.0, 1e-9);
  }
  // ... and it guides: a configuration pointing at the file describes it, and the builder turns
  // it into a polyline.
  const std::string guided =
      WriteTempFile("guided.yaml", "trajectory: {curve: {type: recording, file: " + file + "}}\n");
  const config::TeleopConfig cfg = config::LoadConfigFile(guided);
  EXPECT_EQ(cfg.trajectory.curve.kind, core::CurveKind::kRecording);
  std::vector<core::DemonstrationPause> pauses;
  const core::TrajectorySpec resolved = recording::ResolveRecording(cfg.trajectory, &pauses);
  EXPECT_EQ(resolved.curve.kind, core::CurveKind::kPolyline);
  EXPECT_GT(resolved.curve.points.size(), 50u);
  EXPECT_TRUE(pauses.empty());
  EXPECT_NE(recording::BuildGuidanceField(cfg.trajectory), nullptr);
}

TEST(Record, WithoutAMasterNothingIsWrittenAndTheExitIsNonZero) {
  const std::string tag = "/tmp/teleop_it_" + std::to_string(getpid());
  const std::string file = tag + "_none.rec";
  Process record(BinDir() + "/teleop",
                 {"record", file, "--wait", "0.5", "-d", "231", "-n", "nobody_here"},
                 tag + "_rec_none.log");
  ASSERT_TRUE(record.Wait(10.0));
  EXPECT_EQ(record.ExitCode(), 1);
  EXPECT_NE(record.Log().find("no master state within 0.5 s"), std::string::npos) << record.Log();
  EXPECT_NE(access(file.c_str(), F_OK), 0);
  EXPECT_NE(access((file + ".partial").c_str(), F_OK), 0);
}

}  // namespace
}  // namespace teleop::testing
