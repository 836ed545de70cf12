#pragma once
// The counter file of libteleop_alloc_counter.so ($TELEOP_ALLOC_COUNTER_DIR/alloc.<pid>) and a
// reader for it. The layout is shared by the shim (writer) and teleop bench (reader).

#include <atomic>
#include <cstdint>
#include <fstream>
#include <string>

namespace teleop::bench {

struct AllocCounterFile {
  static constexpr std::uint64_t kMagic = 0x54454c4f50414c43ull;  // "TELOPALC"
  std::uint64_t magic = 0;                                        ///< kMagic once the file is live.
  std::int64_t pid = 0;
  std::atomic<std::uint64_t> total{0};              ///< Allocations by any thread.
  std::atomic<std::uint64_t> main_thread{0};        ///< By the main thread (the nodes' loop).
  std::atomic<std::uint64_t> main_thread_bytes{0};  ///< Bytes requested by the main thread.
};
static_assert(std::atomic<std::uint64_t>::is_always_lock_free, "counters shared between processes");

/// A snapshot of a process's counters; `valid` false when the file is missing or not live.
struct AllocSnapshot {
  bool valid = false;
  std::uint64_t total = 0, main_thread = 0, main_thread_bytes = 0;
};

inline AllocSnapshot ReadAllocCounters(const std::string& dir, long pid) {
  AllocSnapshot s;
  std::ifstream in(dir + "/alloc." + std::to_string(pid), std::ios::binary);
  struct Raw {
    std::uint64_t magic;
    std::int64_t pid;
    std::uint64_t total, main_thread, main_thread_bytes;
  } raw{};
  static_assert(sizeof(Raw) == sizeof(AllocCounterFile), "same layout");
  if (!in.read(reinterpret_cast<char*>(&raw), sizeof(raw))) return s;
  if (raw.magic != AllocCounterFile::kMagic || raw.pid != pid) return s;
  s.valid = true;
  s.total = raw.total;
  s.main_thread = raw.main_thread;
  s.main_thread_bytes = raw.main_thread_bytes;
  return s;
}

}  // namespace teleop::bench
