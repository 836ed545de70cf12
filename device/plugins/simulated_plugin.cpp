// libteleop_device_simulated.so: the simulated device (SimulatedDevice: the plant of eq. 10 and
// the scripted operator of the configuration) behind the C ABI of teleop_device_plugin.h, so the
// ABI path is tested with the same physics as the built-in device.
#include <teleop/device/teleop_device_plugin.h>
#include <teleop/device/simulated_device.hpp>

#include <cstdio>
#include <exception>
#include <memory>
#include <new>

struct teleop_device {
  std::unique_ptr<teleop::device::SimulatedDevice> impl;
};

namespace {

teleop_device* Create(const char* config_path, char* error, size_t error_size) {
  try {
    const std::string path = config_path != nullptr ? config_path : "";
    const teleop::config::TeleopConfig config =
        path.empty() ? teleop::config::TeleopConfig{} : teleop::config::LoadConfigFile(path);
    auto* device = new teleop_device;
    device->impl = std::make_unique<teleop::device::SimulatedDevice>(config);
    return device;
  } catch (const std::exception& e) {
    if (error != nullptr && error_size > 0) std::snprintf(error, error_size, "%s", e.what());
  } catch (...) {
    if (error != nullptr && error_size > 0) std::snprintf(error, error_size, "unknown error");
  }
  return nullptr;
}

void Destroy(teleop_device* device) { delete device; }

int GetLimits(const teleop_device* device, teleop_device_limits* limits) {
  if (device == nullptr || limits == nullptr) return TELEOP_DEVICE_INVALID_ARGUMENT;
  const auto l = device->impl->Limits();
  *limits = teleop_device_limits{};
  limits->max_force = l.max_force;
  limits->max_velocity = l.max_velocity;
  return TELEOP_DEVICE_OK;
}

int ReadState(teleop_device* device, int64_t now_ns, teleop_device_state* state) {
  if (device == nullptr || state == nullptr) return TELEOP_DEVICE_INVALID_ARGUMENT;
  teleop::device::DeviceState s;
  const auto rc = device->impl->Read(now_ns, s);
  for (int i = 0; i < 3; ++i) {
    state->position[i] = s.position[i];
    state->velocity[i] = s.velocity[i];
    state->hand_force[i] = s.hand_force[i];
  }
  state->buttons = s.buttons;
  state->reserved = 0;
  return static_cast<int>(rc);
}

int WriteForce(teleop_device* device, const double force[3], uint32_t flags) {
  if (device == nullptr || force == nullptr) return TELEOP_DEVICE_INVALID_ARGUMENT;
  return static_cast<int>(
      device->impl->WriteForce(teleop::core::Vec3(force[0], force[1], force[2]), flags));
}

const char* LastError(const teleop_device* device) {
  return device != nullptr ? device->impl->LastError() : "null device";
}

constexpr teleop_device_plugin kTable = {TELEOP_DEVICE_ABI_VERSION,
                                         sizeof(teleop_device_plugin),
                                         "simulated",
                                         Create,
                                         Destroy,
                                         GetLimits,
                                         ReadState,
                                         WriteForce,
                                         LastError};

}  // namespace

extern "C" const teleop_device_plugin* teleop_device_plugin_entry(uint32_t host_abi_version) {
  return host_abi_version == TELEOP_DEVICE_ABI_VERSION ? &kTable : nullptr;
}
