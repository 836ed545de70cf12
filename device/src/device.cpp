#include <teleop/device/device.hpp>

namespace teleop::device {

const char* ToString(DeviceResult result) noexcept {
  switch (result) {
    case DeviceResult::kOk:
      return "ok";
    case DeviceResult::kNotReady:
      return "not ready";
    case DeviceResult::kCommunicationError:
      return "communication error";
    case DeviceResult::kFault:
      return "fault";
    case DeviceResult::kInvalidArgument:
      return "invalid argument";
  }
  return "unknown device result";
}

}  // namespace teleop::device
