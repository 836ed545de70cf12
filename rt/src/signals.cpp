#include <teleop/rt/signals.hpp>

#include <atomic>
#include <csignal>

namespace teleop::rt {

namespace {
std::atomic<bool> g_stop{false};
static_assert(std::atomic<bool>::is_always_lock_free, "the signal handler needs a lock-free flag");

extern "C" void OnStopSignal(int) { g_stop.store(true, std::memory_order_relaxed); }
}  // namespace

void InstallStopHandlers() {
  struct sigaction action {};
  action.sa_handler = OnStopSignal;
  sigemptyset(&action.sa_mask);
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
}

bool StopRequested() noexcept { return g_stop.load(std::memory_order_relaxed); }

void RequestStop() noexcept { g_stop.store(true, std::memory_order_relaxed); }

}  // namespace teleop::rt
