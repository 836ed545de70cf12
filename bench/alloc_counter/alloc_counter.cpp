// libteleop_alloc_counter.so: counts heap allocations, for `teleop bench` (LD_PRELOAD).
//
// Every allocation entry point of the C library (malloc, calloc, realloc, memalign,
// posix_memalign, aligned_alloc, valloc, pvalloc; operator new calls malloc) is interposed,
// counted, and forwarded to glibc's own implementation (__libc_*). Two views:
//  - per thread: teleop_alloc_thread_count() returns the calling thread's count (master_node and
//    raw_pingpong read it at the start and the end of their measured window);
//  - per process, in a shared file: with TELEOP_ALLOC_COUNTER_DIR set, the counters of the
//    process and of its main thread (the control loop of every node) live in
//    $TELEOP_ALLOC_COUNTER_DIR/alloc.<pid> (struct AllocCounterFile below), so another process
//    can read them at any time (teleop bench reads the proxy's over a steady window).
// Checked by bench/alloc_counter_probe (tests/integration/bench_stats_test.cpp): an exact number
// of allocations of each kind must be counted exactly, a loop without allocation must count zero.
#include <teleop/bench/alloc_counter.hpp>

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <cerrno>
#include <cstddef>
#include <cstdlib>
#include <cstring>

extern "C" {
void* __libc_malloc(std::size_t size);
void* __libc_calloc(std::size_t count, std::size_t size);
void* __libc_realloc(void* ptr, std::size_t size);
void* __libc_memalign(std::size_t alignment, std::size_t size);
void __libc_free(void* ptr);
}

namespace {

teleop::bench::AllocCounterFile g_local{};  // Until (or unless) the shared file is mapped.
teleop::bench::AllocCounterFile* g_counters = &g_local;

__attribute__((tls_model("initial-exec"))) thread_local unsigned long long t_count = 0;
__attribute__((tls_model("initial-exec"))) thread_local int t_is_main = -1;

inline void Count(std::size_t bytes) noexcept {
  ++t_count;
  if (t_is_main < 0) t_is_main = static_cast<pid_t>(syscall(SYS_gettid)) == getpid() ? 1 : 0;
  g_counters->total.fetch_add(1, std::memory_order_relaxed);
  if (t_is_main == 1) {
    g_counters->main_thread.fetch_add(1, std::memory_order_relaxed);
    g_counters->main_thread_bytes.fetch_add(bytes, std::memory_order_relaxed);
  }
}

/// Decimal digits of `v` into `out` (no stdio: this runs before anything else is set up).
char* AppendNumber(char* out, long v) {
  char digits[24];
  int n = 0;
  do {
    digits[n++] = static_cast<char>('0' + v % 10);
    v /= 10;
  } while (v > 0);
  while (n > 0) *out++ = digits[--n];
  *out = '\0';
  return out;
}

__attribute__((constructor)) void MapSharedCounters() {
  const char* dir = std::getenv("TELEOP_ALLOC_COUNTER_DIR");
  if (dir == nullptr || *dir == '\0') return;
  char path[4096];
  const std::size_t dir_len = std::strlen(dir);
  if (dir_len + 32 > sizeof(path)) return;
  std::memcpy(path, dir, dir_len);
  std::memcpy(path + dir_len, "/alloc.", 7);
  AppendNumber(path + dir_len + 7, static_cast<long>(getpid()));
  const int fd = open(path, O_RDWR | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) return;
  void* mapped = MAP_FAILED;
  if (ftruncate(fd, sizeof(teleop::bench::AllocCounterFile)) == 0) {
    mapped = mmap(nullptr, sizeof(teleop::bench::AllocCounterFile), PROT_READ | PROT_WRITE,
                  MAP_SHARED, fd, 0);
  }
  close(fd);
  if (mapped == MAP_FAILED) return;
  auto* shared = static_cast<teleop::bench::AllocCounterFile*>(mapped);
  shared->pid = getpid();
  shared->total.store(g_local.total.load());
  shared->main_thread.store(g_local.main_thread.load());
  shared->main_thread_bytes.store(g_local.main_thread_bytes.load());
  g_counters = shared;
  shared->magic = teleop::bench::AllocCounterFile::kMagic;
}

}  // namespace

extern "C" {

__attribute__((visibility("default"))) unsigned long long teleop_alloc_thread_count() {
  return t_count;
}

__attribute__((visibility("default"))) void* malloc(std::size_t size) {
  Count(size);
  return __libc_malloc(size);
}
__attribute__((visibility("default"))) void* calloc(std::size_t count, std::size_t size) {
  Count(count * size);
  return __libc_calloc(count, size);
}
__attribute__((visibility("default"))) void* realloc(void* ptr, std::size_t size) {
  Count(size);
  return __libc_realloc(ptr, size);
}
__attribute__((visibility("default"))) void free(void* ptr) { __libc_free(ptr); }
__attribute__((visibility("default"))) void* memalign(std::size_t alignment, std::size_t size) {
  Count(size);
  return __libc_memalign(alignment, size);
}
__attribute__((visibility("default"))) void* aligned_alloc(std::size_t alignment,
                                                           std::size_t size) {
  Count(size);
  return __libc_memalign(alignment, size);
}
__attribute__((visibility("default"))) int posix_memalign(void** out, std::size_t alignment,
                                                          std::size_t size) {
  Count(size);
  if (alignment % sizeof(void*) != 0 || (alignment & (alignment - 1)) != 0) return EINVAL;
  void* p = __libc_memalign(alignment, size);
  if (p == nullptr) return ENOMEM;
  *out = p;
  return 0;
}
__attribute__((visibility("default"))) void* valloc(std::size_t size) {
  Count(size);
  return __libc_memalign(static_cast<std::size_t>(sysconf(_SC_PAGESIZE)), size);
}
__attribute__((visibility("default"))) void* pvalloc(std::size_t size) {
  Count(size);
  const std::size_t page = static_cast<std::size_t>(sysconf(_SC_PAGESIZE));
  return __libc_memalign(page, (size + page - 1) / page * page);
}

}  // extern "C"
