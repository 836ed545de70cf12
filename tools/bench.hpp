#pragma once
// `teleop bench` (docs/benchmarks.md), in three parts: bench_command.cpp runs the sections and
// registers the subcommand; bench_runs.cpp starts and measures the processes of one run;
// bench_report.cpp turns runs into spreads, goals and bench.md.

#include <nlohmann/json.hpp>

#include <filesystem>
#include <limits>
#include <memory>
#include <ostream>
#include <string>
#include <vector>

namespace teleop::tools::benchmarks {

namespace fs = std::filesystem;
using nlohmann::json;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// What one `teleop bench` invocation runs, and where it writes.
struct Settings {
  bool quick = false;
  fs::path out;
  fs::path raw;  // out/raw
  std::string bench_dir = TELEOP_BENCH_DIR;
  std::string bin_dir = TELEOP_BIN_DIR;
  std::string config_dir = TELEOP_CONFIG_DIR;
  int core_repetitions = 0;
  double core_min_time = 0.0;
  int dds_repetitions = 0;
  unsigned cycles = 0;       // Round-trip cycles per run.
  unsigned load_cycles = 0;  // Cycles of the loaded / bare regularity runs.
  unsigned scaling_cycles = 0;
  std::vector<std::string> sections;
  int domain = 0;
  int run_counter = 0;
  bool Has(const std::string& s) const;
};

/// One distributed run.
struct RunSpec {
  // nodes | raw | link | hosts | datagram (hosts + the relay) | setup (one setup_node)
  std::string kind = "nodes";
  bool udp_only = false;
  bool load = false;
  int slaves = 0;
  unsigned cycles = 10000;
  std::string keystore;    // nodes only; non-empty: every node runs with --secure keystore.
  bool realtime = false;   // Every process with --realtime (docs/realtime.md).
  bool observers = false;  // nodes only: `teleop view` + a client and `teleop record --mcap` too.
};

/// A goal of docs/benchmarks.md and the value measured.
struct Goal {
  std::string what;
  double value;
  std::string comparison;  // "<=" or ">="
  double limit;
  std::string unit;
};

// bench_runs.cpp: processes.
double NowS();
std::string ReadText(const fs::path& path);
std::string LoadAverage();
/// build/bench/NAME (Google Benchmark) with JSON output: medians, stddev of each benchmark.
json RunGoogleBenchmark(const Settings& s, const std::string& name);
/// config/demo.yaml's text with the `dds` section replaced (domain, namespace, transport) and
/// `slaves` slaves with ids 1..slaves (none: the text's own); validated by LoadConfigText.
std::string BenchConfigYaml(const std::string& base_yaml, const std::string& origin, int domain,
                            const std::string& name_space, bool udp_only, int slaves);
/// One measured run: (master_node + proxy_node [+ slaves]) or (raw ping + pong).
json RunLoop(Settings& s, const RunSpec& spec);
/// The runs of `a` and of `b`, s.dds_repetitions of each, alternating (the order flipped every
/// repetition, so that a drift of the machine favours neither side).
struct RunPairs {
  std::vector<json> a, b;
};
RunPairs RunAlternating(Settings& s, const RunSpec& a, const RunSpec& b);
/// Why `--realtime` nodes would run at SCHED_OTHER here (the loops' default SCHED_FIFO priority
/// refused), or "" when it is granted.
std::string WhyRealtimeRefused();
/// build/bench/bare_loop, with or without a busy-loop process (and --realtime).
json RunBareLoop(Settings& s, bool with_load, bool realtime = false);
/// `teleop launch` on two emulated hosts, the master's clock +1000 s: the clock offset
/// estimate's error (its report) over an idle link.
json HostsOffsetRun(Settings& s);
/// False (and why) when slave_node is missing or has no --slave-id.
bool SlavesReady(const Settings& s, std::string& why);

// bench_delay.cpp: the delay sweep over DDS through link_node (docs/passivity.md).
json RunDelaySweepOverDds(Settings& s, std::vector<Goal>& goals);
// bench_observers.cpp: `teleop view` (with a connected Foxglove client) and `teleop record
// --mcap` beside a run, and the section comparing the round trip with and without them.
struct Observers;
std::shared_ptr<Observers> StartObservers(Settings& s, const std::string& tag,
                                          const fs::path& config);
/// Stops them; the client's and the recorder's counts.
json StopObservers(Observers& observers);
json RunObserversSection(Settings& s, std::vector<Goal>& goals);
void WriteObserversMarkdown(std::ostream& md, const json& doc);
// bench_security.cpp: secure vs insecure, at normal priority and at --realtime; into
// doc["security"] and doc["raw_runs"]["security"].
void RunSecuritySection(Settings& s, json& doc, std::vector<Goal>& goals);

// bench_report.cpp: statistics and the report.
/// Median, min and max of the finite values.
json Spread(std::vector<double> v);
/// The number at a JSON pointer, NaN if absent.
double Num(const json& j, const std::string& pointer);
/// Spread of `pointer` over the runs.
json SpreadOf(const std::vector<json>& runs, const std::string& pointer, double scale = 1.0);
/// Summary of runs of one kind: spreads of the round trip and lateness percentiles, losses.
json SummariseRuns(const std::vector<json>& runs);
/// Ratio ours / raw of a percentile, paired by repetition.
json Ratio(const std::vector<json>& ours, const std::vector<json>& raw, const std::string& p);
/// {a_name: SummariseRuns(a), b_name: SummariseRuns(b), ratio: {p50, p99} of b over a}.
json ComparePairs(const RunPairs& runs, const std::string& a_name, const std::string& b_name);
std::string Fmt(const json& v, int precision = 1);
/// Lines of the node log `log` holding `needle` whose stamp ("[HH:MM:SS.mmm]", the nodes' log
/// format) is before the first line of `until` holding `until_needle`: e.g. a slave's proxy
/// losses before its master ended the measurement (the loss the master's own exit causes after
/// it is not a loss of the run). -1 when `until` has no such line; unstamped lines not counted.
/// A run across midnight is not handled.
long long CountLoggedBefore(const std::string& log, const std::string& needle,
                            const std::string& until, const std::string& until_needle);
json GoalsJson(const std::vector<Goal>& goals);
void WriteMarkdown(const fs::path& path, const json& doc);

// bench_realtime.cpp: issue 17's sections (docs/benchmarks.md "Real-time quality and scale").
/// The sections "realtime", "slaves16", "setups" when asked for: their figures in doc["realtime"],
/// their goals (ratios measured in the same run) appended to `goals` and printed with PASS/MISS.
void RunRealtimeSections(Settings& s, json& doc, std::vector<Goal>& goals);
/// The state of the machine now: load average and the two reference rows of engine_bench
/// (exp + sin, 16 multiply-adds) with the state they tell ("fast" / "slow").
json MachineState(const Settings& s);
/// Appends the sections' tables to bench.md.
void AppendRealtimeMarkdown(const fs::path& path, const json& doc);

}  // namespace teleop::tools::benchmarks
