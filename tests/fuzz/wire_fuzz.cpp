// Seeded random-payload fuzzer of the seven wire types (issue 11, item 1): mutations of valid
// serialised samples (wire_harness.cpp) fed through what the receiving node does with them. Every
// payload must come out rejected and counted, or accepted and valid; anything else is printed
// with its bytes and fails the run. Debian's clang/libFuzzer is not on the build machines, hence
// a plain executable.
//
//   wire_fuzz [--seconds S] [--seed N] [--type NAME]
//
// S seconds per type (default 2: the ctest run, ~15 s in all); `--seconds 60` is the long run
// (docs/safety.md). The payloads are a function of the seed; how many are tried depends on the
// machine's speed.
#include "wire_harness.hpp"

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

int main(int argc, char** argv) {
  using namespace teleop::fuzz;
  double seconds = 2.0;
  std::uint64_t seed = 1;
  std::string only;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    const bool has_value = i + 1 < argc;
    if (arg == "--seconds" && has_value) {
      char* end = nullptr;
      seconds = std::strtod(argv[++i], &end);
      if (*end != '\0' || !(seconds > 0.0 && seconds <= 86400.0)) {
        std::fprintf(stderr, "--seconds: expected a number in (0, 86400], found '%s'\n", argv[i]);
        return 2;
      }
    } else if (arg == "--seed" && has_value) {
      seed = std::strtoull(argv[++i], nullptr, 10);
    } else if (arg == "--type" && has_value) {
      only = argv[++i];
    } else {
      std::fprintf(stderr,
                   "usage: wire_fuzz [--seconds S (per type, default 2)] [--seed N (default 1)] "
                   "[--type ForceCommand|MasterState|ProxyState|SlaveState|SlaveCommand|"
                   "FixtureCommand|Trajectory]\nunknown or incomplete argument '%s'\n",
                   arg.c_str());
      return 2;
    }
  }

  int failures = 0, types = 0, failed_types = 0;
  for (const auto& target : MakeTargets()) {
    if (!only.empty() && only != target->name()) continue;
    ++types;
    std::uint64_t counts[4] = {0, 0, 0, 0};
    int shown = 0;
    const int failures_before = failures;
    auto report = [&](const Bytes& payload, const Result& r, const char* what) {
      ++failures;
      if (shown++ < 5) {
        std::printf("VIOLATION %s (%s): %s\n  payload: %s\n", target->name(), what,
                    r.problem.c_str(), Hex(payload).c_str());
      }
    };
    // The seeds must be accepted, the known bad payloads refused and counted.
    std::vector<Bytes> pool = target->Seeds();
    for (const Bytes& s : pool) {
      const Result r = target->Feed(s);
      if (r.outcome != Outcome::kAccepted) report(s, r, "seed not accepted");
    }
    for (const Bytes& b : KnownBadPayloads(*target)) {
      const Result r = target->Feed(b);
      if (r.outcome != Outcome::kMalformed && r.outcome != Outcome::kRejected) {
        report(b, r, "known bad payload not refused");
      }
    }
    Mutator mutator(seed * 1000003u + static_cast<std::uint64_t>(types));
    const auto start = std::chrono::steady_clock::now();
    const auto until = start + std::chrono::duration<double>(seconds);
    double slowest_ms = 0.0;
    std::uint64_t n = 0;
    const std::size_t seeds = pool.size();
    std::uint64_t pick = 0;
    while (true) {
      if ((n & 63) == 0 && std::chrono::steady_clock::now() >= until) break;
      // Mostly from the seeds, sometimes from an accepted mutant (stacked mutations).
      pick = pick * 6364136223846793005ull + 1442695040888963407ull;
      const std::size_t from =
          (pick >> 33) % 4 == 0 ? (pick >> 40) % pool.size() : (pick >> 40) % seeds;
      const Bytes payload = mutator.Mutate(pool[from]);
      const auto t0 = std::chrono::steady_clock::now();
      const Result r = target->Feed(payload);
      const double ms =
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
      if (ms > slowest_ms) slowest_ms = ms;
      ++counts[static_cast<int>(r.outcome)];
      if (r.outcome == Outcome::kViolation) report(payload, r, "mutant");
      if (r.outcome == Outcome::kAccepted && pool.size() < seeds + 256) pool.push_back(payload);
      ++n;
    }
    const double elapsed =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::printf(
        "%-15s %9llu payloads in %.1f s: %9llu malformed (counted), %8llu rejected by the "
        "node, %8llu accepted and valid, %llu violations; slowest %.2f ms\n",
        target->name(), static_cast<unsigned long long>(n), elapsed,
        static_cast<unsigned long long>(counts[0]), static_cast<unsigned long long>(counts[1]),
        static_cast<unsigned long long>(counts[2]), static_cast<unsigned long long>(counts[3]),
        slowest_ms);
    std::fflush(stdout);
    if (failures != failures_before) ++failed_types;
  }
  if (types == 0) {
    std::fprintf(stderr, "--type %s: no such wire type\n", only.c_str());
    return 2;
  }
  std::printf("%d passed, %d failed\n", types - failed_types, failed_types);
  return failures == 0 ? 0 : 1;
}
