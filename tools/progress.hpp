#pragma once
// Progress of a long `teleop` command (experiments, population runs, sweeps, bench): while it
// lives, a thread writes to stderr every `period` the label, the elapsed time and, when the work
// reports counts (Advance), done/total and an estimate of the time left. On a terminal one line
// is rewritten in place (\r) every 0.5 s; otherwise (a log file, CI) a plain line every 10 s.
// Never used in a 1 kHz loop: Advance is one atomic increment.

#include <unistd.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <mutex>
#include <string>
#include <thread>

namespace teleop::tools {

/// The line Progress prints: "label: 3/10 (30 %), 12 s, ~28 s left", "label: 12 s" without a
/// total. Pure (tested in tests/tools/progress_test.cpp).
inline std::string ProgressLine(const std::string& label, int done, int total, double elapsed_s) {
  char buffer[160];
  if (total <= 0) {
    std::snprintf(buffer, sizeof(buffer), "%s: %.0f s", label.c_str(), elapsed_s);
  } else if (done <= 0) {
    std::snprintf(buffer, sizeof(buffer), "%s: 0/%d (0 %%), %.0f s", label.c_str(), total,
                  elapsed_s);
  } else {
    const double left = elapsed_s * static_cast<double>(total - done) / done;
    std::snprintf(buffer, sizeof(buffer), "%s: %d/%d (%.0f %%), %.0f s, ~%.0f s left",
                  label.c_str(), done, total, 100.0 * done / total, elapsed_s, left);
  }
  return buffer;
}

class Progress {
 public:
  /// `total` <= 0: no counts, elapsed time only. `tty`: -1 asks isatty(stderr).
  explicit Progress(std::string label, int total = 0, int tty = -1)
      : label_(std::move(label)),
        total_(total),
        tty_(tty < 0 ? isatty(STDERR_FILENO) == 1 : tty == 1),
        start_(std::chrono::steady_clock::now()),
        thread_([this] { Run(); }) {}
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;
  ~Progress() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
    }
    wake_.notify_all();
    thread_.join();
    // The last state, on its own line.
    const std::string line = ProgressLine(label_, done_.load(), total_, Elapsed()) + " done";
    std::fprintf(stderr, tty_ ? "\r%s\033[K\n" : "%s\n", line.c_str());
  }

  /// One more item done (thread-safe).
  void Advance(int n = 1) noexcept { done_.fetch_add(n, std::memory_order_relaxed); }

 private:
  double Elapsed() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  }
  void Run() {
    const auto period = tty_ ? std::chrono::milliseconds(500) : std::chrono::milliseconds(10000);
    std::unique_lock<std::mutex> lock(mutex_);
    while (!wake_.wait_for(lock, period, [this] { return stop_; })) {
      const std::string line = ProgressLine(label_, done_.load(), total_, Elapsed());
      std::fprintf(stderr, tty_ ? "\r%s\033[K" : "%s\n", line.c_str());
      std::fflush(stderr);
    }
  }

  std::string label_;
  int total_;
  bool tty_;
  std::chrono::steady_clock::time_point start_;
  std::atomic<int> done_{0};
  std::mutex mutex_;
  std::condition_variable wake_;
  bool stop_ = false;
  std::thread thread_;  // Last: started once everything above is set.
};

}  // namespace teleop::tools
