#pragma once
// Hand-over of samples from DDS callbacks (producer) to a control loop (consumer). The loop never
// blocks and never allocates: the ring is sized at construction, the slot uses try_lock.

#include <array>
#include <atomic>
#include <cstddef>
#include <mutex>

namespace teleop::rt {

/// Single-producer single-consumer ring of `N` samples (N a power of two). Push from one thread
/// (the listener, serialised by its own mutex), Pop from the loop. When full, the newest sample is
/// dropped and counted (the loop drains it every cycle, so this means the loop stalled).
template <typename T, std::size_t N>
class SpscRing {
  static_assert(N >= 2 && (N & (N - 1)) == 0, "N must be a power of two");

 public:
  bool Push(const T& value) noexcept {
    const std::size_t head = head_.load(std::memory_order_relaxed);
    const std::size_t tail = tail_.load(std::memory_order_acquire);
    if (head - tail >= N) {
      dropped_.fetch_add(1, std::memory_order_relaxed);
      return false;
    }
    buffer_[head & (N - 1)] = value;
    head_.store(head + 1, std::memory_order_release);
    return true;
  }
  bool Pop(T& value) noexcept {
    const std::size_t tail = tail_.load(std::memory_order_relaxed);
    const std::size_t head = head_.load(std::memory_order_acquire);
    if (tail == head) return false;
    value = buffer_[tail & (N - 1)];
    tail_.store(tail + 1, std::memory_order_release);
    return true;
  }
  std::size_t dropped() const noexcept { return dropped_.load(std::memory_order_relaxed); }

 private:
  std::array<T, N> buffer_{};
  alignas(64) std::atomic<std::size_t> head_{0};
  alignas(64) std::atomic<std::size_t> tail_{0};
  std::atomic<std::size_t> dropped_{0};
};

/// The latest sample only. The producer locks; the consumer uses try_lock and keeps its previous
/// copy when the producer holds the lock (a few hundred nanoseconds at most).
template <typename T>
class LatestSlot {
 public:
  void Store(const T& value) {
    std::lock_guard<std::mutex> lock(mutex_);
    value_ = value;
    ++version_;
  }
  /// Copies the sample into `out` if one newer than `seen_version` is available. Never blocks.
  bool TryLoadNewer(T& out, unsigned long& seen_version) noexcept {
    std::unique_lock<std::mutex> lock(mutex_, std::try_to_lock);
    if (!lock.owns_lock() || version_ == seen_version) return false;
    out = value_;
    seen_version = version_;
    return true;
  }

 private:
  std::mutex mutex_;
  T value_{};
  unsigned long version_ = 0;
};

/// Hand-over of a large object built outside the loop (a guidance field). Post from any thread;
/// the loop takes it with try_lock. The object the loop replaces goes back through the mailbox so
/// it is freed outside the loop (Collect).
template <typename Ptr>
class Mailbox {
 public:
  void Post(Ptr value) {
    Ptr old;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      old = std::move(pending_);
      pending_ = std::move(value);
    }
  }
  /// Loop side: swaps `current` with the pending value if there is one. Never blocks or frees.
  bool TryTake(Ptr& current) noexcept {
    std::unique_lock<std::mutex> lock(mutex_, std::try_to_lock);
    if (!lock.owns_lock() || !pending_) return false;
    if (retired_) return false;  // Previous one not collected yet: take it next time.
    retired_ = std::move(current);
    current = std::move(pending_);
    return true;
  }
  /// Non-loop side: frees what the loop replaced.
  void Collect() {
    Ptr old;
    std::lock_guard<std::mutex> lock(mutex_);
    old = std::move(retired_);
  }

 private:
  std::mutex mutex_;
  Ptr pending_{};
  Ptr retired_{};
};

}  // namespace teleop::rt
