// The measuring instruments of `teleop bench`: the loop statistics
// (rt/include/teleop/rt/loop_stats.hpp), the heap-allocation counter
// (bench/alloc_counter/alloc_counter.cpp, LD_PRELOAD), master_node
// --stats-json and raw_pingpong. Checks that they count what they must; no benchmark figure is a
// pass condition.
#include "process.hpp"

#include <teleop/rt/loop_stats.hpp>

#include <gtest/gtest.h>
#include <unistd.h>
#include <nlohmann/json.hpp>

#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace teleop::testing {
namespace {

using nlohmann::json;

std::string BenchDir() { return TELEOP_TEST_BENCH_DIR; }

json ReadJson(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return json::parse(ss.str());
}

TEST(LatencyRecorder, NearestRankPercentilesOfOneToThousand) {
  bench::LatencyRecorder r;
  r.Reserve(1000);
  for (int i = 1000; i >= 1; --i) r.Add(i);  // Order must not matter.
  const bench::LatencySummary s = r.Summarise();
  EXPECT_EQ(s.count, 1000u);
  EXPECT_EQ(s.min, 1);
  EXPECT_EQ(s.p50, 500);
  EXPECT_EQ(s.p90, 900);
  EXPECT_EQ(s.p99, 990);
  EXPECT_EQ(s.p999, 999);
  EXPECT_EQ(s.max, 1000);
  EXPECT_DOUBLE_EQ(s.mean, 500.5);
}

TEST(LatencyRecorder, BeyondCapacityCountsAndKeepsTheMax) {
  bench::LatencyRecorder r;
  r.Reserve(4);
  for (int v : {5, 1, 3, 2, 100, 7}) r.Add(v);
  const bench::LatencySummary s = r.Summarise();
  EXPECT_EQ(s.count, 6u);
  EXPECT_EQ(s.kept, 4u);
  EXPECT_EQ(s.p50, 2);    // Of the kept {5, 1, 3, 2}.
  EXPECT_EQ(s.max, 100);  // Over all.
  bench::LatencyRecorder empty;
  EXPECT_EQ(empty.Summarise().count, 0u);
}

TEST(RoundTripTracker, MatchesBySequenceAndCountsLosses) {
  bench::RoundTripTracker t;
  t.Reserve(100);
  t.OnPublish(1, 1000, false);  // Warm-up: answered but not measured.
  EXPECT_FALSE(t.OnAnswer(1, 1500));
  for (std::uint64_t seq = 2; seq <= 11; ++seq)
    t.OnPublish(seq, static_cast<std::int64_t>(seq) * 1000, true);
  // Answers out of order, one twice, two never.
  EXPECT_TRUE(t.OnAnswer(5, 5000 + 300));
  EXPECT_TRUE(t.OnAnswer(2, 2000 + 100));
  EXPECT_FALSE(t.OnAnswer(2, 2000 + 900));  // Duplicate.
  for (std::uint64_t seq : {3, 4, 6, 7, 8, 9})
    EXPECT_TRUE(t.OnAnswer(seq, static_cast<std::int64_t>(seq) * 1000 + 200));
  EXPECT_FALSE(t.OnAnswer(42, 0));  // Never published.
  t.Finish();
  EXPECT_EQ(t.measured(), 10u);
  EXPECT_EQ(t.lost(), 2u);  // 10 and 11.
  EXPECT_EQ(t.duplicates(), 1u);
  const bench::LatencySummary s = t.round_trips().Summarise();
  EXPECT_EQ(s.count, 8u);
  EXPECT_EQ(s.min, 100);
  EXPECT_EQ(s.max, 300);
}

TEST(RoundTripTracker, AnAnswerOlderThanTheRingIsLost) {
  bench::RoundTripTracker t;
  t.Reserve(10);
  const std::uint64_t n = bench::RoundTripTracker::kRing + 1;
  for (std::uint64_t seq = 1; seq <= n; ++seq) t.OnPublish(seq, 0, true);
  EXPECT_EQ(t.lost(), 1u);          // Seq 1 was overwritten unanswered.
  EXPECT_FALSE(t.OnAnswer(1, 10));  // Too late to match.
  for (std::uint64_t seq = 2; seq <= n; ++seq) EXPECT_TRUE(t.OnAnswer(seq, 10));
  t.Finish();
  EXPECT_EQ(t.lost(), 1u);
}

TEST(WakeupTracker, CountsCyclesThatMissedTheirPeriod) {
  bench::WakeupTracker w;
  w.Reserve(8);
  const std::int64_t period = 1'000'000;
  for (std::int64_t lateness : {0LL, 50'000LL, 999'999LL, 1'000'000LL, 2'500'000LL})
    w.Add(lateness, period);
  EXPECT_EQ(w.late_cycles(), 2u);
  EXPECT_EQ(w.missed_periods(), 3u);  // 1 + 2.
  EXPECT_EQ(w.lateness().Summarise().max, 2'500'000);
}

TEST(AllocCounter, CountsEveryAllocationExactlyAndNothingElse) {
  const std::string dir = "/tmp/teleop_bench_test_" + std::to_string(getpid());
  ASSERT_TRUE(std::filesystem::create_directories(dir) || std::filesystem::is_directory(dir));
  const std::string log = dir + "/probe.log";
  {
    setenv("LD_PRELOAD", (BenchDir() + "/libteleop_alloc_counter.so").c_str(), 1);
    setenv("TELEOP_ALLOC_COUNTER_DIR", dir.c_str(), 1);
    Process probe(BenchDir() + "/alloc_counter_probe", {}, log);
    unsetenv("LD_PRELOAD");
    unsetenv("TELEOP_ALLOC_COUNTER_DIR");
    ASSERT_TRUE(probe.Wait(30.0));
    EXPECT_EQ(probe.ExitCode(), 0) << probe.Log();
  }
  {
    // Without the shim the probe sees no counter (the weak symbol is null): exit 3.
    Process probe(BenchDir() + "/alloc_counter_probe", {}, log + ".bare");
    ASSERT_TRUE(probe.Wait(30.0));
    EXPECT_EQ(probe.ExitCode(), 3) << probe.Log();
  }
}

std::string Config(const std::string& name_space, int domain) {
  return "dds: {domain: " + std::to_string(domain) + ", namespace: " + name_space + "}\n";
}

TEST(MasterStats, WritesTheMeasuredCyclesAndConsistentCounts) {
  const int domain = 20 + static_cast<int>(getpid() % 200);
  const std::string ns = "bst" + std::to_string(getpid());
  const std::string config = WriteTempFile("bench_stats.yaml", Config(ns, domain));
  const std::string stats = "/tmp/teleop_it_" + std::to_string(getpid()) + "_stats.json";
  std::remove(stats.c_str());
  const std::string prefix = "/tmp/teleop_it_" + std::to_string(getpid());
  Process proxy(BinDir() + "/proxy_node", {"--config", config, "--duration", "30"},
                prefix + "_bst_proxy.log");
  setenv("LD_PRELOAD", (BenchDir() + "/libteleop_alloc_counter.so").c_str(), 1);
  Process master(BinDir() + "/master_node",
                 {"--config", config, "--stats-json", stats, "--stats-cycles", "1500",
                  "--stats-warmup", "200", "--duration", "30"},
                 prefix + "_bst_master.log");
  unsetenv("LD_PRELOAD");
  ASSERT_TRUE(master.Wait(35.0)) << master.Log();
  EXPECT_EQ(master.ExitCode(), 0) << master.Log();
  proxy.Signal(SIGINT);
  proxy.Wait(5.0);
  CleanSharedMemory();
  const json j = ReadJson(stats);
  EXPECT_EQ(j["program"], "master_node");
  EXPECT_TRUE(j["complete"].get<bool>());
  EXPECT_EQ(j["cycles"].get<int>(), 1500);
  EXPECT_EQ(j["measured_samples"].get<int>(), 1500);
  EXPECT_EQ(j["round_trip"]["count"].get<int>() + j["lost_samples"].get<int>(), 1500);
  EXPECT_GT(j["round_trip"]["count"].get<int>(), 0);
  EXPECT_EQ(j["wakeup_lateness"]["count"].get<int>(), 1500);
  const json& rt = j["round_trip"];
  EXPECT_GT(rt["min_ns"].get<long long>(), 0);
  EXPECT_LE(rt["min_ns"].get<long long>(), rt["p50_ns"].get<long long>());
  EXPECT_LE(rt["p50_ns"].get<long long>(), rt["p90_ns"].get<long long>());
  EXPECT_LE(rt["p90_ns"].get<long long>(), rt["p99_ns"].get<long long>());
  EXPECT_LE(rt["p99_ns"].get<long long>(), rt["p999_ns"].get<long long>());
  EXPECT_LE(rt["p999_ns"].get<long long>(), rt["max_ns"].get<long long>());
  EXPECT_GE(j["loop_allocations"].get<long long>(), 0);  // Counted (the shim was preloaded).
  EXPECT_GT(j["loop_cpu_ns"].get<long long>(), 0);
}

TEST(MasterStats, RejectsBadStatsOptions) {
  for (const std::vector<std::string>& args : {std::vector<std::string>{"--stats-cycles", "0"},
                                               {"--stats-cycles", "x"},
                                               {"--stats-json"},
                                               {"--stats-warmup", "-1"}}) {
    Process master(BinDir() + "/master_node", args,
                   "/tmp/teleop_it_" + std::to_string(getpid()) + "_bad.log");
    ASSERT_TRUE(master.Wait(10.0));
    EXPECT_EQ(master.ExitCode(), 2) << args[0] << ": " << master.Log();
  }
}

TEST(RawPingPong, MeasuresTheRequestedCyclesOverUdp) {
  const std::string ns = "rpp" + std::to_string(getpid());
  const std::string domain = std::to_string(20 + getpid() % 200);
  const std::string stats = "/tmp/teleop_it_" + std::to_string(getpid()) + "_raw.json";
  const std::string prefix = "/tmp/teleop_it_" + std::to_string(getpid());
  Process pong(BenchDir() + "/raw_pingpong",
               {"--role", "pong", "--udp-only", "-d", domain, "-n", ns, "--duration", "30"},
               prefix + "_pong.log");
  Process ping(BenchDir() + "/raw_pingpong",
               {"--role", "ping", "--udp-only", "-d", domain, "-n", ns, "--cycles", "1000",
                "--warmup", "100", "--stats-json", stats, "--duration", "30"},
               prefix + "_ping.log");
  ASSERT_TRUE(ping.Wait(35.0));
  EXPECT_EQ(ping.ExitCode(), 0) << ping.Log();
  pong.Signal(SIGINT);
  EXPECT_TRUE(pong.Wait(5.0));
  EXPECT_EQ(pong.ExitCode(), 0) << pong.Log();
  const json j = ReadJson(stats);
  EXPECT_EQ(j["program"], "raw_pingpong");
  EXPECT_EQ(j["cycles"].get<int>(), 1000);
  EXPECT_EQ(j["round_trip"]["count"].get<int>() + j["lost_samples"].get<int>(), 1000);
  EXPECT_GT(j["round_trip"]["count"].get<int>(), 0);
}

}  // namespace
}  // namespace teleop::testing
