#pragma once
// The round trip of a running system by stage, from the stamps the messages carry (the launch
// report, docs/benchmarks.md "Where the time goes"): for each MasterState that reports the round
// trip of its accepted command (round_trip_ns, last_command_seq), the command of that seq gives
//   master -> proxy wake   ForceCommand.master_receive_ns - master_stamp_ns (the master's own
//                          cycle up to its write, the transport, the proxy's wake-up);
//   proxy step             ForceCommand.stamp_ns - master_receive_ns;
//   proxy -> master        master_stamp_ns + round_trip_ns - ForceCommand.stamp_ns (the transport
//                          back to the master's DDS callback).
// One clock assumed (one host, no TELEOP_CLOCK_OFFSETS): a stage outside [0, 1 s] is left out
// and counted. Not real-time: called under the monitor's mutex, it allocates.

#include <teleop/dds/topics.hpp>

#include <algorithm>
#include <array>
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

namespace teleop::tools {

class RoundTripStages {
 public:
  void OnCommand(const teleop_msgs::msg::ForceCommand& c) {
    Stamp& s = ring_[c.seq() % kRing];
    s.seq = c.seq();
    s.master_stamp = c.master_stamp_ns();
    s.proxy_wake = c.master_receive_ns();
    s.proxy_write = c.stamp_ns();
  }
  void OnMaster(const teleop_msgs::msg::MasterState& m) {
    if (m.round_trip_ns() <= 0 || m.last_command_seq() == 0 || m.last_command_seq() == last_seq_) {
      return;
    }
    last_seq_ = m.last_command_seq();
    const Stamp& s = ring_[m.last_command_seq() % kRing];
    if (s.seq != m.last_command_seq() || s.proxy_wake <= 0) return;
    const std::int64_t arrival = s.master_stamp + m.round_trip_ns();
    const std::int64_t d[3] = {s.proxy_wake - s.master_stamp, s.proxy_write - s.proxy_wake,
                               arrival - s.proxy_write};
    for (std::int64_t v : d) {
      if (v < 0 || v > 1'000'000'000) {
        ++other_clock_;
        return;
      }
    }
    for (int i = 0; i < 3; ++i) stages_[i].push_back(static_cast<double>(d[i]) * 1e-3);
    total_.push_back(static_cast<double>(m.round_trip_ns()) * 1e-3);
  }
  /// "  round trip by stage (us, p50 / p99 / max): ..." or "" with no sample.
  std::string Report() const {
    if (total_.empty()) return "";
    std::string text = "  round trip by stage (us, p50 / p99 / max, " +
                       std::to_string(total_.size()) + " samples): total " + Row(total_);
    const char* names[3] = {"master -> proxy wake", "proxy step", "proxy -> master callback"};
    for (int i = 0; i < 3; ++i) text += "; " + std::string(names[i]) + " " + Row(stages_[i]);
    if (other_clock_ > 0) {
      text += "; " + std::to_string(other_clock_) + " left out (stamps on different clocks)";
    }
    return text + "\n";
  }

 private:
  static constexpr std::size_t kRing = 1024;
  struct Stamp {
    std::uint64_t seq = 0;
    std::int64_t master_stamp = 0, proxy_wake = 0, proxy_write = 0;
  };
  static std::string Row(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    auto at = [&](double p) {
      return v[std::min(v.size() - 1, static_cast<std::size_t>(p * static_cast<double>(v.size())))];
    };
    char buf[96];
    std::snprintf(buf, sizeof buf, "%.0f / %.0f / %.0f", at(0.5), at(0.99), v.back());
    return buf;
  }
  std::array<Stamp, kRing> ring_{};
  std::array<std::vector<double>, 3> stages_;
  std::vector<double> total_;
  std::uint64_t last_seq_ = 0, other_clock_ = 0;
};

}  // namespace teleop::tools
