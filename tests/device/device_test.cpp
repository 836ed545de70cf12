// The device interface (device/): the simulated device against the core plant, the same device
// through the C ABI (libteleop_device_simulated.so), the plugin loader's refusals, the replay
// device. No DDS.
#include <teleop/core/master_plant.hpp>
#include <teleop/device/make_device.hpp>
#include <teleop/device/plugin_device.hpp>
#include <teleop/device/replay_device.hpp>
#include <teleop/device/simulated_device.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>

namespace teleop::device {
namespace {

constexpr std::int64_t kMs = 1'000'000;
const std::string kPlugin = std::string(TELEOP_TEST_LIB_DIR) + "/libteleop_device_simulated.so";

std::string WriteTemp(const std::string& name, const std::string& text) {
  const std::string path = ::testing::TempDir() + "/" + name;
  std::ofstream(path) << text;
  return path;
}

// A step operator pushing 0.4 N along x from 0.05 s after the loop closes.
std::string StepConfig() {
  return WriteTemp("device_step.yaml",
                   "operator: {type: step, step_force: [0.4, 0.0, 0.0], step_at: 0.05}\n"
                   "initial_position: [0.01, 0.02, 0.0]\n"
                   "master_plant: {mass: 0.06, damping: 0.5}\n");
}

TEST(SimulatedDevice, HoldsStillUntilEngagedThenFollowsEquationTen) {
  const config::TeleopConfig cfg = config::LoadConfigFile(StepConfig());
  SimulatedDevice device(cfg);
  DeviceState s;
  for (int k = 0; k < 10; ++k) {  // Not engaged: at rest, no hand, whatever is written.
    ASSERT_EQ(device.Read(k * kMs, s), DeviceResult::kOk);
    EXPECT_EQ(s.position, cfg.initial_master_position);
    EXPECT_EQ(s.hand_force, core::Vec3::Zero());
    device.WriteForce(core::Vec3(1.0, 0, 0), 0);
  }
  // Engaged: each read advances eq. 10 under the force written plus the hand's force read.
  core::MasterPlantState plant;
  plant.position = cfg.initial_master_position;
  core::Vec3 total = core::Vec3::Zero();
  const core::Vec3 written(0.1, -0.05, 0.0);
  for (int k = 10; k < 200; ++k) {
    ASSERT_EQ(device.Read(k * kMs, s), DeviceResult::kOk);
    if (k > 10) core::StepMasterPlant(cfg.master_plant, plant, total, 1e-3);
    EXPECT_EQ(s.position, plant.position) << k;
    EXPECT_EQ(s.velocity, plant.velocity) << k;
    // The hand: zero until step_at after the engaging cycle, then the step.
    const double t = (k - 10) * 1e-3;
    EXPECT_EQ(s.hand_force.x(), k > 10 && t >= 0.05 ? 0.4 : 0.0) << k;
    ASSERT_EQ(device.WriteForce(written, kEngaged), DeviceResult::kOk);
    total = written + s.hand_force;
  }
  EXPECT_GT(s.position.x(), cfg.initial_master_position.x());
  EXPECT_EQ(device.WriteForce(core::Vec3(std::nan(""), 0, 0), kEngaged),
            DeviceResult::kInvalidArgument);
  EXPECT_NE(std::string(device.LastError()), "");
}

// The page's clutch (OperatorInput.clutch): bit 0 of the buttons while the newest sample is
// fresh (200 ms), added to the script's own clutch intervals; released when samples stop.
TEST(SimulatedDevice, ThePagesClutchHoldsButtonZeroWhileFresh) {
  const std::string path = WriteTemp("device_clutch.yaml",
                                     "operator: {type: zero, clutch: [[0.5, 0.6]]}\n"
                                     "initial_position: [0.0, 0.0, 0.0]\n");
  const config::TeleopConfig cfg = config::LoadConfigFile(path);
  SimulatedDevice device(cfg);
  DeviceState s;
  ASSERT_EQ(device.Read(0, s), DeviceResult::kOk);
  device.WriteForce(core::Vec3::Zero(), kEngaged);  // The operator's clock starts at 0.
  sim::PointerSample clutch;
  clutch.received = true;
  clutch.stamp_ns = 100 * kMs;
  clutch.clutch = true;
  device.SetPointer(clutch);
  ASSERT_EQ(device.Read(150 * kMs, s), DeviceResult::kOk);
  EXPECT_EQ(s.buttons, 1u);
  ASSERT_EQ(device.Read(300 * kMs, s), DeviceResult::kOk);  // 200 ms after the sample.
  EXPECT_EQ(s.buttons, 1u);
  ASSERT_EQ(device.Read(301 * kMs, s), DeviceResult::kOk);  // Stale: the page let go.
  EXPECT_EQ(s.buttons, 0u);
  ASSERT_EQ(device.Read(550 * kMs, s), DeviceResult::kOk);  // The script's own clutch.
  EXPECT_EQ(s.buttons, 1u);
  clutch.stamp_ns = 700 * kMs;
  clutch.clutch = false;  // A fresh sample without the clutch.
  device.SetPointer(clutch);
  ASSERT_EQ(device.Read(710 * kMs, s), DeviceResult::kOk);
  EXPECT_EQ(s.buttons, 0u);
}

// The plugin runs the same code behind the C ABI: bit for bit the same trajectory.
TEST(SimulatedDevicePlugin, MatchesTheBuiltInDeviceThroughTheAbi) {
  const std::string path = StepConfig();
  const config::TeleopConfig cfg = config::LoadConfigFile(path);
  SimulatedDevice direct(cfg);
  PluginDevice plugin(kPlugin, path);
  EXPECT_EQ(plugin.Name(), "simulated");
  EXPECT_EQ(plugin.Limits().max_force, cfg.master.force_limit);
  DeviceState a, b;
  for (int k = 0; k < 500; ++k) {
    ASSERT_EQ(direct.Read(k * kMs, a), DeviceResult::kOk);
    ASSERT_EQ(plugin.Read(k * kMs, b), DeviceResult::kOk);
    ASSERT_EQ(a.position, b.position) << k;
    ASSERT_EQ(a.velocity, b.velocity) << k;
    ASSERT_EQ(a.hand_force, b.hand_force) << k;
    const core::Vec3 f(0.2 * std::sin(k * 0.01), 0.0, 0.1);
    const std::uint32_t flags = k >= 5 ? kEngaged : 0u;
    ASSERT_EQ(direct.WriteForce(f, flags), DeviceResult::kOk);
    ASSERT_EQ(plugin.WriteForce(f, flags), DeviceResult::kOk);
  }
  EXPECT_GT((b.position - cfg.initial_master_position).norm(), 1e-3);
  EXPECT_EQ(plugin.WriteForce(core::Vec3(0, INFINITY, 0), kEngaged),
            DeviceResult::kInvalidArgument);
}

TEST(SimulatedDevicePlugin, ABadConfigurationIsReportedByCreate) {
  const std::string bad = WriteTemp("device_bad.yaml", "master_plant: {mass: -1}\n");
  try {
    PluginDevice plugin(kPlugin, bad);
    FAIL() << "created";
  } catch (const DeviceError& e) {
    EXPECT_NE(std::string(e.what()).find("create failed"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("master_plant.mass"), std::string::npos) << e.what();
  }
}

TEST(PluginDevice, RefusesMissingLibrariesAndForeignLibraries) {
  try {
    PluginDevice plugin("/nonexistent/libnothing.so", "");
    FAIL();
  } catch (const DeviceError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/libnothing.so"), std::string::npos);
  }
  try {
    PluginDevice plugin("libm.so.6", "");  // A real library, not a plugin.
    FAIL();
  } catch (const DeviceError& e) {
    EXPECT_NE(std::string(e.what()).find("teleop_device_plugin_entry"), std::string::npos)
        << e.what();
  }
}

teleop_device* NoCreate(const char*, char* error, size_t size) {
  std::snprintf(error, size, "no hardware on /dev/fake0");
  return nullptr;
}

TEST(PluginDevice, RefusesAnotherAbiVersionAndReportsCreateErrors) {
  teleop_device_plugin table{};
  table.abi_version = TELEOP_DEVICE_ABI_VERSION + 1;
  table.struct_size = sizeof(table);
  try {
    PluginDevice plugin(&table, "", "fake");
    FAIL();
  } catch (const DeviceError& e) {
    EXPECT_NE(std::string(e.what()).find("ABI version: expected 1, found 2"), std::string::npos)
        << e.what();
  }
  table.abi_version = TELEOP_DEVICE_ABI_VERSION;
  try {
    PluginDevice plugin(&table, "", "fake");
    FAIL();
  } catch (const DeviceError& e) {
    EXPECT_NE(std::string(e.what()).find("null"), std::string::npos) << e.what();
  }
  table.create = NoCreate;
  table.destroy = [](teleop_device*) {};
  table.get_limits = [](const teleop_device*, teleop_device_limits*) { return 0; };
  table.read_state = [](teleop_device*, int64_t, teleop_device_state*) { return 0; };
  table.write_force = [](teleop_device*, const double*, uint32_t) { return 0; };
  table.last_error = [](const teleop_device*) { return ""; };
  try {
    PluginDevice plugin(&table, "", "fake");
    FAIL();
  } catch (const DeviceError& e) {
    EXPECT_NE(std::string(e.what()).find("no hardware on /dev/fake0"), std::string::npos);
  }
}

TEST(ReplayDevice, PlaysACsvBackInterpolatedAndHoldsTheEnd) {
  const std::string path = WriteTemp("replay.csv",
                                     "# a hand-made path\n"
                                     "t,x,y,z\n"
                                     "10.0, 0.0, 0.0, 0.0\n"
                                     "10.1, 0.01, 0.0, 0.0\n"
                                     "10.3, 0.01, 0.02, 0.0\n");
  ReplayDevice device(ReadReplayFile(path));
  DeviceState s;
  device.Read(5 * kMs, s);  // Not engaged: the first sample, at rest.
  EXPECT_EQ(s.position, core::Vec3::Zero());
  device.WriteForce(core::Vec3(1, 2, 3), kEngaged);  // Time starts at the last read (5 ms).
  device.Read(55 * kMs, s);                          // 50 ms in: half the first segment.
  EXPECT_NEAR(s.position.x(), 0.005, 1e-12);
  EXPECT_NEAR(s.velocity.x(), 0.1, 1e-12);
  device.Read(205 * kMs, s);  // 200 ms: half the second segment.
  EXPECT_NEAR(s.position.y(), 0.01, 1e-12);
  EXPECT_NEAR(s.velocity.y(), 0.1, 1e-12);
  EXPECT_NEAR(s.velocity.x(), 0.0, 1e-12);
  device.Read(2000 * kMs, s);
  EXPECT_EQ(s.position, core::Vec3(0.01, 0.02, 0.0));
  EXPECT_EQ(s.velocity, core::Vec3::Zero());
  EXPECT_EQ(s.hand_force, core::Vec3::Zero());
}

TEST(ReplayDevice, ReadsARecordingAndRefusesBadFilesNamingTheLine) {
  const std::string rec = WriteTemp("replay.rec",
                                    "# teleop-recording 1\n# rate_hz: 100\n"
                                    "# units: time=s position=m\nt,x,y,z\n"
                                    "0.5,0.03,0,0\n0.51,0.0299,0.00047,1.2e-05\n");
  const auto samples = ReadReplayFile(rec);
  ASSERT_EQ(samples.size(), 2u);
  EXPECT_EQ(samples[0].time, 0.0);
  EXPECT_NEAR(samples[1].time, 0.01, 1e-12);
  auto error = [](const std::string& text) {
    try {
      ReadReplayFile(WriteTemp("bad.csv", text));
    } catch (const DeviceError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_NE(error("0,0,0,0\n0.1,0,nan,0\n").find("bad.csv:2: field y: expected a finite"),
            std::string::npos);
  EXPECT_NE(error("0,0,0,0\n0,1,0,0\n").find("bad.csv:2: field t: expected > 0"),
            std::string::npos);
  EXPECT_NE(error("0,0,0\n").find("bad.csv:1: expected 4 fields"), std::string::npos);
  EXPECT_NE(error("0,0,0,0\n").find("expected at least 2 samples, found 1"), std::string::npos);
  EXPECT_NE(error("t,x,y,z\n0,0,0,0\n1,a,0,0\n").find("bad.csv:3: field x: expected a number"),
            std::string::npos);
  EXPECT_THROW(ReadReplayFile("/nonexistent.csv"), DeviceError);
}

TEST(MakeDevice, TheConfigurationChoosesTheDevice) {
  config::TeleopConfig cfg;
  EXPECT_EQ(MakeDevice(cfg, "")->Name(), "simulated");
  const std::string csv = WriteTemp("make_replay.csv", "0,0,0,0\n1,1,0,0\n");
  cfg.master.device = "replay";
  cfg.master.replay_file = "make_replay.csv";  // Next to the configuration file.
  EXPECT_EQ(MakeDevice(cfg, ::testing::TempDir() + "/any.yaml")->Name(), "replay");
  cfg.master.device = "plugin";
  cfg.master.device_plugin = kPlugin;
  EXPECT_EQ(MakeDevice(cfg, "")->Name(), "simulated");
  EXPECT_EQ(ResolveNextToConfig("/abs/p.so", "/etc/c.yaml"), "/abs/p.so");
  EXPECT_EQ(ResolveNextToConfig("p.so", "/etc/x/c.yaml"), "/etc/x/p.so");
}

}  // namespace
}  // namespace teleop::device
