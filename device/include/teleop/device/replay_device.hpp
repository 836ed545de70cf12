#pragma once
// The replay device: plays back recorded positions (a teleop recording, docs/recording.md, or a
// CSV of t,x,y,z in s and m) as the handle's motion, e.g. to rerun a demonstration against the
// proxy without a hand. Time starts at the first write with kEngaged (before: the first sample);
// positions are interpolated linearly, the velocity is the slope of the segment; after the last
// sample the handle holds still there. Forces written are accepted and ignored (the recorded hand
// does not feel them); hand_force is zero.

#include <teleop/device/device.hpp>

#include <string>
#include <vector>

namespace teleop::device {

struct ReplaySample {
  double time = 0.0;                         ///< s from the start of the replay.
  core::Vec3 position = core::Vec3::Zero();  ///< m.
};

/// Reads a recording (first line "# teleop-recording 1") or a CSV (optional header line, '#'
/// comments, "t,x,y,z" per line). Times are made relative to the first sample. Throws
/// DeviceError naming the file, the line and the field.
std::vector<ReplaySample> ReadReplayFile(const std::string& path);

class ReplayDevice final : public Device {
 public:
  /// Throws DeviceError for fewer than 2 samples or times not strictly increasing.
  explicit ReplayDevice(std::vector<ReplaySample> samples, double max_force = 3.3);
  std::string Name() const override { return "replay"; }
  DeviceLimits Limits() const override;
  DeviceResult Read(std::int64_t now_ns, DeviceState& state) noexcept override;
  DeviceResult WriteForce(const core::Vec3& force, std::uint32_t flags) noexcept override;
  const char* LastError() const noexcept override { return error_; }

 private:
  std::vector<ReplaySample> samples_;
  double max_force_;
  std::size_t segment_ = 0;  // Current segment [segment_, segment_ + 1]: reads move forward.
  bool engaged_ = false;
  std::int64_t engaged_at_ns_ = 0;
  std::int64_t last_read_ns_ = 0;
  const char* error_ = "";
};

}  // namespace teleop::device
