#include "config_errors.hpp"

#include <teleop/config/config.hpp>
#include <teleop/config/schema.hpp>
#include <teleop/dds/settings.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

namespace teleop::config {
namespace {

TEST(Config, ShippedFilesLoad) {
  const std::string dir = std::string(TELEOP_TEST_SOURCE_DIR) + "/config/";
  const TeleopConfig table = LoadConfigFile(dir + "paper_table1.yaml");
  EXPECT_DOUBLE_EQ(table.master_plant.mass, 0.06);
  EXPECT_DOUBLE_EQ(table.engine.coupling.stiffness, 0.2);
  EXPECT_DOUBLE_EQ(table.engine.coupling.damping, 0.35);
  EXPECT_DOUBLE_EQ(table.engine.admittance.velocity_scale, 1.0);
  EXPECT_DOUBLE_EQ(table.engine.admittance.k_p, 5.0);
  EXPECT_DOUBLE_EQ(table.op.step_force.x(), 0.4);
  EXPECT_DOUBLE_EQ(table.trajectory.speed.speed, 0.0);
  int loaded = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    if (entry.path().extension() != ".yaml") continue;
    EXPECT_NO_THROW(LoadConfigFile(entry.path().string())) << entry.path();
    ++loaded;
  }
  EXPECT_GE(loaded, 4);
}

TEST(Config, AnEmptyMappingGivesTheDefaults) {
  const TeleopConfig config = LoadConfigText("{}");
  EXPECT_EQ(config.fixture.kind, core::FixtureKind::kPassive);
  EXPECT_EQ(config.trajectory.curve.kind, core::CurveKind::kCircle);
}

TEST(Config, PassivityIsOnByDefaultAndItsKeysAreReadAndChecked) {
  const TeleopConfig defaults = LoadConfigText("{}");
  EXPECT_TRUE(defaults.passivity.controller.enabled);
  EXPECT_GE(defaults.master.stale_ms, 400.0);  // Does not open the loop at 200 ms one-way.
  const TeleopConfig c = LoadConfigText(
      "passivity: {enabled: false, max_damping: 7.5, alarm: {window: 0.25, max_duty: 0.3}}");
  EXPECT_FALSE(c.passivity.controller.enabled);
  EXPECT_EQ(c.passivity.controller.max_damping, 7.5);
  EXPECT_EQ(c.passivity.alarm.window, 0.25);
  EXPECT_EQ(c.passivity.alarm.max_duty, 0.3);
  ExpectError("passivity: {max_damping: -1}", "passivity.max_damping");
  ExpectError("passivity: {alarm: {max_duty: 2}}", "passivity.alarm.max_duty");
  ExpectError("passivity: {dampin: 1}", "dampin");
}

TEST(Config, TheSimulatedDevicesDamperIsHalfCreditedUnlessGiven) {
  // Half of the simulated plant's damping by default; what the file says otherwise; nothing for
  // a device whose damping the configuration does not know; never more than the plant has.
  const TeleopConfig defaults = LoadConfigText("master_plant: {damping: 0.8}");
  EXPECT_DOUBLE_EQ(defaults.passivity.controller.device_damping, 0.4);
  const TeleopConfig given =
      LoadConfigText("master_plant: {damping: 0.8}\npassivity: {device_damping: 0.7}");
  EXPECT_DOUBLE_EQ(given.passivity.controller.device_damping, 0.7);
  const TeleopConfig none = LoadConfigText("passivity: {device_damping: 0}");
  EXPECT_EQ(none.passivity.controller.device_damping, 0.0);
  const TeleopConfig replay = LoadConfigText("master: {device: replay, replay_file: x.csv}");
  EXPECT_EQ(replay.passivity.controller.device_damping, 0.0);
  ExpectError("master_plant: {damping: 0.5}\npassivity: {device_damping: 0.6}",
              "passivity.device_damping: expected at most master_plant.damping (0.5 N s/m)");
  ExpectError("passivity: {device_damping: -1}", "passivity.device_damping");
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
  EXPECT_EQ(c.trajectory.curve.kind, core::CurveKind::kHelix);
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
  ExpectError("engine: {admittance: {k_p: -5}}",
              "engine.admittance.k_p: expected a finite k_p >= 0");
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
  ExpectError("master_plant: {mass: 0}",
              "master_plant.mass: expected a finite mass > 0 kg, found 0");
  ExpectError("master_plant: {damping: -1}", "master_plant.damping");
  ExpectError("fixture: {kind: magnet}",
              "fixture.kind: expected one of freehand, direct_active, active, passive, found "
              "'magnet'");
  ExpectError("trajectory: {guidance: {correction_gain: -3}}",
              "trajectory.guidance.correction_gain: expected a finite k_e >= 0 in 1/m, found -3");
  ExpectError("dds: {domain: 300}", "dds.domain: expected an integer in [0, 232], found 300");
  ExpectError("dds: {namespace: 'a b'}", "dds.namespace: expected ROS-style tokens");
  ExpectError("master: {rate_hz: 0}", "master.rate_hz: expected a value in [1, 10000] Hz, found 0");
  ExpectError("master: {watchdog_ms: -5}", "master.watchdog_ms");
  ExpectError("master: {fade_ms: -1}", "master.fade_ms");
  ExpectError("master: {force_limit: 0}", "master.force_limit");
  ExpectError("master: {stale_ms: 0}", "master.stale_ms");
  ExpectError("master: {device: phantom}",
              "master.device: expected one of simulated, replay, plugin, found 'phantom'");
  ExpectError("master: {device: plugin}", "master.device_plugin: expected the path");
  ExpectError("master: {device: replay}", "master.replay_file: expected a recording");
  ExpectError("master: {adoption_ms: -1}",
              "master.adoption_ms: expected a value in [0, 60000] ms, found -1");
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
  ExpectError("operator: {step_at: -1}",
              "operator.step_at: expected a value in [0, 86400] s, found -1");
  ExpectError("sim: {duration: 0}", "sim.duration");
  ExpectError("sim: {rate_hz: 0}", "sim.rate_hz");
  ExpectError("initial_position: [.nan, 0, 0]", "initial_position: expected finite numbers");
}

TEST(Config, GeometryErrorsComeFromTheCore) {
  ExpectError("trajectory: {curve: {type: circle, radius: 0}}",
              "trajectory.curve.radius: expected > 0, found 0");
  ExpectError(
      "trajectory: {curve: {type: spline}}",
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
  ExpectError("slaves: [{scaling: {scale: 0}}]",
              "slaves[0].scaling.scale: expected finite factors");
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
    for (int i = 1; i <= kMaxSlaves + 1; ++i)
      many += (i > 1 ? ", {id: " : "{id: ") + std::to_string(i) + "}";
    ExpectError(many + "]",
                "slaves: expected at most 16 entries (the proxy's fixed slave table), found 17");
  }
}

std::string WriteFile(const std::string& name, const std::string& text) {
  const std::string path = ::testing::TempDir() + "/" + name;
  std::ofstream(path) << text;
  return path;
}

// Loading keeps a recording a description (its path, relative to the file, and its options):
// recording::BuildGuidanceField reads and converts it (tests/sim/trajectory_recording_test.cpp
// shows it gives the field loading gave before, and refuses bad files with the same messages).
TEST(Config, RecordingCurvesStayADescriptionAtLoad) {
  std::string text =
      "# teleop-recording 1\n# rate_hz: 100\n# units: time=s position=m\n# source: test\nt,x,y,z\n";
  for (int i = 0; i <= 100; ++i) {
    text += std::to_string(0.01 * i) + "," + std::to_string(0.001 * i) + ",0,0\n";
  }
  WriteFile("line.rec", text);
  const std::string config_path =
      WriteFile("recorded.yaml", "trajectory: {curve: {type: recording, file: line.rec}}\n");
  const TeleopConfig c = LoadConfigFile(config_path);  // The path is relative to the file.
  EXPECT_EQ(c.trajectory.curve.kind, core::CurveKind::kRecording);
  EXPECT_EQ(c.trajectory.speed.kind, core::SpeedKind::kRecording);
  EXPECT_EQ(c.trajectory.curve.file, ::testing::TempDir() + "/line.rec");
  EXPECT_TRUE(c.trajectory.curve.points.empty()) << "the recording was read at load";
  EXPECT_TRUE(c.trajectory.speed.values.empty()) << "the recording was read at load";
  // A bad file, or none, is not read at load either (the builder refuses it).
  WriteFile("bad.rec", "t,x,y,z\n0,0,0,0\n");
  EXPECT_NO_THROW(LoadConfigFile(
      WriteFile("bad.yaml", "trajectory: {curve: {type: recording, file: bad.rec}}\n")));
  EXPECT_NO_THROW(LoadConfigFile(
      WriteFile("none.yaml", "trajectory: {curve: {type: recording, file: none.rec}}\n")));
}

TEST(Config, BadRecordingDescriptionsAreRefusedAtLoad) {
  ExpectError("trajectory: {curve: {type: recording}}",
              "trajectory.curve.file: expected the path of a recording");
  ExpectError("trajectory: {curve: {type: recording, file: x.rec}, speed: {type: constant}}",
              "trajectory.speed.type: expected 'recording'");
}

}  // namespace
}  // namespace teleop::config

// ---- every rule a node applies at start is checked at load (issue 10, item 2) ------------------

namespace teleop::config {
namespace {

TEST(ConfigRules, NamespaceIsCheckedWithTheParticipantsRule) {
  // proxy_node used to refuse this at start (exit 2) after LoadConfig had accepted it.
  const std::string message = ErrorOf("dds: {namespace: \"a//b\"}");
  EXPECT_NE(message.find("dds.namespace: expected ROS-style tokens"), std::string::npos) << message;
  EXPECT_NE(message.find("empty token"), std::string::npos) << message;
  ExpectError("dds: {namespace: 7up}", "dds.namespace");
  // The one function: what the participant applies is what the loader reports.
  dds::DdsConfig d;
  d.name_space = "a//b";
  ASSERT_EQ(dds::Validate(d).problems().size(), 1u);
  EXPECT_NE(message.find("dds." + dds::Validate(d).problems()[0]), std::string::npos) << message;
  EXPECT_EQ(LoadConfigText("dds: {namespace: lab_a/bench_2}").dds.name_space, "lab_a/bench_2");
}

TEST(ConfigRules, SlaveTremorFilterIsCheckedAtSlaveRate) {
  // slave_node used to die at start naming tremor.sample_rate, which is no key.
  const std::string message = ErrorOf("slave: {rate_hz: 20}");
  EXPECT_NE(message.find("slaves[0].tremor.notch_frequency: expected 0 (no notch) or a frequency "
                         "below 9 Hz (0.45 of slave.rate_hz = 20 Hz), found 10"),
            std::string::npos)
      << message;
  EXPECT_EQ(message.find("sample_rate"), std::string::npos) << message;
  ExpectError("slave: {rate_hz: 20}\nslaves: [{tremor: {notch_frequency: 0, lowpass_cutoff: 12}}]",
              "slaves[0].tremor.lowpass_cutoff: expected a frequency in (0, 9) Hz (below 0.45 of "
              "slave.rate_hz = 20 Hz), found 12");
  // Without a notch and with a cut-off below 9 Hz, 20 Hz is a valid slave rate.
  const TeleopConfig c = LoadConfigText(
      "slave: {rate_hz: 20}\nslaves: [{tremor: {notch_frequency: 0}}]\n"
      "proxy: {slave_timeout_ms: 100}");
  const core::SlaveChannelParams params = SlaveChannelParamsFor(c.slaves[0], c.slave);
  EXPECT_DOUBLE_EQ(params.tremor.sample_rate, 20.0);
  EXPECT_TRUE(params.Validate().empty());
}

TEST(ConfigRules, WatchdogIsLongerThanOneMasterPeriod) {
  ExpectError("master: {rate_hz: 100, watchdog_ms: 5}",
              "master.watchdog_ms: expected more than one period of master.rate_hz (10 ms), "
              "found 5");
  EXPECT_NO_THROW(
      LoadConfigText("master: {rate_hz: 100, watchdog_ms: 15}\nengine: {max_step: 0.01}"));
}

TEST(ConfigRules, MasterTimeoutsAreLongerThanOneMasterPeriod) {
  ExpectError("proxy: {master_timeout_ms: 0.5}",
              "proxy.master_timeout_ms: expected more than one period of master.rate_hz (1 ms), "
              "found 0.5");
  ExpectError("slave: {proxy_timeout_ms: 1}",
              "slave.proxy_timeout_ms: expected more than one period of master.rate_hz (1 ms), "
              "found 1");
}

TEST(ConfigRules, SlaveTimeoutIsLongerThanOneSlavePeriod) {
  ExpectError(
      "slave: {rate_hz: 100}\nslaves: [{tremor: {notch_frequency: 0}}]\n"
      "proxy: {slave_timeout_ms: 8}",
      "proxy.slave_timeout_ms: expected more than one period of slave.rate_hz (10 ms), "
      "found 8");
}

TEST(ConfigRules, MaxStepCoversOnePeriodOfTheLoops) {
  ExpectError(
      "master: {rate_hz: 50, watchdog_ms: 100}\nproxy: {master_timeout_ms: 100}\n"
      "slave: {proxy_timeout_ms: 100}",
      "engine.max_step: expected at least one period of master.rate_hz (20 ms) in s");
  ExpectError("sim: {rate_hz: 50}",
              "engine.max_step: expected at least one period of sim.rate_hz "
              "(0.02 s), found 0.01");
}

// ---- issue 11, item 5: empty files, duplicates, physical ranges ------------------------------

TEST(ConfigFile, AnEmptyFileIsAnError) {
  ExpectError("", "test.yaml: empty configuration");
  ExpectError("# only a comment\n\n", "test.yaml: empty configuration");
  const std::string path = ::testing::TempDir() + "/empty.yaml";
  std::ofstream(path) << "";
  EXPECT_THROW(LoadConfigFile(path), ConfigError);
}

TEST(ConfigFile, ADuplicatedKeyIsAnErrorNamingTheLine) {
  ExpectError("master:\n  rate_hz: 100\n  watchdog_ms: 30\n  rate_hz: 200\n",
              "master.rate_hz: line 4: duplicated key (first at line 2)");
  ExpectError("slaves:\n  - {id: 1, id: 2}\n", "slaves[0].id: line 2: duplicated key");
}

TEST(ConfigFile, ADuplicatedSectionIsAnErrorNamingTheLine) {
  ExpectError("master: {rate_hz: 100}\nproxy: {master_timeout_ms: 40}\nmaster: {stale_ms: 5}\n",
              "master: line 3: duplicated section (first at line 1)");
  ExpectError("engine:\n  coupling: {stiffness: 1}\n  coupling: {damping: 1}\n",
              "engine.coupling: line 3: duplicated section (first at line 2)");
}

TEST(ConfigRanges, RatesAreBetween1HzAnd10kHz) {
  ExpectError("master: {rate_hz: 1e300}",
              "master.rate_hz: expected a value in [1, 10000] Hz, "
              "found 1e+300");
  ExpectError("slave: {rate_hz: 20000}", "slave.rate_hz: expected a value in [1, 10000] Hz");
  ExpectError("sim: {rate_hz: 0.5}", "sim.rate_hz: expected a value in [1, 10000] Hz, found 0.5");
}

TEST(ConfigRanges, TimesInMsAreAtMost60s) {
  ExpectError("master: {watchdog_ms: 1e13}",
              "master.watchdog_ms: expected a value in (0, 60000] ms, found 1e+13");
  ExpectError("master: {stale_ms: 1e12}",
              "master.stale_ms: expected a value in (0, 60000] ms, found 1e+12");
  ExpectError("master: {fade_ms: .inf}", "master.fade_ms: expected a value in [0, 60000] ms");
  ExpectError("proxy: {slave_timeout_ms: 61000}",
              "proxy.slave_timeout_ms: expected a value in "
              "(0, 60000] ms, found 61000");
}

TEST(ConfigRanges, DurationsAreFiniteAndBounded) {
  ExpectError("sim: {duration: .nan}", "sim.duration: expected a value in (0, 86400] s, found nan");
  ExpectError("sim: {duration: 1e9}", "sim.duration: expected a value in (0, 86400] s");
  ExpectError("engine: {switch_ramp_time: 1e6}",
              "engine.switch_ramp_time: expected a value in [0, 60] s, found 1e+06");
  ExpectError("operator: {clutch: [[0, 1e12]]}", "operator.clutch[0][1]: expected a value in");
}

TEST(ConfigRanges, FrequenciesAreAtMost10kHz) {
  ExpectError("engine: {admittance: {speed_filter_cutoff: 1e6}}",
              "engine.admittance.speed_filter_cutoff: expected a value in [0, 10000] Hz");
  ExpectError("human_operator: {bandwidth: 1e9}",
              "human_operator.bandwidth: expected a value in "
              "(0, 10000] Hz");
}

TEST(ConfigRanges, EveryRateTimeAndDurationKeyHasAPhysicalBound) {
  int rates = 0, times_ms = 0, times_s = 0;
  for (const schema::FieldInfo& f : schema::Fields()) {
    const std::string name = f.section + "." + f.key;
    const auto ends_with = [&](const std::string& suffix) {
      return f.key.size() >= suffix.size() &&
             f.key.compare(f.key.size() - suffix.size(), suffix.size(), suffix) == 0;
    };
    if (ends_with("_hz") && f.section != "ros2_mirror") {  // The loops' rates.
      ++rates;
      EXPECT_EQ(f.range.min, schema::kMinRateHz) << name;
      EXPECT_EQ(f.range.max, schema::kMaxRateHz) << name;
    } else if (ends_with("_hz")) {  // A publication rate: within (0, the loops' largest].
      EXPECT_GT(f.range.min, 0.0) << name;
      EXPECT_LE(f.range.max, schema::kMaxRateHz) << name;
    }
    if (ends_with("_ms")) {
      ++times_ms;
      EXPECT_EQ(f.range.max, schema::kMaxTimeMs) << name;
    }
    if (f.numeric && (f.unit == "s" || f.unit == "Hz")) {
      ++times_s;
      EXPECT_TRUE(std::isfinite(f.range.max)) << name << " has no upper bound";
    }
  }
  EXPECT_EQ(rates, 3);  // master, slave, sim.
  // watchdog, fade, stale, adoption, resume ramp, master / slave / proxy timeouts; the link's
  // delay and jitter in each direction.
  EXPECT_EQ(times_ms, 12);
  EXPECT_GE(times_s, 20);
}

// ---- one schema per section (issue 10, item 3) ------------------------------------------------

TEST(ConfigSchema, SchemaNeverAdmitsWhatTheCoreRefuses) {
  // Probes at and around every bound: where the schema accepts a value, the core's Validate()
  // must accept it too (the schema may be tighter: physical ranges).
  int probed = 0;
  for (const schema::FieldInfo& f : schema::Fields()) {
    if (!f.core_accepts) continue;
    ++probed;
    std::vector<double> probes = {-1e300,
                                  -1.0,
                                  0.0,
                                  0.5,
                                  1.0,
                                  2.0,
                                  3.0,
                                  1e300,
                                  std::numeric_limits<double>::quiet_NaN(),
                                  std::numeric_limits<double>::infinity()};
    for (double bound : {f.range.min, f.range.max}) {
      if (!std::isfinite(bound)) continue;
      probes.push_back(bound);
      probes.push_back(std::nextafter(bound, -1e308));
      probes.push_back(std::nextafter(bound, 1e308));
    }
    for (double v : probes) {
      const bool integer = f.type == "integer";
      if (integer && (!std::isfinite(v) || std::abs(v) > 1e9 || v != std::floor(v))) continue;
      bool schema_ok = f.range.Contains(v);
      if (!f.choices.empty()) {
        schema_ok = schema_ok &&
                    ("," + f.choices + ",").find("," + std::to_string(static_cast<int>(v)) + ",") !=
                        std::string::npos;
      }
      if (schema_ok) {
        EXPECT_TRUE(f.core_accepts(v))
            << f.section << "." << f.key << " = " << v << ": the schema's range " << f.range.Text()
            << " admits it, the core refuses it";
      }
      // Where the core refuses, loading refuses too (the core's message is the one shown).
    }
  }
  EXPECT_GE(probed, 40) << "the core-validated keys are no longer probed";
}

TEST(ConfigSchema, EveryDocumentedKeyIsReadWithItsDefault) {
  // docs and reader come from one table: each key, written with its documented default, loads.
  for (const schema::FieldInfo& f : schema::Fields()) {
    std::string yaml = f.key + ": " + f.default_text;
    std::string section = f.section;
    bool slave = false;
    if (section.rfind("slaves[]", 0) == 0) {
      slave = true;
      section = section.size() > 8 ? section.substr(9) : "";
    }
    while (!section.empty()) {
      const std::size_t dot = section.find_last_of('.');
      const std::string leaf = dot == std::string::npos ? section : section.substr(dot + 1);
      yaml = leaf + ": {" + yaml + "}";
      section = dot == std::string::npos ? "" : section.substr(0, dot);
    }
    if (slave) yaml = "slaves: [{" + yaml + "}]";
    EXPECT_EQ(ErrorOf(yaml), "") << yaml;
  }
}

TEST(ConfigSchema, CommittedDocsAreTheGeneratedOnes) {
  const std::string path = std::string(TELEOP_TEST_SOURCE_DIR) + "/docs/configuration.md";
  std::ifstream file(path);
  ASSERT_TRUE(file) << path << " is missing: run `teleop config-docs -o docs/configuration.md`";
  std::stringstream text;
  text << file.rdbuf();
  EXPECT_TRUE(text.str() == schema::ConfigurationMarkdown())
      << path << " differs from the schema: run `build/bin/teleop config-docs -o "
      << "docs/configuration.md` and commit the result";
}

TEST(ConfigSchema, KpAndKsHaveTheirPaperNames) {
  EXPECT_DOUBLE_EQ(LoadConfigText("engine: {admittance: {k_p: 7}}").engine.admittance.k_p, 7.0);
  // The old key is read as k_p; giving both is an error.
  EXPECT_DOUBLE_EQ(LoadConfigText("engine: {admittance: {speed_gain: 6}}").engine.admittance.k_p,
                   6.0);
  ExpectError("engine: {admittance: {speed_gain: 6, k_p: 7}}",
              "engine.admittance.speed_gain: expected only k_p (its new name), found both");
  ExpectError("engine: {admittance: {speed_gain: fast}}",
              "engine.admittance.speed_gain: expected a number, found 'fast'");
  const std::string docs = schema::ConfigurationMarkdown();
  EXPECT_NE(docs.find("| `k_p` | number | s/m |"), std::string::npos);
}

}  // namespace
}  // namespace teleop::config

#include <teleop/config/sim_params.hpp>

namespace teleop::config {
namespace {

// The slaves' drift springs (docs/passivity.md, "The drift spring"): at most K_r, and at most
// 0.3 b / (n T) with b = engine.coupling.damping, n slaves and T the slower of the master's and
// the slave's periods.
TEST(SlaveSupervisorParams, TheDriftSpringLimitFollowsTheStabilityRule) {
  TeleopConfig one = LoadConfigText("slaves: [{id: 1}]\n");
  one.engine.coupling.stiffness = 100.0;
  one.engine.coupling.damping = 0.35;
  one.master.rate_hz = 1000.0;
  // One slave at 1 kHz: 0.3 x 0.35 / 1e-3 = 105 N/m, above K_r: K_r.
  EXPECT_DOUBLE_EQ(SlaveSupervisorParamsFor(one, one.slaves[0], 1000.0).drift_stiffness_limit,
                   100.0);
  TeleopConfig three = LoadConfigText("slaves: [{id: 1}, {id: 2}, {id: 3}]\n");
  three.engine.coupling.stiffness = 100.0;
  three.engine.coupling.damping = 0.35;
  three.master.rate_hz = 1000.0;
  EXPECT_NEAR(SlaveSupervisorParamsFor(three, three.slaves[0], 1000.0).drift_stiffness_limit,
              0.3 * 0.35 / (3 * 1e-3), 1e-9);
  // The slower loop decides: a 200 Hz slave beside a 1 kHz master.
  EXPECT_NEAR(SlaveSupervisorParamsFor(three, three.slaves[0], 200.0).drift_stiffness_limit,
              0.3 * 0.35 / (3 * 5e-3), 1e-9);
}

}  // namespace
}  // namespace teleop::config
