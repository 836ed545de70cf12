#include <teleop/config/config.hpp>

#include <gtest/gtest.h>

#include <fstream>
#include <string>

namespace teleop::config {
namespace {

std::string ErrorOf(const std::string& yaml) {
  try {
    LoadConfigText(yaml, "test.yaml");
  } catch (const ConfigError& error) {
    return error.what();
  }
  return "";
}

void ExpectError(const std::string& yaml, const std::string& expected) {
  const std::string message = ErrorOf(yaml);
  EXPECT_NE(message.find(expected), std::string::npos)
      << "yaml: " << yaml << "\nmessage: " << message << "\nexpected to contain: " << expected;
}

TEST(Config, ShippedFilesLoad) {
  const std::string dir = std::string(TELEOP_TEST_SOURCE_DIR) + "/config/";
  const TeleopConfig table = LoadConfigFile(dir + "paper_table1.yaml");
  EXPECT_DOUBLE_EQ(table.master_plant.mass, 0.06);
  EXPECT_DOUBLE_EQ(table.engine.coupling.stiffness, 0.2);
  EXPECT_DOUBLE_EQ(table.engine.coupling.damping, 0.35);
  EXPECT_DOUBLE_EQ(table.engine.admittance.velocity_scale, 1.0);
  EXPECT_DOUBLE_EQ(table.engine.admittance.speed_gain, 5.0);
  EXPECT_DOUBLE_EQ(table.op.step_force.x(), 0.4);
  EXPECT_DOUBLE_EQ(table.trajectory.speed.speed, 0.0);
}

TEST(Config, EmptyFileGivesTheDefaults) {
  const TeleopConfig config = LoadConfigText("{}");
  EXPECT_EQ(config.fixture.kind, core::FixtureKind::kPassive);
  EXPECT_EQ(config.trajectory.curve.type, "circle");
}

TEST(Config, ValuesAreRead) {
  const TeleopConfig c = LoadConfigText(R"(
engine: {coupling: {stiffness: 150, damping: 0.5}, passive: {attenuation: 0.3}}
fixture: {kind: active, speed_guidance: false}
trajectory:
  curve: {type: helix, base: [0, 0, 0], axis: [1, 0, 0], radius: 0.02, pitch: 0.01, turns: 2}
  speed: {type: sampled, s: [0, 1], values: [0.1, 0.2]}
dds: {domain: 7, namespace: bench_a}
initial_position: [0.02, 0, 0]
)");
  EXPECT_DOUBLE_EQ(c.engine.coupling.stiffness, 150);
  EXPECT_DOUBLE_EQ(c.engine.passive.attenuation, 0.3);
  EXPECT_EQ(c.fixture.kind, core::FixtureKind::kActive);
  EXPECT_FALSE(c.fixture.speed_guidance);
  EXPECT_EQ(c.trajectory.curve.type, "helix");
  EXPECT_EQ(c.dds.domain, 7);
  EXPECT_EQ(c.dds.name_space, "bench_a");
  EXPECT_TRUE(c.dds.udp_only) << "UDP only is the default transport (docs/dds.md)";
  EXPECT_FALSE(LoadConfigText("dds: {udp_only: false}\n").dds.udp_only);
  EXPECT_DOUBLE_EQ(c.initial_master_position.x(), 0.02);
}

TEST(Config, HumanOperatorSectionSetsEveryFieldAndIsValidated) {
  const TeleopConfig c = LoadConfigText(
      "human_operator: {visual_delay: 0.15, guidance_yield: 2.5, memory_bins: 50,\n"
      "                 path_memory_error: 0.02, learning_rate: 0.1, relaxed_stiffness: 25}\n");
  EXPECT_DOUBLE_EQ(c.human_operator.visual_delay, 0.15);
  EXPECT_DOUBLE_EQ(c.human_operator.guidance_yield, 2.5);
  EXPECT_EQ(c.human_operator.memory_bins, 50);
  EXPECT_DOUBLE_EQ(c.human_operator.path_memory_error, 0.02);
  EXPECT_DOUBLE_EQ(c.human_operator.learning_rate, 0.1);
  EXPECT_DOUBLE_EQ(c.human_operator.relaxed_stiffness, 25.0);
  // Untouched fields keep the documented defaults (docs/operator.md).
  EXPECT_DOUBLE_EQ(c.human_operator.haptic_delay, HumanOperatorParams{}.haptic_delay);
  ExpectError("human_operator: {learning_rate: 1.5}",
              "human_operator.learning_rate: expected a fraction in [0, 1], found 1.5");
  ExpectError("human_operator: {bandwidth: 0}",
              "human_operator.bandwidth: expected a finite value > 0 Hz, found 0");
  ExpectError("human_operator: {relaxed_stiffness: -5}",
              "human_operator.relaxed_stiffness: expected a finite value >= 0 N/m, found -5");
  ExpectError("human_operator: {reaction_time: 0.2}", "human_operator.reaction_time: unknown key");
}

TEST(Config, UnknownKeysAreErrors) {
  ExpectError("engine: {coupling: {stifness: 1}}",
              "engine.coupling.stifness: unknown key; expected one of: damping, stiffness");
  ExpectError("colour: red", "colour: unknown key");
}

TEST(Config, WrongTypesNameKeyExpectedAndFound) {
  ExpectError("engine: {coupling: {stiffness: soft}}",
              "engine.coupling.stiffness: expected a number, found 'soft'");
  ExpectError("fixture: {speed_guidance: maybe}",
              "fixture.speed_guidance: expected true or false, found 'maybe'");
  ExpectError("initial_position: [1, 2]",
              "initial_position: expected a list of 3 numbers [x, y, z], found a list of 2");
  ExpectError("dds: {domain: 1.5}", "dds.domain: expected an integer, found '1.5'");
  ExpectError("engine: 3", "engine: expected a mapping, found '3'");
  ExpectError("trajectory: {curve: {type: polyline, points: [[0, 0, 0], [1, 0]]}}",
              "trajectory.curve.points[1]: expected a list of 3 numbers");
}

TEST(Config, OutOfRangeValuesNameKeyExpectedAndFound) {
  ExpectError("engine: {coupling: {stiffness: -1}}",
              "engine.coupling.stiffness: expected a finite K_r > 0 in N/m, found -1");
  ExpectError("engine: {coupling: {damping: -0.1}}", "engine.coupling.damping");
  ExpectError("engine: {admittance: {velocity_scale: 0}}", "engine.admittance.velocity_scale");
  ExpectError("engine: {admittance: {speed_gain: -5}}", "engine.admittance.speed_gain");
  ExpectError("engine: {admittance: {min_speed_factor: 2}}", "engine.admittance.min_speed_factor");
  ExpectError("engine: {admittance: {max_speed_factor: 0.5}}",
              "engine.admittance.max_speed_factor");
  ExpectError("engine: {admittance: {speed_filter_cutoff: -1}}",
              "engine.admittance.speed_filter_cutoff");
  ExpectError("engine: {active: {velocity_gain: -1}}", "engine.active.velocity_gain");
  ExpectError("engine: {active: {direction_force: -1}}", "engine.active.direction_force");
  ExpectError("engine: {passive: {preferred_gain: 0}}", "engine.passive.preferred_gain");
  ExpectError("engine: {passive: {attenuation: 0}}",
              "engine.passive.attenuation: expected k_tau in (0, 1], found 0");
  ExpectError("engine: {switch_ramp_time: -1}", "engine.switch_ramp_time");
  ExpectError("engine: {max_step: 0}", "engine.max_step: expected a time in (0, 1] s, found 0");
  ExpectError("master_plant: {mass: 0}", "master_plant.mass: expected a finite mass > 0 kg, found 0");
  ExpectError("master_plant: {damping: -1}", "master_plant.damping");
  ExpectError("fixture: {kind: magnet}",
              "fixture.kind: expected one of freehand, direct_active, active, passive, found "
              "'magnet'");
  ExpectError("trajectory: {guidance: {correction_gain: -3}}",
              "trajectory.guidance.correction_gain: expected a finite k_e >= 0 in 1/m, found -3");
  ExpectError("dds: {domain: 300}", "dds.domain: expected an integer in [0, 232], found 300");
  ExpectError("dds: {namespace: 'a b'}", "dds.namespace: expected letters, digits");
  ExpectError("master: {rate_hz: 0}", "master.rate_hz: expected a finite value > 0 Hz, found 0");
  ExpectError("master: {watchdog_ms: -5}", "master.watchdog_ms");
  ExpectError("master: {fade_ms: -1}", "master.fade_ms");
  ExpectError("master: {force_limit: 0}", "master.force_limit");
  ExpectError("master: {stale_ms: 0}", "master.stale_ms");
  ExpectError("master: {device: phantom}",
              "master.device: expected one of simulated, replay, plugin, found 'phantom'");
  ExpectError("master: {device: plugin}", "master.device_plugin: expected the path");
  ExpectError("master: {device: replay}", "master.replay_file: expected a recording");
  ExpectError("master: {adoption_ms: -1}", "master.adoption_ms: expected a time in [0, 10000]");
  ExpectError("master: {resume_ramp_ms: 1e9}", "master.resume_ramp_ms");
  ExpectError("proxy: {master_timeout_ms: 0}", "proxy.master_timeout_ms");
  ExpectError("slave: {rate_hz: -1}", "slave.rate_hz");
  ExpectError("slave: {proxy_timeout_ms: 0}", "slave.proxy_timeout_ms");
  ExpectError("proxy: {slave_timeout_ms: -1}", "proxy.slave_timeout_ms");
  ExpectError("operator: {type: robot}", "operator.type: expected one of step, zero, tracking");
  ExpectError("operator: {step_force: [.nan, 0, 0]}", "operator.step_force");
  ExpectError("operator: {hand_stiffness: -1}", "operator.hand_stiffness");
  ExpectError("operator: {hand_damping: -1}", "operator.hand_damping");
  ExpectError("operator: {lead_time: -1}", "operator.lead_time");
  ExpectError("operator: {release_at: .inf}", "operator.release_at");
  ExpectError("operator: {step_at: -1}", "operator.step_at: expected a finite time >= 0 s, found -1");
  ExpectError("sim: {duration: 0}", "sim.duration");
  ExpectError("sim: {rate_hz: 0}", "sim.rate_hz");
  ExpectError("initial_position: [.nan, 0, 0]", "initial_position: expected finite numbers");
}

TEST(Config, GeometryErrorsComeFromTheCore) {
  ExpectError("trajectory: {curve: {type: circle, radius: 0}}",
              "trajectory.curve.radius: expected > 0, found 0");
  ExpectError("trajectory: {curve: {type: spline}}",
              "trajectory.curve.type: expected one of line, circle, helix, polyline, recording, found "
              "'spline'");
  ExpectError("trajectory: {speed: {type: cosine, mean: 0.1, amplitude: 0.2}}",
              "trajectory.speed.mean");
  ExpectError("trajectory: {speed: {type: warp}}", "trajectory.speed.type");
}

TEST(Config, EveryProblemIsReportedAtOnce) {
  const std::string message =
      ErrorOf("master_plant: {mass: -1}\nmaster: {rate_hz: 0}\nsim: {duration: -2}");
  EXPECT_NE(message.find("(3 problems)"), std::string::npos) << message;
}

TEST(Config, MissingFileAndBadYaml) {
  try {
    LoadConfigFile("/nonexistent/teleop.yaml");
    FAIL();
  } catch (const ConfigError& error) {
    EXPECT_NE(std::string(error.what()).find("/nonexistent/teleop.yaml: cannot open"),
              std::string::npos);
  }
  ExpectError("engine: {coupling: [", "test.yaml: not valid YAML");
}

}  // namespace
}  // namespace teleop::config

namespace teleop::config {
namespace {

TEST(Config, SlavesAreReadWithDefaultsPerEntry) {
  const TeleopConfig c = LoadConfigText(R"(
slaves:
  - {id: 1, scaling: {scale: 0.2}, wall: {enabled: true, point: [0.01, 0, 0], normal: [-1, 0, 0]}}
  - {id: 7, scaling: {scale: [1, 2, 3]}, coupling: {force_scale: 2.5}, initial_position: [0.1, 0, 0]}
)");
  ASSERT_EQ(c.slaves.size(), 2u);
  EXPECT_EQ(c.slaves[0].id, 1);
  EXPECT_EQ(c.slaves[0].channel.scaling.scale, core::Vec3::Constant(0.2));
  EXPECT_TRUE(c.slaves[0].wall.enabled);
  EXPECT_EQ(c.slaves[1].id, 7);
  EXPECT_EQ(c.slaves[1].channel.scaling.scale, core::Vec3(1, 2, 3));
  EXPECT_DOUBLE_EQ(c.slaves[1].channel.coupling.force_scale, 2.5);
  EXPECT_DOUBLE_EQ(c.slaves[1].channel.coupling.stiffness, core::SlaveCouplingParams{}.stiffness);
  EXPECT_DOUBLE_EQ(c.slaves[1].initial_position.x(), 0.1);
  EXPECT_EQ(LoadConfigText("{}").slaves.size(), 1u);  // One 1:1 slave by default.
}

TEST(Config, BadSlavesNameTheEntryTheKeyAndTheValue) {
  ExpectError("slaves: {id: 1}", "slaves: expected a list of slave entries, found a mapping");
  ExpectError("slaves: [{id: 1}, {id: 1}]",
              "slaves[1].id: expected an id no other slave has, found 1 again");
  ExpectError("slaves: [{id: 0}]", "slaves[0].id: expected an integer >= 1, found 0");
  ExpectError("slaves: [{coupling: {stiffness: -5}}]",
              "slaves[0].coupling.stiffness: expected a finite K_2 > 0 in N/m, found -5");
  ExpectError("slaves: [{scaling: {scale: 0}}]", "slaves[0].scaling.scale: expected finite factors");
  ExpectError("slaves: [{tremor: {lowpass_order: 3}}]",
              "slaves[0].tremor.lowpass_order: expected 2 or 4, found 3");
  ExpectError("slaves: [{limits: {box_min: [0, 0, 0], box_max: [0, 1, 1]}}]",
              "slaves[0].limits.box_max: expected finite coordinates above box_min");
  ExpectError("slaves: [{wall: {normal: [0, 0, 2]}}]",
              "slaves[0].wall.normal: expected a unit vector, found [0, 0, 2]");
  ExpectError("slaves: [{plant: {mass: 0}}]", "slaves[0].plant.mass: expected a mass > 0 kg");
  ExpectError("slaves: [{colour: red}]", "slaves[0].colour: unknown key");
  {
    std::string many = "slaves: [";
    for (int i = 1; i <= kMaxSlaves + 1; ++i) many += (i > 1 ? ", {id: " : "{id: ") + std::to_string(i) + "}";
    ExpectError(many + "]", "slaves: expected at most 16 entries (the proxy's fixed slave table), found 17");
  }
}

std::string WriteFile(const std::string& name, const std::string& text) {
  const std::string path = ::testing::TempDir() + "/" + name;
  std::ofstream(path) << text;
  return path;
}

TEST(Config, RecordingCurvesBecomeAPolylineAndSampledSpeed) {
  std::string text =
      "# teleop-recording 1\n# rate_hz: 100\n# units: time=s position=m\n# source: test\nt,x,y,z\n";
  for (int i = 0; i <= 100; ++i) {
    text += std::to_string(0.01 * i) + "," + std::to_string(0.001 * i) + ",0,0\n";
  }
  WriteFile("line.rec", text);
  const std::string config_path = WriteFile(
      "recorded.yaml", "trajectory: {curve: {type: recording, file: line.rec}}\n");
  const TeleopConfig c = LoadConfigFile(config_path);  // The path is relative to the file.
  EXPECT_EQ(c.trajectory.curve.type, "polyline");
  EXPECT_GT(c.trajectory.curve.points.size(), 10u);
  EXPECT_EQ(c.trajectory.speed.type, "sampled");
  // 0.1 m/s demonstrated (the smoothing pulls the ends in: compare in the middle).
  const auto& v = c.trajectory.speed.values;
  EXPECT_NEAR(v[v.size() / 2], 0.1, 0.01);
  EXPECT_NE(BuildGuidanceField(c.trajectory), nullptr);
}

TEST(Config, BadRecordingsAreRefusedThroughTheConfiguration) {
  WriteFile("bad.rec", "t,x,y,z\n0,0,0,0\n");
  const std::string config_path =
      WriteFile("bad.yaml", "trajectory: {curve: {type: recording, file: bad.rec}}\n");
  try {
    LoadConfigFile(config_path);
    FAIL();
  } catch (const ConfigError& error) {
    EXPECT_NE(std::string(error.what()).find("trajectory.curve.file: "), std::string::npos)
        << error.what();
    EXPECT_NE(std::string(error.what()).find("# teleop-recording 1"), std::string::npos)
        << error.what();
  }
  ExpectError("trajectory: {curve: {type: recording}}",
              "trajectory.curve.file: expected the path of a recording");
  ExpectError("trajectory: {curve: {type: recording, file: x.rec}, speed: {type: constant}}",
              "trajectory.speed.type: expected 'recording'");
}

}  // namespace
}  // namespace teleop::config
