// The trajectory description across its edges, without DDS traffic (no participant is created):
// YAML -> spec (config_loader) -> IDL message -> spec (dds/convert.cpp) gives back the very spec,
// for every curve kind and every speed kind, and what the wire cannot carry is refused by name.
#include <teleop/config/config.hpp>
#include <teleop/dds/convert.hpp>

#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace teleop {
namespace {

using core::Vec3;

struct Kind {
  const char* yaml;  // The curve or speed mapping, as a user writes it.
  core::TrajectorySpec expected;
};

std::vector<Kind> Curves() {
  std::vector<Kind> k(5);
  k[0].yaml = "{type: line, start: [0.01, -0.02, 0.03], end: [0.12, 0.05, -0.01]}";
  k[0].expected.curve.kind = core::CurveKind::kLine;
  k[0].expected.curve.start = Vec3(0.01, -0.02, 0.03);
  k[0].expected.curve.end = Vec3(0.12, 0.05, -0.01);
  k[1].yaml =
      "{type: circle, centre: [0.01, 0.02, -0.01], normal: [0.2, 0.1, 1], radius: 0.07, "
      "reference: [1, 1, 0]}";
  k[1].expected.curve.kind = core::CurveKind::kCircle;
  k[1].expected.curve.centre = Vec3(0.01, 0.02, -0.01);
  k[1].expected.curve.normal = Vec3(0.2, 0.1, 1.0);
  k[1].expected.curve.radius = 0.07;
  k[1].expected.curve.reference = Vec3(1.0, 1.0, 0.0);
  k[2].yaml =
      "{type: helix, base: [0, 0.01, 0], axis: [0, 0.3, 1], radius: 0.03, pitch: -0.015, "
      "turns: 2.5, reference: [0, 0, 1]}";
  k[2].expected.curve.kind = core::CurveKind::kHelix;
  k[2].expected.curve.base = Vec3(0.0, 0.01, 0.0);
  k[2].expected.curve.axis = Vec3(0.0, 0.3, 1.0);
  k[2].expected.curve.radius = 0.03;
  k[2].expected.curve.pitch = -0.015;
  k[2].expected.curve.turns = 2.5;
  k[2].expected.curve.reference = Vec3(0.0, 0.0, 1.0);
  k[3].yaml = "{type: polyline, points: [[0, 0, 0], [0.1, 0, 0], [0.1, 0.1, 0.02]]}";
  k[3].expected.curve.kind = core::CurveKind::kPolyline;
  k[3].expected.curve.points = {Vec3::Zero(), Vec3(0.1, 0, 0), Vec3(0.1, 0.1, 0.02)};
  k[4].yaml = "{type: polyline, closed: true, points: [[0, 0, 0], [0.1, 0, 0], [0, 0.1, 0]]}";
  k[4].expected.curve.kind = core::CurveKind::kPolyline;
  k[4].expected.curve.closed = true;
  k[4].expected.curve.points = {Vec3::Zero(), Vec3(0.1, 0, 0), Vec3(0, 0.1, 0)};
  return k;
}

std::vector<Kind> Speeds() {
  std::vector<Kind> k(4);
  k[0].yaml = "{type: constant, speed: 0.07}";
  k[0].expected.speed.kind = core::SpeedKind::kConstant;
  k[0].expected.speed.speed = 0.07;
  k[1].yaml = "{type: cosine, mean: 0.2, amplitude: -0.15, cycles: 2, phase: 0.4}";
  k[1].expected.speed.kind = core::SpeedKind::kCosine;
  k[1].expected.speed.mean = 0.2;
  k[1].expected.speed.amplitude = -0.15;
  k[1].expected.speed.cycles = 2.0;
  k[1].expected.speed.phase = 0.4;
  k[2].yaml = "{type: sampled, s: [0, 0.2, 0.55, 1], values: [0.05, 0.2, 0.1, 0]}";
  k[2].expected.speed.kind = core::SpeedKind::kSampled;
  k[2].expected.speed.s = {0.0, 0.2, 0.55, 1.0};
  k[2].expected.speed.values = {0.05, 0.2, 0.1, 0.0};
  k[3].yaml =
      "{type: axis_cosine, origin: [0.01, 0, 0], axis: [2, 1, 0], x_start: -0.02, "
      "x_end: 0.08, mean: 0.1, amplitude: 0.05, cycles: 1.5, phase: -0.3}";
  k[3].expected.speed.kind = core::SpeedKind::kAxisCosine;
  k[3].expected.speed.origin = Vec3(0.01, 0.0, 0.0);
  k[3].expected.speed.axis = Vec3(2.0, 1.0, 0.0);
  k[3].expected.speed.x_start = -0.02;
  k[3].expected.speed.x_end = 0.08;
  k[3].expected.speed.mean = 0.1;
  k[3].expected.speed.amplitude = 0.05;
  k[3].expected.speed.cycles = 1.5;
  k[3].expected.speed.phase = -0.3;
  return k;
}

TEST(TrajectoryConvert, YamlToSpecToIdlToSpecGivesTheSameSpecForEveryKind) {
  int pairs = 0;
  for (const Kind& curve : Curves()) {
    for (const Kind& speed : Speeds()) {
      const std::string yaml = std::string("trajectory:\n  curve: ") + curve.yaml +
                               "\n  speed: " + speed.yaml +
                               "\n  guidance: {correction_gain: 150, window_length: 0.03}\n";
      const core::TrajectorySpec loaded = config::LoadConfigText(yaml).trajectory;
      core::TrajectorySpec expected;
      expected.curve = curve.expected.curve;
      expected.speed = speed.expected.speed;
      expected.guidance.correction_gain = 150.0;
      expected.guidance.window_length = 0.03;
      EXPECT_EQ(loaded, expected) << yaml;  // The YAML edge put every number in its place.

      const teleop_msgs::msg::Trajectory msg = dds::ToMessage(loaded, 42);
      EXPECT_EQ(msg.revision(), 42u);
      EXPECT_EQ(msg.curve_type(), std::string(core::ToString(loaded.curve.kind)));
      EXPECT_EQ(msg.speed_type(), std::string(core::ToString(loaded.speed.kind)));
      core::TrajectorySpec back;  // The receiver's own description: the defaults.
      EXPECT_EQ(dds::FromMessage(msg, back), "") << yaml;
      EXPECT_EQ(back, loaded) << yaml;
      // A receiver that held another trajectory ends with the same one.
      core::TrajectorySpec other;
      other.curve = Curves()[3].expected.curve;
      other.speed = Speeds()[2].expected.speed;
      EXPECT_EQ(dds::FromMessage(msg, other), "");
      EXPECT_EQ(other, loaded) << yaml;
      ++pairs;
    }
  }
  EXPECT_EQ(pairs, 5 * 4);
}

TEST(TrajectoryConvert, WhatTheWireCannotCarryIsRefusedByName) {
  core::TrajectorySpec recording;
  recording.curve.kind = core::CurveKind::kRecording;
  recording.speed.kind = core::SpeedKind::kRecording;
  recording.curve.file = "/tmp/demo.rec";
  try {
    dds::ToMessage(recording, 1);
    FAIL() << "a recording path was put on the wire";
  } catch (const core::ParameterError& error) {
    EXPECT_NE(std::string(error.what())
                  .find("trajectory.curve.type: expected a curve the wire "
                        "carries"),
              std::string::npos)
        << error.what();
  }

  const core::TrajectorySpec before{};
  teleop_msgs::msg::Trajectory msg = dds::ToMessage(before, 1);
  msg.curve_type("recording");  // A path from the network is never read.
  core::TrajectorySpec out = before;
  EXPECT_EQ(dds::FromMessage(msg, out),
            "trajectory.curve_type: expected one of line, circle, helix, polyline, found "
            "'recording'");
  msg.curve_type("spline");
  EXPECT_EQ(dds::FromMessage(msg, out),
            "trajectory.curve_type: expected one of line, circle, helix, polyline, found "
            "'spline'");
  msg = dds::ToMessage(before, 1);
  msg.speed_type("recording");
  EXPECT_EQ(dds::FromMessage(msg, out),
            "trajectory.speed_type: expected one of constant, cosine, sampled, axis_cosine, "
            "found 'recording'");
  msg = dds::ToMessage(before, 1);
  msg.curve_type("polyline");
  msg.points({0.0, 0.0, 0.0, 1.0});
  EXPECT_EQ(dds::FromMessage(msg, out),
            "trajectory.points: expected x y z triples, found 4 numbers");
  EXPECT_EQ(out, before) << "a refused message leaves the description untouched";
}

}  // namespace
}  // namespace teleop
