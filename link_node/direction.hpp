#pragma once
// One direction of the link emulator (link_node.hpp): the impairment model's parameters and
// state, the samples or frames in flight (a min-heap of release times), its statistics, and the
// release thread's loop, shared by the topic relay (link_node.cpp) and the datagram relay
// (datagram_relay.cpp).

#include "link_node.hpp"

#include <teleop/link/impairment.hpp>
#include <teleop/rt/clock.hpp>

#include <pthread.h>
#include <sched.h>
#include <sys/prctl.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <thread>
#include <vector>

namespace teleop::link_node {

/// A sample (or frame) in flight: its release time, its arrival order (ties), where it is kept.
struct Pending {
  std::int64_t release_ns = 0;
  std::uint64_t order = 0;
  std::int64_t arrival_ns = 0;
  std::int64_t bytes = 0;
  int lane = 0;
  int slot = 0;
};
/// Min-heap order: earliest release first, then arrival order.
struct Later {
  bool operator()(const Pending& a, const Pending& b) const {
    return a.release_ns != b.release_ns ? a.release_ns > b.release_ns : a.order > b.order;
  }
};

struct DirectionStats {
  std::uint64_t received = 0, forwarded = 0, dropped_loss = 0, dropped_queue = 0;
  std::uint64_t dropped_overflow = 0, duplicated = 0, bytes = 0, late_over_100us = 0;
  std::array<std::uint64_t, link::kHistogramBins> histogram{};
  double delay_sum = 0.0, delay_max = 0.0, lateness_sum = 0.0, lateness_max = 0.0;
};

/// The statistics of one sample written at `written_ns`: delay (write - arrival), lateness
/// (write - release).
inline void CountForwarded(DirectionStats& s, const Pending& p, std::int64_t written_ns) noexcept {
  ++s.forwarded;
  s.bytes += static_cast<std::uint64_t>(p.bytes);
  const std::int64_t delay_ns = written_ns - p.arrival_ns;
  const double delay = static_cast<double>(delay_ns) * 1e-9;
  const double late = static_cast<double>(written_ns - p.release_ns) * 1e-9;
  ++s.histogram[static_cast<std::size_t>(link::HistogramBin(delay_ns))];
  s.delay_sum += delay;
  s.delay_max = std::max(s.delay_max, delay);
  s.lateness_sum += late;
  s.lateness_max = std::max(s.lateness_max, late);
  if (late > 100e-6) ++s.late_over_100us;
}

/// A reliable topic (commands, trajectories) is delayed, jittered and ordered like a stream but
/// never lost, queue-dropped or duplicated by the topic relay (docs/link.md, "Reliable topics").
link::ImpairmentParams ReliableVariant(link::ImpairmentParams p);

struct LinkNode::Direction {
  explicit Direction(int index_, const link::ImpairmentParams& p, std::uint64_t seed)
      : index(index_),
        params(p),
        reliable_params(ReliableVariant(p)),
        state(link::MakeImpairmentState(seed)) {}
  const int index;
  std::mutex mutex;
  std::condition_variable wake;
  link::ImpairmentParams params;
  link::ImpairmentParams reliable_params;
  link::ImpairmentState state;
  std::vector<Pending> heap;  // Capacity reserved once: every lane's slots.
  std::uint64_t order = 0;
  std::int64_t last_arrival_ns = 0;
  bool stop = false;
  bool realtime = false;  // The release thread runs SCHED_FIFO (set by the thread itself).
  int writing = 0;        // Samples popped and being written outside the mutex (either thread).
  DirectionStats stats;
  std::thread thread;
};

/// SCHED_FIFO priority of the emulator's threads where allowed: they sleep to each deadline (or
/// frame) and write (a few us each), so they never take a core for long, and a loaded machine's
/// other threads no longer delay their wake-up. Refused (no privilege): normal scheduling.
constexpr int kReleasePriority = 20;

/// The calling thread at SCHED_FIFO kReleasePriority with 1 ns of timer slack; false when the
/// priority is refused (the slack is set anyway).
inline bool MakeThreadPrompt() noexcept {
  // Wake-ups to the ns the kernel can (the default slack of a normal thread is 50 us).
  prctl(PR_SET_TIMERSLACK, 1UL, 0UL, 0UL, 0UL);
  sched_param priority{};
  priority.sched_priority = kReleasePriority;
  return pthread_setschedparam(pthread_self(), SCHED_FIFO, &priority) == 0;
}

/// The release thread of `d`: sleeps to the heap's earliest release time (an absolute
/// CLOCK_MONOTONIC deadline; an arrival due sooner wakes it), pops it, calls `write(pending)`
/// without the mutex (false: not written, counted as an overflow), then `free(pending)` under it.
template <typename Write, typename Free>
void ReleaseLoop(LinkNode::Direction& d, Write write, Free free) {
  const bool realtime = MakeThreadPrompt();
  std::unique_lock<std::mutex> lock(d.mutex);
  d.realtime = realtime;
  while (!d.stop) {
    if (d.heap.empty()) {
      d.wake.wait(lock);
      continue;
    }
    const Pending top = d.heap.front();
    if (top.release_ns > rt::MonotonicNs()) {
      // libstdc++: pthread_cond_clockwait on CLOCK_MONOTONIC.
      d.wake.wait_until(
          lock, std::chrono::steady_clock::time_point(std::chrono::nanoseconds(top.release_ns)));
      continue;
    }
    std::pop_heap(d.heap.begin(), d.heap.end(), Later{});
    d.heap.pop_back();
    ++d.writing;
    lock.unlock();
    const std::int64_t written_ns = rt::MonotonicNs();
    const bool written = write(top);
    lock.lock();
    --d.writing;
    free(top);
    if (written) {
      CountForwarded(d.stats, top, written_ns);
    } else {
      ++d.stats.dropped_overflow;
    }
  }
}

}  // namespace teleop::link_node
