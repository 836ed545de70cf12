#pragma once
// A haptic device as the master sees it (docs/devices.md), in the style of libfranka's Robot /
// RobotState: read the state, write a force, fixed limits, errors named. Implementations: the
// simulated device (plant of eq. 10 pushed by a scripted operator), a replay of a recording, and
// any plugin of the C ABI in teleop_device_plugin.h (PluginDevice).
//
// Real-time contract: Read and WriteForce are called from the 1 kHz loop thread only, once per
// cycle, Read first; they must not block, allocate or log (budget: 100 us of the 1 ms period).
// Construction and destruction happen outside the loop and may throw DeviceError.

#include <teleop/core/types.hpp>

#include <cstdint>
#include <stdexcept>
#include <string>

namespace teleop::device {

/// The device's state at the time of Read.
struct DeviceState {
  core::Vec3 position = core::Vec3::Zero();    ///< Handle position x_m, m.
  core::Vec3 velocity = core::Vec3::Zero();    ///< Handle velocity, m/s.
  core::Vec3 hand_force = core::Vec3::Zero();  ///< Force of the hand on the handle, N (0: unknown).
  std::uint32_t buttons = 0;                   ///< Bit 0: clutch.
};

/// Fixed limits of the device.
struct DeviceLimits {
  double max_force = 3.3;                         ///< Largest force norm rendered, N (> 0).
  double max_velocity = 0.0;                      ///< Largest speed measured, m/s (0: unknown).
  core::Vec3 workspace_min = core::Vec3::Zero();  ///< Workspace box, m (min = max: unknown).
  core::Vec3 workspace_max = core::Vec3::Zero();
};

/// Result of a loop call (codes as TELEOP_DEVICE_* in teleop_device_plugin.h).
enum class DeviceResult : int {
  kOk = 0,
  kNotReady = 1,            ///< Not calibrated / homed / powered yet.
  kCommunicationError = 2,  ///< Lost the link to the hardware.
  kFault = 3,               ///< The device latched a fault.
  kInvalidArgument = 4,     ///< Non-finite force or null pointer.
};
const char* ToString(DeviceResult result) noexcept;

/// WriteForce flags.
constexpr std::uint32_t kEngaged = 1u;  ///< A command source is adopted: the loop is closed.

/// Set-up errors (cannot open, bad plugin, bad file); the message names what and where.
class DeviceError : public std::runtime_error {
 public:
  explicit DeviceError(const std::string& message) : std::runtime_error(message) {}
};

class Device {
 public:
  virtual ~Device() = default;
  /// "simulated", "replay", or the plugin's name.
  virtual std::string Name() const = 0;
  virtual DeviceLimits Limits() const = 0;
  /// The state at `now_ns` (CLOCK_MONOTONIC ns; a simulated device advances to it).
  virtual DeviceResult Read(std::int64_t now_ns, DeviceState& state) noexcept = 0;
  /// Renders `force` (N) until the next write. `flags`: kEngaged once a source is adopted.
  virtual DeviceResult WriteForce(const core::Vec3& force, std::uint32_t flags) noexcept = 0;
  /// Message of the last failing call ("" when none).
  virtual const char* LastError() const noexcept = 0;
};

}  // namespace teleop::device
