#include <teleop/device/simulated_device.hpp>

#include <teleop/recording/trajectory.hpp>

#include <algorithm>
#include <cmath>

namespace teleop::device {

namespace {
std::shared_ptr<const core::GuidanceField> OperatorPath(const config::TeleopConfig& config) {
  if (config.op.type != "tracking") return nullptr;
  return recording::BuildGuidanceField(config.trajectory);
}
}  // namespace

SimulatedDevice::SimulatedDevice(const config::TeleopConfig& config)
    : plant_params_(config.master_plant),
      force_limit_(config.master.force_limit),
      hand_(config.op, OperatorPath(config)) {
  plant_.position = config.initial_master_position;
  pointer_params_.force_limit = force_limit_;
  pointer_params_.Validate().ThrowIfAny();
}

DeviceLimits SimulatedDevice::Limits() const {
  DeviceLimits limits;
  limits.max_force = force_limit_;
  return limits;
}

DeviceResult SimulatedDevice::Read(std::int64_t now_ns, DeviceState& state) noexcept {
  if (engaged_ && read_once_) {
    const double elapsed =
        std::clamp(static_cast<double>(now_ns - last_read_ns_) * 1e-9, 0.0, kMaxPlantStep);
    core::StepMasterPlant(plant_params_, plant_, total_, elapsed);
  }
  last_read_ns_ = now_ns;
  read_once_ = true;
  hand_force_ = core::Vec3::Zero();
  state.buttons = 0;
  if (engaged_) {
    sim::OperatorInput in;
    in.time = static_cast<double>(now_ns - engaged_at_ns_) * 1e-9;
    in.master_position = plant_.position;
    in.master_velocity = plant_.velocity;
    hand_force_ = hand_.HandForce(in);  // The script runs on, so it resumes where it would be.
    // The script's clutch intervals, or the page's clutch while it is held (docs/view.md).
    state.buttons = hand_.Buttons(in.time);
    if (sim::PointerClutch(pointer_params_, pointer_, now_ns)) state.buttons |= 1u;
    const sim::PointerHandOutput pointer =
        sim::PointerHandForce(pointer_params_, pointer_, now_ns, plant_.position, plant_.velocity);
    pointer_verdict_ = pointer.verdict;
    if (pointer.verdict == sim::PointerVerdict::kDriving) hand_force_ = pointer.force;
  }
  state.position = plant_.position;
  state.velocity = plant_.velocity;
  state.hand_force = hand_force_;
  return DeviceResult::kOk;
}

DeviceResult SimulatedDevice::WriteForce(const core::Vec3& force, std::uint32_t flags) noexcept {
  if (!force.allFinite()) {
    error_ = "simulated device: non-finite force written";
    total_ = hand_force_;
    return DeviceResult::kInvalidArgument;
  }
  if (!engaged_ && (flags & kEngaged) != 0u) {
    // The operator's clock starts at the cycle the loop closed; its hand acts from the next Read.
    engaged_ = true;
    engaged_at_ns_ = last_read_ns_;
  }
  total_ = force + hand_force_;
  error_ = "";
  return DeviceResult::kOk;
}

}  // namespace teleop::device
