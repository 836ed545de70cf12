#include <teleop/device/make_device.hpp>

#include <teleop/device/plugin_device.hpp>
#include <teleop/device/replay_device.hpp>
#include <teleop/device/simulated_device.hpp>

#include <filesystem>

namespace teleop::device {

std::string ResolveNextToConfig(const std::string& path, const std::string& config_path) {
  const std::filesystem::path p(path);
  if (p.is_absolute() || config_path.empty()) return path;
  return (std::filesystem::path(config_path).parent_path() / p).string();
}

std::unique_ptr<Device> MakeDevice(const config::TeleopConfig& config,
                                   const std::string& config_path) {
  const auto& m = config.master;
  if (m.device == "simulated") return std::make_unique<SimulatedDevice>(config);
  if (m.device == "replay") {
    return std::make_unique<ReplayDevice>(
        ReadReplayFile(ResolveNextToConfig(m.replay_file, config_path)), m.force_limit);
  }
  if (m.device == "plugin") {
    return std::make_unique<PluginDevice>(ResolveNextToConfig(m.device_plugin, config_path),
                                          config_path);
  }
  throw config::ConfigError("master.device: expected one of simulated, replay, plugin, found '" +
                            m.device + "'");
}

}  // namespace teleop::device
