// The recording edge of the trajectory description (recording/trajectory.hpp): loading a
// configuration keeps a recording a description (never reads the file); the one builder reads
// it and gives the very field the configuration built from it before (read, convert, polyline +
// sampled speed), and a bad recording is refused with the same messages as before.
#include <teleop/config/config.hpp>
#include <teleop/recording/recording.hpp>
#include <teleop/recording/trajectory.hpp>

#include <gtest/gtest.h>

#include <unistd.h>
#include <cmath>
#include <fstream>
#include <random>
#include <string>
#include <variant>
#include <vector>

namespace teleop::recording {
namespace {

using core::Vec3;

std::string WriteFile(const std::string& name, const std::string& text) {
  const std::string path =
      "/tmp/teleop_trajectory_recording_test_" + std::to_string(::getpid()) + "_" + name;
  std::ofstream(path) << text;
  return path;
}

// A demonstration along a wavy arc with a 1 s pause in the middle and a little noise (fixed
// seed), written as a recording.
Recording Demonstration() {
  Recording r;
  r.metadata.rate_hz = 100.0;
  r.metadata.source = "test";
  std::mt19937 rng(11);
  std::normal_distribution<double> noise(0.0, 5e-5);
  double t = 0.0, phase = 0.0;
  for (int i = 0; i < 600; ++i) {
    t = 0.01 * i;
    const bool paused = t > 2.5 && t < 3.5;
    if (!paused) phase += 0.01 * 1.2;  // rad/s along the arc.
    const Vec3 p(0.08 * std::cos(phase) + noise(rng), 0.08 * std::sin(phase) + noise(rng),
                 0.01 * std::sin(3.0 * phase));
    r.samples.push_back({t, p});
  }
  return r;
}

std::string WriteDemonstration(const std::string& name) {
  const std::string path =
      "/tmp/teleop_trajectory_recording_test_" + std::to_string(::getpid()) + "_" + name;
  WriteRecording(path, Demonstration());
  return path;
}

TEST(TrajectoryRecording, LoadingKeepsTheDescriptionAndReadsNoFile) {
  // The file does not exist: loading still succeeds, the path is taken from the file's folder.
  const std::string missing = "teleop_trajectory_missing_" + std::to_string(::getpid()) + ".rec";
  const std::string yaml =
      WriteFile("missing.yaml", "trajectory: {curve: {type: recording, file: " + missing +
                                    "}, demonstration: {min_spacing: 0.001}}\n");
  const config::TeleopConfig c = config::LoadConfigFile(yaml);
  EXPECT_EQ(c.trajectory.curve.kind, core::CurveKind::kRecording);
  EXPECT_EQ(c.trajectory.speed.kind, core::SpeedKind::kRecording);
  EXPECT_EQ(c.trajectory.curve.file, "/tmp/" + missing);
  EXPECT_DOUBLE_EQ(c.trajectory.demonstration.min_spacing, 0.001);
  EXPECT_TRUE(c.trajectory.curve.points.empty());
  // The builder reads it, and names the key and the file.
  try {
    recording::BuildGuidanceField(c.trajectory);
    FAIL() << "built a field from a missing file";
  } catch (const core::ParameterError& error) {
    EXPECT_NE(std::string(error.what())
                  .find("trajectory.curve.file: " + c.trajectory.curve.file + ": cannot open"),
              std::string::npos)
        << error.what();
  }
}

TEST(TrajectoryRecording, BuildsTheFieldTheOldPathBuilt) {
  const std::string file = WriteDemonstration("demo.rec");
  const std::string yaml =
      WriteFile("demo.yaml", "trajectory:\n  curve: {type: recording, file: " + file +
                                 "}\n  guidance: {correction_gain: 120, window_length: 0.02}\n"
                                 "  demonstration: {smoothing_cutoff: 3}\n");
  const config::TeleopConfig c = config::LoadConfigFile(yaml);
  std::vector<core::DemonstrationPause> pauses;
  const auto built = recording::BuildGuidanceField(c.trajectory, &pauses);
  ASSERT_NE(built, nullptr);

  // The old path (config_loader before the description): read, convert, a polyline and a
  // sampled speed, the field of the configuration's guidance gains.
  const core::Demonstration demo =
      core::BuildDemonstration(ReadRecording(file).samples, c.trajectory.demonstration);
  const core::GuidanceField old(core::Polyline(demo.path.samples(), false), demo.speed,
                                c.trajectory.guidance);
  ASSERT_EQ(pauses.size(), demo.pauses.size());
  ASSERT_FALSE(pauses.empty()) << "the demonstration pauses at 2.5 s";
  EXPECT_EQ(pauses[0].s_begin, demo.pauses[0].s_begin);
  EXPECT_EQ(pauses[0].time_end, demo.pauses[0].time_end);
  EXPECT_EQ(built->params().correction_gain, 120.0);
  EXPECT_EQ(built->params().window_length, 0.02);

  std::mt19937 rng(5);
  std::uniform_real_distribution<double> coordinate(-0.1, 0.1);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int i = 0; i < 500; ++i) {
    const Vec3 x(coordinate(rng), coordinate(rng), 0.2 * coordinate(rng));
    const core::GuidanceSample a = built->Evaluate(x);
    const core::GuidanceSample b = old.Evaluate(x);
    EXPECT_EQ(a.s, b.s);
    EXPECT_EQ(a.closest, b.closest);
    EXPECT_EQ(a.direction, b.direction);
    EXPECT_EQ(a.speed, b.speed);
    const double hint = unit(rng);
    EXPECT_EQ(built->EvaluateNear(x, hint).closest, old.EvaluateNear(x, hint).closest);
    // The closest point is the polyline's brute-force one.
    const auto& polyline = std::get<core::Polyline>(built->curve().variant());
    EXPECT_NEAR(a.distance, polyline.ClosestBruteForce(x).distance, 1e-12);
  }

  // ResolveRecording gives the description the wire carries: a polyline and sampled speeds.
  const core::TrajectorySpec resolved = ResolveRecording(c.trajectory);
  EXPECT_EQ(resolved.curve.kind, core::CurveKind::kPolyline);
  EXPECT_EQ(resolved.curve.points, demo.path.samples());
  EXPECT_EQ(resolved.speed.kind, core::SpeedKind::kSampled);
  EXPECT_EQ(resolved.speed.s, demo.speed.s);
  EXPECT_EQ(resolved.speed.values, demo.speed.speed);
  EXPECT_EQ(ResolveRecording(resolved), resolved) << "other kinds pass unchanged";
}

TEST(TrajectoryRecording, BadRecordingsAreRefusedNamingTheKeyAndTheFile) {
  const std::string bad = WriteFile("bad.rec", "t,x,y,z\n0,0,0,0\n");
  const std::string yaml =
      WriteFile("bad.yaml", "trajectory: {curve: {type: recording, file: " + bad + "}}\n");
  const config::TeleopConfig c = config::LoadConfigFile(yaml);  // Not read at load.
  try {
    recording::BuildGuidanceField(c.trajectory);
    FAIL();
  } catch (const core::ParameterError& error) {
    EXPECT_NE(std::string(error.what()).find("trajectory.curve.file: "), std::string::npos)
        << error.what();
    EXPECT_NE(std::string(error.what()).find("# teleop-recording 1"), std::string::npos)
        << error.what();
  }
  // A motion shorter than min_spacing: the conversion's message, with the key and the file.
  Recording still;
  still.samples = {{0.0, Vec3::Zero()}, {0.1, Vec3(1e-6, 0, 0)}, {0.2, Vec3(2e-6, 0, 0)}};
  const std::string short_file =
      "/tmp/teleop_trajectory_recording_test_" + std::to_string(::getpid()) + "_still.rec";
  WriteRecording(short_file, still);
  core::TrajectorySpec spec;
  spec.curve.kind = core::CurveKind::kRecording;
  spec.speed.kind = core::SpeedKind::kRecording;
  spec.curve.file = short_file;
  try {
    ResolveRecording(spec);
    FAIL();
  } catch (const core::ParameterError& error) {
    EXPECT_NE(std::string(error.what())
                  .find("trajectory.curve.file: " + short_file +
                        ": samples: expected a motion longer than min_spacing"),
              std::string::npos)
        << error.what();
  }
  // A description that is wrong before any file is read: the description's message.
  spec.curve.file.clear();
  try {
    ResolveRecording(spec);
    FAIL();
  } catch (const core::ParameterError& error) {
    EXPECT_NE(std::string(error.what())
                  .find("trajectory.curve.file: expected the path of a "
                        "recording"),
              std::string::npos)
        << error.what();
  }
}

}  // namespace
}  // namespace teleop::recording
