#include <teleop/device/replay_device.hpp>

#include <teleop/recording/recording.hpp>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>

namespace teleop::device {

namespace {

std::string Trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return "";
  return s.substr(b, s.find_last_not_of(" \t\r") - b + 1);
}

std::vector<ReplaySample> ParseCsv(std::istream& in, const std::string& path) {
  static const char* const kFields[] = {"t", "x", "y", "z"};
  std::vector<ReplaySample> samples;
  std::string line;
  int number = 0;
  bool header_allowed = true;
  while (std::getline(in, line)) {
    ++number;
    line = Trim(line);
    if (line.empty() || line[0] == '#') continue;
    const std::string where = path + ":" + std::to_string(number);
    double v[4];
    std::stringstream cells(line);
    std::string cell;
    int n = 0;
    bool numeric = true;
    while (std::getline(cells, cell, ',')) {
      cell = Trim(cell);
      if (n >= 4) throw DeviceError(where + ": expected 4 fields t,x,y,z, found more");
      char* end = nullptr;
      errno = 0;
      v[n] = std::strtod(cell.c_str(), &end);
      if (cell.empty() || *end != '\0') {
        numeric = false;
        if (!header_allowed) {
          throw DeviceError(where + ": field " + kFields[n] + ": expected a number (" +
                            (n == 0 ? "s" : "m") + "), found '" + cell + "'");
        }
      } else if (!std::isfinite(v[n])) {
        throw DeviceError(where + ": field " + kFields[n] + ": expected a finite number, found '" +
                          cell + "'");
      }
      ++n;
    }
    if (!numeric && header_allowed) {  // A column line such as "t,x,y,z".
      header_allowed = false;
      continue;
    }
    header_allowed = false;
    if (n != 4) {
      throw DeviceError(where + ": expected 4 fields t,x,y,z, found " + std::to_string(n));
    }
    if (!samples.empty() && !(v[0] > samples.back().time)) {
      throw DeviceError(where + ": field t: expected > " + core::FormatNumber(samples.back().time) +
                        " s (the previous sample), found " + core::FormatNumber(v[0]));
    }
    samples.push_back({v[0], core::Vec3(v[1], v[2], v[3])});
  }
  return samples;
}

}  // namespace

std::vector<ReplaySample> ReadReplayFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw DeviceError(path + ": cannot open the replay file (master.replay_file)");
  std::string first;
  std::getline(in, first);
  std::vector<ReplaySample> samples;
  if (Trim(first) == recording::kMagic) {
    try {
      for (const auto& s : recording::ReadRecording(path).samples) {
        samples.push_back({s.time, s.position});
      }
    } catch (const recording::RecordingError& e) {
      throw DeviceError(e.what());
    }
  } else {
    in.clear();
    in.seekg(0);
    samples = ParseCsv(in, path);
  }
  if (samples.size() < 2) {
    throw DeviceError(path + ": expected at least 2 samples, found " +
                      std::to_string(samples.size()));
  }
  const double t0 = samples.front().time;
  for (auto& s : samples) s.time -= t0;
  return samples;
}

ReplayDevice::ReplayDevice(std::vector<ReplaySample> samples, double max_force)
    : samples_(std::move(samples)), max_force_(max_force) {
  if (samples_.size() < 2) {
    throw DeviceError("replay device: expected at least 2 samples, found " +
                      std::to_string(samples_.size()));
  }
  for (std::size_t i = 1; i < samples_.size(); ++i) {
    if (!(samples_[i].time > samples_[i - 1].time)) {
      throw DeviceError("replay device: samples[" + std::to_string(i) +
                        "].time: expected strictly increasing times, found " +
                        core::FormatNumber(samples_[i].time));
    }
  }
}

DeviceLimits ReplayDevice::Limits() const {
  DeviceLimits limits;
  limits.max_force = max_force_;
  return limits;
}

DeviceResult ReplayDevice::Read(std::int64_t now_ns, DeviceState& state) noexcept {
  last_read_ns_ = now_ns;
  state.hand_force = core::Vec3::Zero();
  state.buttons = 0;
  if (!engaged_) {
    state.position = samples_.front().position;
    state.velocity = core::Vec3::Zero();
    return DeviceResult::kOk;
  }
  const double t = static_cast<double>(now_ns - engaged_at_ns_) * 1e-9;
  const ReplaySample& last = samples_.back();
  if (t >= last.time) {
    state.position = last.position;
    state.velocity = core::Vec3::Zero();
    return DeviceResult::kOk;
  }
  while (segment_ + 2 < samples_.size() && samples_[segment_ + 1].time <= t) ++segment_;
  const ReplaySample& a = samples_[segment_];
  const ReplaySample& b = samples_[segment_ + 1];
  const double span = b.time - a.time;
  const double alpha = std::max(0.0, (t - a.time) / span);
  state.position = a.position + alpha * (b.position - a.position);
  state.velocity = (b.position - a.position) / span;
  return DeviceResult::kOk;
}

DeviceResult ReplayDevice::WriteForce(const core::Vec3& force, std::uint32_t flags) noexcept {
  if (!force.allFinite()) {
    error_ = "replay device: non-finite force written";
    return DeviceResult::kInvalidArgument;
  }
  if (!engaged_ && (flags & kEngaged) != 0u) {
    engaged_ = true;
    engaged_at_ns_ = last_read_ns_;
  }
  error_ = "";
  return DeviceResult::kOk;
}

}  // namespace teleop::device
