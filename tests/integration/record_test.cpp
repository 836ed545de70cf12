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
  return "fixture: {kind: freehand, speed_guidance: false}\n"
         "engine: {coupling: {stiffness: 100.0}}\n"
         "master_plant: {mass: 0.06, damping: 0.5}\n"
         "trajectory:\n"
         "  curve: {type: circle, centre: [0, 0, 0], normal: [0, 0, 1], radius: 0.1, "
         "reference: [1, 0, 0]}\n"
         "  speed: {type: cosine, mean: 0.21, amplitude: 0.2}\n"
         "initial_position: [0.1, 0, 0]\n"
         "operator: {type: tracking, hand_stiffness: 50.0, hand_damping: 2.0, lead_time: 0.05}\n"
         "dds: {domain: " +
         std::to_string(domain) + ", namespace: " + name_space + "}\n";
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
