#pragma once
// The whole configuration of a teleoperation setup, one YAML file shared by every node and the
// launcher (config/*.yaml). Plain structs with defaults; LoadConfigFile validates everything at
// once and reports every problem with its key path, the expected and the found value. Unknown
// keys, duplicated keys and an empty file are errors; every key's type, unit, bounds and default
// are in one table per section (schema.hpp, docs/configuration.md); every rule a node applies
// when it starts is checked at load. Units are SI unless a key's name says otherwise
// (`watchdog_ms`, `rate_hz`).

#include <teleop/config/link_config.hpp>
#include <teleop/config/realtime_config.hpp>
#include <teleop/config/ros2_mirror_config.hpp>
#include <teleop/core/demonstration.hpp>
#include <teleop/core/engine.hpp>
#include <teleop/core/master_plant.hpp>
#include <teleop/core/passivity.hpp>
#include <teleop/core/slave.hpp>
#include <teleop/core/trajectory_spec.hpp>
#include <teleop/dds/settings.hpp>
#include <teleop/sim/human_operator_params.hpp>
#include <teleop/sim/operator_params.hpp>

#include <array>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace YAML {
class Node;
}

namespace teleop::config {

/// A bad configuration: what() lists every problem, one per line, "file: key: expected …, found …".
class ConfigError : public std::runtime_error {
 public:
  explicit ConfigError(const std::string& message) : std::runtime_error(message) {}
};

/// The trajectory section (keys curve, speed, guidance, demonstration): the core's one
/// description (core/trajectory_spec.hpp), read by the tables of sections.hpp. A `recording`
/// curve stays a description (its file resolved against the configuration's directory, and the
/// demonstration options): loading never reads it; recording::BuildGuidanceField
/// (recording/trajectory.hpp) reads, converts and builds it where the field is needed.
using TrajectoryConfig = core::TrajectorySpec;

/// DDS settings shared by every node: they live with dds/ (dds/settings.hpp).
using DdsConfig = dds::DdsConfig;
/// The simulated person's parameters: they live with sim/ (sim/human_operator_params.hpp).
using HumanOperatorParams = sim::HumanOperatorParams;

struct MasterNodeConfig {
  double rate_hz = 1000.0;    ///< Control loop rate.
  double watchdog_ms = 20.0;  ///< No valid command for this long: force fades to zero.
  double fade_ms = 10.0;      ///< Duration of that fade.
  double force_limit = 3.3;   ///< Largest force norm rendered, N (PHANToM Omni peak ~3.3 N).
  /// A command stamped older than this is rejected. A deployment choice: above the largest
  /// one-way delay of the network (the passivity layer keeps the loop stable at any delay).
  double stale_ms = 1000.0;
  double adoption_ms = 100.0;        ///< A new command source must stream consistently this long.
  double resume_ramp_ms = 30.0;      ///< Force comes back through a ramp this long after a stall.
  std::string device = "simulated";  ///< simulated | replay | plugin (docs/devices.md).
  std::string device_plugin;         ///< device: plugin: path of the shared library.
  std::string replay_file;           ///< device: replay: recording or CSV of positions.
};

struct ProxyNodeConfig {
  double master_timeout_ms = 50.0;  ///< No master state for this long: the master is lost.
  /// A slave silent for this long is lost: its force leaves the sum on the proxy (which keeps
  /// guiding) and ProxyState.slaves_lost reports it.
  double slave_timeout_ms = 50.0;
};

/// Most slaves one proxy combines (fixed table, no allocation in the loop); more `slaves`
/// entries are a configuration error.
constexpr int kMaxSlaves = 16;

struct SlaveNodeConfig {
  double rate_hz = 1000.0;
  double proxy_timeout_ms = 50.0;
};

/// One slave tool following the proxy (docs/slave.md); key `slaves`, a list. `slave_node
/// --slave-id N` runs the entry with that id.
struct SlaveConfig {
  int id = 1;                        ///< Unique, >= 1.
  core::SlaveChannelParams channel;  ///< keys coupling, scaling {scale}, tremor, limits.
  core::SlavePlantParams plant;      ///< key plant.
  core::WallParams wall;             ///< key wall.
  core::Vec3 initial_position = core::Vec3::Zero();  ///< m; the slave's anchor at start.
};

/// Scripted operator of the simulated master: it lives with sim/ (sim/operator_params.hpp).
using OperatorConfig = sim::OperatorParams;

struct SimConfig {
  double duration = 10.0;  ///< s.
  double rate_hz = 1000.0;
};

struct TeleopConfig {
  core::EngineParams engine;
  core::MasterPlantParams master_plant;
  core::FixtureSelection fixture;
  TrajectoryConfig trajectory;
  DdsConfig dds;
  MasterNodeConfig master;
  ProxyNodeConfig proxy;
  SlaveNodeConfig slave;
  std::vector<SlaveConfig> slaves = {SlaveConfig{}};  ///< key `slaves`; default: one, 1:1.
  OperatorConfig op;                                  ///< key `operator`.
  /// key `human_operator`: the simulated person of `teleop sim experiment` (docs/operator.md).
  HumanOperatorParams human_operator;
  SimConfig sim;
  /// key `passivity` (and `passivity.alarm`): time-domain passivity of the master-proxy channel
  /// (docs/passivity.md); on by default.
  core::ChannelPassivityParams passivity;
  LinkConfig link;               ///< key `link`: the link emulator (docs/link.md); off by default.
  Ros2MirrorConfig ros2_mirror;  ///< key `ros2_mirror` (docs/ros2.md); off by default.
  RealtimeConfig realtime;       ///< key `realtime`: SCHED_FIFO, mlockall, CPU (docs/realtime.md).
  core::Vec3 initial_master_position = core::Vec3::Zero();  ///< key `initial_position`, m.
};

/// Loads and validates a configuration file; missing keys keep their defaults.
/// Throws ConfigError listing every problem.
TeleopConfig LoadConfigFile(const std::string& path);
/// Same from YAML text; `origin` names the source in messages; relative recording paths are
/// taken from `base_dir`.
TeleopConfig LoadConfigText(const std::string& yaml_text, const std::string& origin = "<text>",
                            const std::string& base_dir = ".");

/// The channel parameters slave `slave` runs with at slave.rate_hz (its tremor filter samples at
/// that rate). The one function both the load-time check and slave_node use; validate the result
/// with its Validate().
core::SlaveChannelParams SlaveChannelParamsFor(const SlaveConfig& slave,
                                               const SlaveNodeConfig& node);

}  // namespace teleop::config
