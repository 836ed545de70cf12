#pragma once
// The simulated device: the master plant of eq. 10 (core/master_plant.hpp) pushed by a scripted
// operator (sim/operator.hpp). It evolves in real time: each Read first advances the plant over
// the time that really passed since the previous Read under the force written then plus the
// hand's force, so its physics agree with the stamps (docs/dds.md). Until the first write with
// kEngaged it holds still and the hand rests, so a run is reproducible whatever discovery took.
// SetPointer hands it the newest pointer of `teleop view` (sim/pointer_hand.hpp): while that is
// fresh and active, its spring replaces the scripted hand's force, and while it is fresh with
// `clutch` set the clutch button (bit 0) is held, besides the script's own clutch (docs/view.md).

#include <teleop/config/config.hpp>
#include <teleop/core/master_plant.hpp>
#include <teleop/device/device.hpp>
#include <teleop/sim/operator.hpp>
#include <teleop/sim/pointer_hand.hpp>

#include <memory>

namespace teleop::device {

class SimulatedDevice final : public Device {
 public:
  /// Throws config::ConfigError when the operator needs a trajectory that cannot be built.
  explicit SimulatedDevice(const config::TeleopConfig& config);
  std::string Name() const override { return "simulated"; }
  DeviceLimits Limits() const override;
  DeviceResult Read(std::int64_t now_ns, DeviceState& state) noexcept override;
  DeviceResult WriteForce(const core::Vec3& force, std::uint32_t flags) noexcept override;
  const char* LastError() const noexcept override { return error_; }
  /// The newest pointer sample, used by the following Reads. Never allocates.
  void SetPointer(const sim::PointerSample& sample) noexcept { pointer_ = sample; }
  /// What the pointer did at the last Read.
  sim::PointerVerdict PointerState() const noexcept { return pointer_verdict_; }

 private:
  static constexpr double kMaxPlantStep = 0.1;  ///< s: a longer stall is integrated as this long.
  core::MasterPlantParams plant_params_;
  core::MasterPlantState plant_;
  double force_limit_;
  sim::ScriptedOperator hand_;
  sim::PointerHandParams pointer_params_;
  sim::PointerSample pointer_;
  sim::PointerVerdict pointer_verdict_ = sim::PointerVerdict::kNone;
  bool engaged_ = false;
  std::int64_t engaged_at_ns_ = 0;
  std::int64_t last_read_ns_ = 0;
  bool read_once_ = false;
  core::Vec3 hand_force_ = core::Vec3::Zero();  ///< At the last Read, N.
  core::Vec3 total_ = core::Vec3::Zero();       ///< Rendered + hand force since the last write, N.
  const char* error_ = "";
};

}  // namespace teleop::device
