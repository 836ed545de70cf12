#pragma once
// An in-process network link for the lockstep simulator: one-way delay, jitter (packets may be
// reordered), independent loss and bursty loss (a Gilbert-Elliott channel), all seeded, so a run
// is the same on every machine. The DDS link emulator applies the same model between processes.

#include <teleop/core/types.hpp>

#include <algorithm>
#include <cstdint>
#include <vector>

namespace teleop::sim {

struct LinkParams {
  double delay = 0.0;   ///< One-way delay D, s (a packet is never delivered before the next tick).
  double jitter = 0.0;  ///< Each packet's delay is D + U(-jitter, +jitter), at least 0, s.
  double loss = 0.0;    ///< Independent loss probability per packet, [0, 1).
  /// Gilbert-Elliott bursts: probability per packet of entering a burst ...
  double burst_probability = 0.0;
  /// ... and its mean length, s (every packet in a burst is lost; length ~ geometric).
  double burst_length = 0.2;
  double period = 0.001;  ///< Sending period, s (converts burst_length to packets).
  std::uint64_t seed = 1;
  core::ProblemList Validate() const;
};

/// A small, portable generator (splitmix64): the same sequence on every platform.
class SplitMix64 {
 public:
  explicit SplitMix64(std::uint64_t seed) : state_(seed) {}
  std::uint64_t Next() {
    std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  /// Uniform in [0, 1).
  double Uniform() { return static_cast<double>(Next() >> 11) * 0x1.0p-53; }

 private:
  std::uint64_t state_;
};

/// Counters of one link.
struct LinkCounters {
  std::uint64_t sent = 0, delivered = 0, lost_independent = 0, lost_burst = 0, reordered = 0;
};

/// A one-way link carrying `Payload`s. Send at the sender's tick; Deliver at the receiver's tick
/// returns the packets due by then, in order of arrival (reordered by jitter if so drawn).
template <typename Payload>
class DelayLine {
 public:
  explicit DelayLine(const LinkParams& params) : params_(params), rng_(params.seed) {
    params.Validate().ThrowIfAny();
    in_flight_.reserve(1024);
    due_.reserve(1024);
  }

  void Send(double now, const Payload& payload) {
    ++counters_.sent;
    // Gilbert-Elliott: enter or leave a burst, then the independent loss.
    if (in_burst_) {
      const double packets = std::max(1.0, params_.burst_length / params_.period);
      if (rng_.Uniform() < 1.0 / packets) in_burst_ = false;
    } else if (params_.burst_probability > 0.0 && rng_.Uniform() < params_.burst_probability) {
      in_burst_ = true;
    }
    const double draw_loss = rng_.Uniform();
    const double draw_jitter = rng_.Uniform();
    if (in_burst_) {
      ++counters_.lost_burst;
      return;
    }
    if (draw_loss < params_.loss) {
      ++counters_.lost_independent;
      return;
    }
    const double delay = std::max(0.0, params_.delay + params_.jitter * (2.0 * draw_jitter - 1.0));
    // Never within the same tick: at least one period (half a period of slack for rounding).
    const double arrival = now + std::max(delay, params_.period) - 0.5 * params_.period;
    in_flight_.push_back({arrival, next_order_++, payload});
  }

  /// The packets due at `now`, in order of arrival time. The reference stays valid until the
  /// next call.
  const std::vector<Payload>& Deliver(double now) {
    due_.clear();
    std::sort(in_flight_.begin(), in_flight_.end(), [](const Entry& a, const Entry& b) {
      return a.arrival != b.arrival ? a.arrival < b.arrival : a.order < b.order;
    });
    std::size_t n = 0;
    while (n < in_flight_.size() && in_flight_[n].arrival <= now) {
      if (in_flight_[n].order < last_order_) ++counters_.reordered;
      last_order_ = std::max(last_order_, in_flight_[n].order);
      due_.push_back(in_flight_[n].payload);
      ++n;
    }
    in_flight_.erase(in_flight_.begin(), in_flight_.begin() + static_cast<std::ptrdiff_t>(n));
    counters_.delivered += n;
    return due_;
  }

  const LinkCounters& counters() const { return counters_; }

 private:
  struct Entry {
    double arrival;
    std::uint64_t order;
    Payload payload;
  };
  LinkParams params_;
  SplitMix64 rng_;
  bool in_burst_ = false;
  std::uint64_t next_order_ = 0;
  std::uint64_t last_order_ = 0;
  std::vector<Entry> in_flight_;
  std::vector<Payload> due_;
  LinkCounters counters_;
};

}  // namespace teleop::sim
