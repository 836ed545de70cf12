#include <teleop/device/plugin_device.hpp>

#include <dlfcn.h>

#include <cmath>

namespace teleop::device {

namespace {
core::Vec3 ToVec3(const double v[3]) { return core::Vec3(v[0], v[1], v[2]); }
}  // namespace

PluginDevice::PluginDevice(const std::string& library_path, const std::string& config_path) {
  library_ = dlopen(library_path.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (library_ == nullptr) {
    const char* why = dlerror();
    throw DeviceError("master.device_plugin: cannot load '" + library_path +
                      "': " + (why != nullptr ? why : "unknown dlopen error"));
  }
  void* symbol = dlsym(library_, TELEOP_DEVICE_ENTRY_POINT);
  if (symbol == nullptr) {
    dlclose(library_);
    throw DeviceError("master.device_plugin: '" + library_path + "' exports no " +
                      TELEOP_DEVICE_ENTRY_POINT + " (not a teleop device plugin?)");
  }
  auto entry = reinterpret_cast<teleop_device_plugin_entry_fn>(symbol);
  table_ = entry(TELEOP_DEVICE_ABI_VERSION);
  try {
    Open(config_path, library_path);
  } catch (...) {
    dlclose(library_);
    throw;
  }
}

PluginDevice::PluginDevice(const teleop_device_plugin* table, const std::string& config_path,
                           const std::string& origin)
    : table_(table) {
  Open(config_path, origin);
}

void PluginDevice::Open(const std::string& config_path, const std::string& origin) {
  const std::string where = "device plugin '" + origin + "'";
  if (table_ == nullptr) {
    throw DeviceError(where + ": the entry point returned no table for ABI version " +
                      std::to_string(TELEOP_DEVICE_ABI_VERSION));
  }
  if (table_->abi_version != TELEOP_DEVICE_ABI_VERSION) {
    throw DeviceError(where + ": ABI version: expected " +
                      std::to_string(TELEOP_DEVICE_ABI_VERSION) + ", found " +
                      std::to_string(table_->abi_version));
  }
  if (table_->struct_size < sizeof(teleop_device_plugin)) {
    throw DeviceError(where +
                      ": table size: expected >= " + std::to_string(sizeof(teleop_device_plugin)) +
                      " bytes, found " + std::to_string(table_->struct_size));
  }
  if (table_->create == nullptr || table_->destroy == nullptr || table_->get_limits == nullptr ||
      table_->read_state == nullptr || table_->write_force == nullptr ||
      table_->last_error == nullptr) {
    throw DeviceError(where + ": a function of the table is null");
  }
  char error[512] = {0};
  device_ = table_->create(config_path.c_str(), error, sizeof(error));
  if (device_ == nullptr) {
    error[sizeof(error) - 1] = '\0';
    throw DeviceError(where + ": create failed: " + (error[0] != '\0' ? error : "no message"));
  }
  teleop_device_limits l{};
  const int rc = table_->get_limits(device_, &l);
  if (rc != TELEOP_DEVICE_OK || !std::isfinite(l.max_force) || l.max_force <= 0.0) {
    const std::string message = where + ": limits: expected max_force > 0 N, found " +
                                core::FormatNumber(l.max_force) + " (code " + std::to_string(rc) +
                                ")";
    table_->destroy(device_);
    device_ = nullptr;
    throw DeviceError(message);
  }
  limits_.max_force = l.max_force;
  limits_.max_velocity = l.max_velocity;
  limits_.workspace_min = ToVec3(l.workspace_min);
  limits_.workspace_max = ToVec3(l.workspace_max);
}

PluginDevice::~PluginDevice() {
  if (device_ != nullptr) table_->destroy(device_);
  if (library_ != nullptr) dlclose(library_);
}

std::string PluginDevice::Name() const { return table_->name != nullptr ? table_->name : "plugin"; }

DeviceLimits PluginDevice::Limits() const { return limits_; }

DeviceResult PluginDevice::Read(std::int64_t now_ns, DeviceState& state) noexcept {
  teleop_device_state s{};
  const int rc = table_->read_state(device_, now_ns, &s);
  if (rc != TELEOP_DEVICE_OK) return static_cast<DeviceResult>(rc >= 1 && rc <= 4 ? rc : 3);
  state.position = ToVec3(s.position);
  state.velocity = ToVec3(s.velocity);
  state.hand_force = ToVec3(s.hand_force);
  state.buttons = s.buttons;
  if (!state.position.allFinite() || !state.velocity.allFinite() || !state.hand_force.allFinite()) {
    return DeviceResult::kFault;  // A plugin's NaN never reaches the proxy.
  }
  return DeviceResult::kOk;
}

DeviceResult PluginDevice::WriteForce(const core::Vec3& force, std::uint32_t flags) noexcept {
  const double f[3] = {force.x(), force.y(), force.z()};
  const int rc = table_->write_force(device_, f, flags);
  return static_cast<DeviceResult>(rc >= 0 && rc <= 4 ? rc : 3);
}

const char* PluginDevice::LastError() const noexcept {
  const char* e = table_->last_error(device_);
  return e != nullptr ? e : "";
}

}  // namespace teleop::device
