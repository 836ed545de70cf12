#pragma once
// The device master.device chooses: simulated | replay (master.replay_file) | plugin
// (master.device_plugin). Relative paths are taken from the configuration file's folder.

#include <teleop/config/config.hpp>
#include <teleop/device/device.hpp>

#include <memory>
#include <string>

namespace teleop::device {

/// `config_path`: the configuration file ("" for the built-in defaults). Throws DeviceError or
/// config::ConfigError at set-up.
std::unique_ptr<Device> MakeDevice(const config::TeleopConfig& config,
                                   const std::string& config_path);

/// `path` made absolute against the folder of `config_path` (unchanged when absolute or when
/// `config_path` is empty).
std::string ResolveNextToConfig(const std::string& path, const std::string& config_path);

}  // namespace teleop::device
