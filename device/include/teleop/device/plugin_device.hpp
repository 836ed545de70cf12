#pragma once
// A device behind the C ABI of teleop_device_plugin.h, loaded from a shared library by path
// (dlopen), or wrapping a plugin table directly (for plugins linked in, and tests).

#include <teleop/device/teleop_device_plugin.h>
#include <teleop/device/device.hpp>

#include <string>

namespace teleop::device {

class PluginDevice final : public Device {
 public:
  /// dlopens `library_path`, checks the entry point and the ABI version, creates the device with
  /// `config_path`. Throws DeviceError naming the library and what failed.
  PluginDevice(const std::string& library_path, const std::string& config_path);
  /// Uses `table` (not owned, static storage) without loading anything.
  PluginDevice(const teleop_device_plugin* table, const std::string& config_path,
               const std::string& origin);
  ~PluginDevice() override;
  PluginDevice(const PluginDevice&) = delete;
  PluginDevice& operator=(const PluginDevice&) = delete;

  std::string Name() const override;
  DeviceLimits Limits() const override;
  DeviceResult Read(std::int64_t now_ns, DeviceState& state) noexcept override;
  DeviceResult WriteForce(const core::Vec3& force, std::uint32_t flags) noexcept override;
  const char* LastError() const noexcept override;

 private:
  void Open(const std::string& config_path, const std::string& origin);
  void* library_ = nullptr;  // dlopen handle, or null.
  const teleop_device_plugin* table_ = nullptr;
  teleop_device* device_ = nullptr;
  DeviceLimits limits_;
};

}  // namespace teleop::device
