// build/bench/alloc_counter_probe: proves that libteleop_alloc_counter.so counts what it must.
// Run with LD_PRELOAD=build/bench/libteleop_alloc_counter.so (and TELEOP_ALLOC_COUNTER_DIR for
// the shared-file view). Makes a known number of allocations of every kind and checks the
// counts exactly; exit 0 when all agree, 1 when one does not, 3 when the shim is not loaded.
#include <teleop/bench/alloc_counter.hpp>

#include <fcntl.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <memory>
#include <new>
#include <string>
#include <thread>
#include <vector>

extern "C" unsigned long long teleop_alloc_thread_count() __attribute__((weak));

namespace {

/// Keeps the compiler from removing an allocation whose result is unused.
void Escape(void* p) { asm volatile("" : : "g"(p) : "memory"); }

int failures = 0;

/// Reads the shared counter file without allocating (open/read on a path built beforehand).
teleop::bench::AllocSnapshot ReadNoAlloc(const char* path) {
  teleop::bench::AllocSnapshot s;
  std::uint64_t raw[5] = {};
  const int fd = open(path, O_RDONLY | O_CLOEXEC);
  if (fd < 0) return s;
  const ssize_t n = read(fd, raw, sizeof(raw));
  close(fd);
  if (n != static_cast<ssize_t>(sizeof(raw)) || raw[0] != teleop::bench::AllocCounterFile::kMagic) {
    return s;
  }
  s.valid = true;
  s.total = raw[2];
  s.main_thread = raw[3];
  s.main_thread_bytes = raw[4];
  return s;
}

void Expect(const char* what, unsigned long long got, unsigned long long want) {
  std::printf("%-40s counted %llu expected %llu%s\n", what, got, want, got == want ? "" : "  FAIL");
  if (got != want) ++failures;
}

}  // namespace

int main() {
  if (teleop_alloc_thread_count == nullptr) {
    std::printf("alloc_counter_probe: the counter is not preloaded (LD_PRELOAD)\n");
    return 3;
  }
  const char* dir_env = std::getenv("TELEOP_ALLOC_COUNTER_DIR");
  const std::string dir = dir_env != nullptr ? dir_env : "";
  std::printf("\n");  // stdout's buffer is allocated here, before anything is measured.

  unsigned long long before = teleop_alloc_thread_count();
  for (int i = 0; i < 1000; ++i) {
    int* p = new int(i);
    Escape(p);
    delete p;
  }
  Expect("1000 x operator new", teleop_alloc_thread_count() - before, 1000);

  before = teleop_alloc_thread_count();
  for (int i = 0; i < 10; ++i) {
    void* a = std::malloc(32);
    Escape(a);
    void* b = std::calloc(4, 8);
    Escape(b);
    a = std::realloc(a, 4096);
    Escape(a);
    void* c = nullptr;
    if (posix_memalign(&c, 64, 128) != 0) ++failures;
    Escape(c);
    void* d = std::aligned_alloc(64, 256);
    Escape(d);
    auto* e = new (std::align_val_t(128)) double[4];
    Escape(e);
    operator delete[](e, std::align_val_t(128));
    std::free(d);
    std::free(c);
    std::free(b);
    std::free(a);
  }
  Expect("10 x (malloc calloc realloc memalign x3)", teleop_alloc_thread_count() - before, 60);

  before = teleop_alloc_thread_count();
  {
    std::vector<double> v(1000, 1.0);
    Escape(v.data());
    auto s = std::make_shared<std::vector<int>>(10);
    Escape(s.get());
  }
  Expect("vector + make_shared<vector>", teleop_alloc_thread_count() - before, 3);

  // A loop without allocation counts zero.
  before = teleop_alloc_thread_count();
  double x = 0.0;
  for (int i = 0; i < 1000000; ++i) {
    x += static_cast<double>(i) * 1e-9;
    Escape(&x);
  }
  Expect("arithmetic loop", teleop_alloc_thread_count() - before, 0);

  // Another thread's allocations are not this thread's, nor the main thread's in the file.
  const std::string path = dir + "/alloc." + std::to_string(getpid());
  const teleop::bench::AllocSnapshot file_before = ReadNoAlloc(path.c_str());
  before = teleop_alloc_thread_count();
  unsigned long long other = 0;
  std::thread worker([&] {
    const unsigned long long start = teleop_alloc_thread_count();
    for (int i = 0; i < 500; ++i) {
      int* p = new int(i);
      Escape(p);
      delete p;
    }
    other = teleop_alloc_thread_count() - start;
  });
  worker.join();
  const unsigned long long main_delta = teleop_alloc_thread_count() - before;
  Expect("500 x new in another thread (there)", other, 500);
  if (!dir.empty()) {
    const teleop::bench::AllocSnapshot file_after = ReadNoAlloc(path.c_str());
    if (!file_before.valid || !file_after.valid) {
      std::printf("counter file %s/alloc.%d missing or not live  FAIL\n", dir.c_str(), getpid());
      ++failures;
    } else {
      // The main thread allocated only for std::thread's state (main_delta), nothing else.
      Expect("file: main thread during the worker",
             file_after.main_thread - file_before.main_thread, main_delta);
      const bool total_ok = file_after.total - file_before.total >= 500 + main_delta;
      std::printf("%-40s counted %llu expected >= %llu%s\n", "file: all threads",
                  static_cast<unsigned long long>(file_after.total - file_before.total),
                  500 + main_delta, total_ok ? "" : "  FAIL");
      if (!total_ok) ++failures;
    }
  }
  std::printf("%s\n", failures == 0 ? "alloc counter: OK" : "alloc counter: FAILED");
  return failures == 0 ? 0 : 1;
}
