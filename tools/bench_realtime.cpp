// `teleop bench`, issue 17's sections (bench.hpp, docs/benchmarks.md "Real-time quality and
// scale"): every goal a ratio of two figures measured in the same run, printed PASS/MISS with the
// state of the machine (load average and engine_bench's reference rows) before and after.
// Over 500 lines: four sections of one issue that share its run helpers and goal rules.
//   realtime  1 kHz regularity of master_node vs bare_loop, idle and under a busy loop, with and
//             without the real-time options (--realtime); the round trip of the nodes vs raw Fast
//             DDS with the options on, its per-stage breakdown, the proxy's CPU vs raw pong's;
//   slaves16  round-trip p99 with 1, 2, 4, 8, 16 slaves on one proxy, the growth per slave fitted
//             per repetition (its spread says whether it is separated from noise);
//   setups    1, 2, 4, 8 complete setups (master + proxy + slave, each in its own DDS domain) at
//             1 kHz at once: missed periods, round-trip p99, stream rates, watchdog trips.
#include "bench.hpp"

#include <teleop/rt/process.hpp>

#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <memory>
#include <sstream>
#include <thread>

namespace teleop::tools::benchmarks {

namespace {

using Child = rt::ChildProcess;

/// Above this exp + sin time the machine is in its slow state (docs/benchmarks.md "The
/// machine's two states": fast 11.8-12.2 ns, slow 15.4-15.6 ns).
constexpr double kSlowLibmNs = 13.8;

std::string Pass(const Goal& g) {
  if (!std::isfinite(g.value)) return "n/a";
  const bool met = g.comparison == "<=" ? g.value <= g.limit : g.value >= g.limit;
  return met ? "PASS" : "MISS";
}

void AddGoal(std::vector<Goal>& goals, json& printed, Goal g, const std::string& detail) {
  std::cout << "  goal: " << g.what << ": " << Fmt(json(g.value), 2) << " " << g.unit << " "
            << g.comparison << " " << Fmt(json(g.limit), 2) << " " << g.unit << " -> " << Pass(g)
            << (detail.empty() ? "" : " (" + detail + ")") << "\n";
  printed.push_back({{"goal", g.what},
                     {"value", std::isfinite(g.value) ? json(g.value) : json(nullptr)},
                     {"limit", g.comparison + " " + Fmt(json(g.limit), 2) + " " + g.unit},
                     {"result", Pass(g)},
                     {"detail", detail}});
  goals.push_back(std::move(g));
}

/// a / b for counts that may be zero: both zero is 1 (equal), b zero alone is +inf.
double CountRatio(double a, double b) {
  if (!std::isfinite(a) || !std::isfinite(b)) return kNaN;
  if (b <= 0.0) return a <= 0.0 ? 1.0 : std::numeric_limits<double>::infinity();
  return a / b;
}

/// Late cycles and missed periods per 10k cycles, per run.
double Per10k(const json& run, const char* key) {
  const double n = Num(run, "/stats/cycles");
  return n > 0 ? Num(run, std::string("/stats/") + key) * 1e4 / n : kNaN;
}
json Per10kSpread(const std::vector<json>& runs, const char* key) {
  std::vector<double> v;
  for (const json& r : runs) v.push_back(Per10k(r, key));
  return Spread(v);
}

/// The stage breakdown of runs (StageTracker in rt/loop_stats.hpp): median over runs of each
/// stage's p50 and p99, us.
json Stages(const std::vector<json>& runs) {
  json j = json::object();
  for (const char* stage : {"own_step", "out", "responder", "back", "pickup"}) {
    for (const char* p : {"p50", "p99"}) {
      j[stage][p] = SpreadOf(runs, std::string("/stats/stages/") + stage + "/" + p + "_ns", 1e-3);
    }
  }
  return j;
}

std::string FmtSpreadUs(const json& s, int precision = 0) {
  if (!s.is_object() || !s.value("median", json(nullptr)).is_number()) return "-";
  std::string t = Fmt(s["median"], precision);
  if (s.value("n", 0) > 1)
    t += " [" + Fmt(s["min"], precision) + "-" + Fmt(s["max"], precision) + "]";
  return t;
}

// ---- realtime ---------------------------------------------------------------------------------

json RunRealtimeRegularity(Settings& s, std::vector<Goal>& goals, json& printed) {
  std::cout << "real-time options: 1 kHz regularity, master_node vs bare loop\n";
  std::map<std::string, std::vector<json>> runs;  // "<who>_<load>_<rt>"
  for (int rep = 0; rep < s.dds_repetitions; ++rep) {
    for (bool rt : {true, false}) {
      for (bool load : {false, true}) {
        const std::string k = std::string(load ? "load" : "idle") + (rt ? "_rt" : "_off");
        runs["master_" + k].push_back(
            RunLoop(s, RunSpec{"nodes", true, load, 0, s.load_cycles, "", rt}));
        runs["bare_" + k].push_back(RunBareLoop(s, load, rt));
      }
    }
  }
  json out = json::object();
  for (auto& [key, v] : runs) {
    json r = SummariseRuns(v);
    r["late_cycles_per_10k"] = Per10kSpread(v, "late_cycles");
    r["missed_periods_per_10k"] = Per10kSpread(v, "missed_periods");
    out[key] = r;
  }
  for (const char* load : {"idle", "load"}) {
    const std::string m = std::string("master_") + load + "_rt";
    const std::string b = std::string("bare_") + load + "_rt";
    const std::string what = std::string(load) == "idle" ? "idle" : "under a busy loop";
    const double late = CountRatio(Num(out[m], "/late_cycles_per_10k/median"),
                                   Num(out[b], "/late_cycles_per_10k/median"));
    const double p999 = Num(out[m], "/wakeup_lateness_us/p999/median") /
                        Num(out[b], "/wakeup_lateness_us/p999/median");
    AddGoal(goals, printed,
            {"master_node / bare loop, late >= 1 period per 10k, " + what + ", real-time on", late,
             "<=", 1.5, "x"},
            Fmt(out[m]["late_cycles_per_10k"]["median"], 1) + " vs " +
                Fmt(out[b]["late_cycles_per_10k"]["median"], 1) + " per 10k");
    AddGoal(goals, printed,
            {"master_node / bare loop, p99.9 lateness, " + what + ", real-time on", p999, "<=", 1.5,
             "x"},
            Fmt(out[m]["wakeup_lateness_us"]["p999"]["median"], 0) + " vs " +
                Fmt(out[b]["wakeup_lateness_us"]["p999"]["median"], 0) + " us");
  }
  out["raw_runs"] = runs;
  return out;
}

json RunRealtimeRoundTrip(Settings& s, std::vector<Goal>& goals, json& printed) {
  std::cout << "real-time options: round trip nodes vs raw Fast DDS (UDP only), stage breakdown\n";
  std::map<std::string, std::vector<json>> runs;
  for (int rep = 0; rep < s.dds_repetitions; ++rep) {
    for (bool rt : {true, false}) {
      RunSpec a{"nodes", true, false, 0, s.cycles, "", rt};
      RunSpec b{"raw", true, false, 0, s.cycles, "", rt};
      if (rep % 2 == 1) std::swap(a, b);
      for (const RunSpec& spec : {a, b}) {
        runs[spec.kind + (rt ? "_rt" : "_off")].push_back(RunLoop(s, spec));
      }
    }
  }
  json out = json::object();
  for (auto& [key, v] : runs) {
    json r = SummariseRuns(v);
    r["stages_us"] = Stages(v);
    out[key] = r;
  }
  for (const char* rt : {"_rt", "_off"}) {
    const std::string n = std::string("nodes") + rt, r = std::string("raw") + rt;
    out["ratio" + std::string(rt)]["p50"] = Ratio(runs[n], runs[r], "p50");
    out["ratio" + std::string(rt)]["p99"] = Ratio(runs[n], runs[r], "p99");
  }
  AddGoal(goals, printed,
          {"round trip / raw Fast DDS at p50, UDP only, real-time on",
           Num(out, "/ratio_rt/p50/median"), "<=", 1.1, "x"},
          Fmt(out["nodes_rt"]["round_trip_us"]["p50"]["median"], 0) + " vs " +
              Fmt(out["raw_rt"]["round_trip_us"]["p50"]["median"], 0) + " us");
  AddGoal(goals, printed,
          {"round trip / raw Fast DDS at p99, UDP only, real-time on",
           Num(out, "/ratio_rt/p99/median"), "<=", 1.5, "x"},
          Fmt(out["nodes_rt"]["round_trip_us"]["p99"]["median"], 0) + " vs " +
              Fmt(out["raw_rt"]["round_trip_us"]["p99"]["median"], 0) + " us");
  const double proxy = Num(out, "/nodes_rt/responder_cpu_ns_per_cycle/median");
  const double pong = Num(out, "/raw_rt/responder_cpu_ns_per_cycle/median");
  AddGoal(goals, printed,
          {"proxy_node CPU per cycle / raw pong, one slave, real-time on", proxy / pong, "<=", 1.2,
           "x"},
          Fmt(json(proxy / 1e3), 1) + " vs " + Fmt(json(pong / 1e3), 1) + " us");
  out["raw_runs"] = runs;
  return out;
}

// ---- slaves16 ---------------------------------------------------------------------------------

/// Growth per added slave, %: exp of the least-squares slope of ln(p99) over the slave count.
double GrowthPerSlave(const std::vector<std::pair<double, double>>& n_p99) {
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  int m = 0;
  for (const auto& [n, p] : n_p99) {
    if (!(p > 0) || !std::isfinite(p)) continue;
    const double y = std::log(p);
    sx += n;
    sy += y;
    sxx += n * n;
    sxy += n * y;
    ++m;
  }
  if (m < 2) return kNaN;
  const double slope = (m * sxy - sx * sy) / (m * sxx - sx * sx);
  return 100.0 * (std::exp(slope) - 1.0);
}

/// 1, 2, 4, 8, 16 slaves of one kind of run ("nodes": a slave_node process each; "setup": all in
/// one setup_node), the order reversed every repetition; the growth per slave fitted per
/// repetition.
json RunSlaveCounts(Settings& s, const std::string& kind) {
  const std::vector<int> counts = {1, 2, 4, 8, 16};
  json out;
  std::vector<double> growth;
  json per_count = json::array();
  std::map<int, std::vector<json>> by_count;
  for (int rep = 0; rep < s.dds_repetitions; ++rep) {
    std::vector<std::pair<double, double>> points;
    // Alternate the order so that a drift of the machine does not look like growth.
    std::vector<int> order = counts;
    if (rep % 2 == 1) std::reverse(order.begin(), order.end());
    for (int n : order) {
      json run = RunLoop(s, RunSpec{kind, true, false, n, s.scaling_cycles, "", true});
      points.push_back({static_cast<double>(n), Num(run, "/stats/round_trip/p99_ns")});
      by_count[n].push_back(run);
    }
    growth.push_back(GrowthPerSlave(points));
  }
  for (int n : counts) {
    json summary = SummariseRuns(by_count[n]);
    per_count.push_back({{"slaves", n}, {"summary", summary}});
  }
  out["per_count"] = per_count;
  out["growth_per_slave_percent"] = Spread(growth);
  out["raw_runs"] = by_count;
  const json g = out["growth_per_slave_percent"];
  out["separated_from_noise"] = g.value("n", 0) > 1 && Num(g, "/min") > 0.0 && Num(g, "/max") > 0.0;
  return out;
}

json RunSlaves16(Settings& s, std::vector<Goal>& goals, json& printed) {
  std::cout << "round-trip p99 with 1..16 slaves, " << s.dds_repetitions << " repetition(s)\n";
  std::string why;
  if (!SlavesReady(s, why)) return {{"missing", why}};
  json out = RunSlaveCounts(s, "nodes");
  auto add = [&](const json& o, const std::string& what) {
    const json& g = o["growth_per_slave_percent"];
    AddGoal(goals, printed,
            {"round-trip p99 growth per added slave (1 -> 16, fit per repetition), " + what,
             Num(g, "/median"), "<=", 3.0, "%"},
            "spread " + FmtSpreadUs(g, 1) + " % over " + std::to_string(g.value("n", 0)) +
                " repetition(s)" +
                (o.value("separated_from_noise", false) ? ", every repetition grows" : ""));
  };
  add(out, "a slave_node process per slave");
  if (fs::exists(fs::path(s.bin_dir) / "setup_node")) {
    std::cout << "  the same with the proxy and its slaves in one setup_node:\n";
    out["one_process"] = RunSlaveCounts(s, "setup");
    add(out["one_process"], "all in one setup_node");
  }
  return out;
}

// ---- setups -----------------------------------------------------------------------------------

/// The last "NAME N" number in a log, -1 when absent.
long long LastNumberAfter(const std::string& text, const std::string& name) {
  const std::size_t at = text.rfind(name);
  if (at == std::string::npos) return -1;
  return std::atoll(text.c_str() + at + name.size());
}

/// `one_process`: each setup is one setup_node (master, proxy and slave in one process, joined
/// in-process); otherwise three processes, master_node + proxy_node + slave_node.
json RunSetupsOnce(Settings& s, int count, bool one_process) {
  const unsigned cycles = s.scaling_cycles;
  const double expected_s = cycles / 1000.0;
  const double timeout_s = 25.0 + 2.0 * expected_s;
  std::ostringstream timeout;
  timeout << timeout_s;
  const int run = ++s.run_counter;
  const fs::path demo = fs::path(s.config_dir) / "demo.yaml";
  const std::string base = ReadText(demo);
  std::cout << "  setups_" << count << "_" << run << ": " << count
            << (one_process ? " x setup_node" : " x (master_node + proxy_node + slave_node)")
            << ", " << cycles << " cycles..." << std::flush;
  const double t0 = NowS();
  struct Setup {
    std::unique_ptr<Child> master, proxy, slave;
    fs::path stats, master_log, slave_log;
  };
  std::vector<Setup> setups(static_cast<std::size_t>(count));
  for (int i = 0; i < count; ++i) {
    Setup& u = setups[static_cast<std::size_t>(i)];
    // Its own DDS domain per setup (no discovery between them), in [150, 229].
    const int domain = 150 + (s.domain - 150 + 1 + i) % 80;
    const std::string tag = std::string(one_process ? "setups_one_process" : "setups") +
                            std::to_string(count) + "_" + std::to_string(run) + "_" +
                            std::to_string(i + 1);
    const fs::path config = s.raw / (tag + ".yaml");
    std::ofstream(config) << BenchConfigYaml(base, demo.string(), domain,
                                             "bench_setup_" + std::to_string(i + 1), true, 1);
    const std::vector<std::string> common = {"--config", config.string(), "--log-level", "info",
                                             "--realtime"};
    u.stats = s.raw / (tag + ".json");
    u.master_log = s.raw / (tag + "_master.log");
    u.slave_log = s.raw / (tag + "_slave.log");
    fs::remove(u.stats);
    std::vector<std::string> master = common;
    master.insert(master.end(), {"--stats-json", u.stats.string(), "--stats-cycles",
                                 std::to_string(cycles), "--duration", timeout.str()});
    if (one_process) {
      // One log: the master's and the slave's lines, each named by its node.
      u.slave_log = u.master_log;
      u.master = std::make_unique<Child>(s.bin_dir + "/setup_node", master, u.master_log);
      continue;
    }
    std::vector<std::string> slave = common;
    slave.insert(slave.end(), {"--slave-id", "1", "--duration", timeout.str()});
    std::vector<std::string> proxy = common;
    proxy.insert(proxy.end(), {"--duration", timeout.str()});
    u.proxy =
        std::make_unique<Child>(s.bin_dir + "/proxy_node", proxy, s.raw / (tag + "_proxy.log"));
    u.slave = std::make_unique<Child>(s.bin_dir + "/slave_node", slave, u.slave_log);
    u.master = std::make_unique<Child>(s.bin_dir + "/master_node", master, u.master_log);
  }
  // A bare 1 kHz timer alongside (bare_loop at the loops' priority), as long as the masters run:
  // what the machine itself holds meanwhile. A count that fails while the bare timer also falls
  // below 990 Hz or misses as many periods failed on the machine, not only on our code.
  const fs::path bare_stats = s.raw / ("setups_bare_" + std::to_string(run) + ".json");
  fs::remove(bare_stats);
  Child bare(s.bench_dir + "/bare_loop",
             {"--cycles", std::to_string(cycles + 1000), "--stats-json", bare_stats.string(),
              "--realtime"},
             s.raw / ("setups_bare_" + std::to_string(run) + ".log"), {});
  for (Setup& u : setups) u.master->Wait(timeout_s + 5.0 - (NowS() - t0));
  if (!bare.Wait(std::max(1.0, timeout_s + 5.0 - (NowS() - t0)))) bare.Stop(SIGINT, 3.0);
  double bare_hz = kNaN, bare_missed = kNaN;
  if (fs::exists(bare_stats)) {
    const json b = json::parse(ReadText(bare_stats));
    const double wall_s = Num(b, "/wall_ns") * 1e-9, n = Num(b, "/cycles");
    bare_hz = wall_s > 0 ? n / wall_s : kNaN;
    bare_missed = n > 0 ? Num(b, "/missed_periods") * 1e4 / n : kNaN;
  }
  for (Setup& u : setups) {
    if (u.master->Running()) u.master->Stop(SIGINT, 3.0);
    if (u.proxy) u.proxy->Stop(SIGINT, 3.0);
    if (u.slave) u.slave->Stop(SIGINT, 3.0);
  }
  json per = json::array();
  double worst_p99 = 0.0, missed = 0.0, min_rate = 1e9;
  long long trips = 0, proxy_losses = 0, lost = 0;
  bool all_ok = true;
  for (Setup& u : setups) {
    json r;
    if (!fs::exists(u.stats)) {
      r["error"] = "no statistics (see " + u.master_log.string() + ")";
      all_ok = false;
      per.push_back(r);
      continue;
    }
    const json st = json::parse(ReadText(u.stats));
    const double wall_s = Num(st, "/wall_ns") * 1e-9;
    const double n = Num(st, "/cycles");
    r["master_state_hz"] = wall_s > 0 ? n / wall_s : kNaN;
    r["force_command_hz"] = wall_s > 0 ? Num(st, "/round_trip/count") / wall_s : kNaN;
    r["missed_periods_per_10k"] = n > 0 ? Num(st, "/missed_periods") * 1e4 / n : kNaN;
    r["round_trip_p99_us"] = Num(st, "/round_trip/p99_ns") * 1e-3;
    r["lost_samples"] = st.value("lost_samples", 0);
    r["watchdog_trips"] = LastNumberAfter(ReadText(u.master_log), "watchdog trips ");
    // Losses while the master measured: after its exit the slave loses the proxy once (the
    // proxy stops stepping without master samples), which is the end of the run, not a loss.
    r["slave_proxy_losses"] =
        CountLoggedBefore(ReadText(u.slave_log), "proxy lost:", ReadText(u.master_log), "stats: ");
    r["slave_proxy_losses_with_shutdown"] = LastNumberAfter(ReadText(u.slave_log), "proxy losses ");
    worst_p99 = std::max(worst_p99, Num(r, "/round_trip_p99_us"));
    missed = std::max(missed, Num(r, "/missed_periods_per_10k"));
    min_rate = std::min({min_rate, Num(r, "/master_state_hz"), Num(r, "/force_command_hz")});
    trips += std::max(0LL, r["watchdog_trips"].get<long long>());
    proxy_losses += std::max(0LL, r["slave_proxy_losses"].get<long long>());
    lost += r["lost_samples"].get<long long>();
    // A trip or loss count we could not read (-1) is not a pass.
    if (r["watchdog_trips"].get<long long>() != 0) all_ok = false;
    if (r["slave_proxy_losses"].get<long long>() != 0) all_ok = false;
    per.push_back(r);
  }
  const bool holds = all_ok && min_rate >= 990.0 && trips == 0 && proxy_losses == 0;
  std::cout << std::fixed << std::setprecision(0) << " worst p99 " << worst_p99
            << " us, slowest stream " << min_rate << " Hz (bare timer " << bare_hz << " Hz, "
            << bare_missed << " missed / 10k), watchdog trips " << trips << ", "
            << (holds ? "holds" : "does NOT hold") << " (" << std::setprecision(1) << NowS() - t0
            << " s)\n";
  return {{"setups", count},
          {"one_process", one_process},
          {"bare_timer_hz", bare_hz},
          {"bare_timer_missed_periods_per_10k", bare_missed},
          {"per_setup", per},
          {"worst_round_trip_p99_us", worst_p99},
          {"worst_missed_periods_per_10k", missed},
          {"slowest_stream_hz", min_rate},
          {"watchdog_trips", trips},
          {"slave_proxy_losses", proxy_losses},
          {"lost_samples", lost},
          {"holds", holds}};
}

/// Counts 1, 2, 4, 8 in one deployment; the largest count holding (with every smaller count).
json RunSetupCounts(Settings& s, bool one_process, int& largest) {
  json out = json::array();
  largest = 0;
  bool smaller_hold = true;
  for (int count : {1, 2, 4, 8}) {
    std::vector<json> reps;
    bool holds = true;
    for (int rep = 0; rep < s.dds_repetitions; ++rep) {
      reps.push_back(RunSetupsOnce(s, count, one_process));
      holds = holds && reps.back().value("holds", false);
    }
    json summary;
    summary["setups"] = count;
    summary["holds_every_repetition"] = holds;
    summary["worst_round_trip_p99_us"] = SpreadOf(reps, "/worst_round_trip_p99_us");
    summary["worst_missed_periods_per_10k"] = SpreadOf(reps, "/worst_missed_periods_per_10k");
    summary["slowest_stream_hz"] = SpreadOf(reps, "/slowest_stream_hz");
    summary["watchdog_trips"] = SpreadOf(reps, "/watchdog_trips");
    summary["slave_proxy_losses"] = SpreadOf(reps, "/slave_proxy_losses");
    summary["bare_timer_hz"] = SpreadOf(reps, "/bare_timer_hz");
    summary["bare_timer_missed_periods_per_10k"] =
        SpreadOf(reps, "/bare_timer_missed_periods_per_10k");
    summary["runs"] = reps;
    out.push_back(summary);
    if (holds && smaller_hold) largest = count;
    smaller_hold = smaller_hold && holds;
  }
  return out;
}

json RunSetups(Settings& s, std::vector<Goal>& goals, json& printed) {
  std::cout << "complete setups on one machine at 1 kHz (real-time on), " << s.dds_repetitions
            << " repetition(s)\n";
  std::string why;
  if (!SlavesReady(s, why)) return {{"missing", why}};
  json result;
  // Three processes per setup first, then one (setup_node): the same configurations.
  int largest_processes = 0, largest_one_process = 0;
  result["counts"] = RunSetupCounts(s, false, largest_processes);
  result["largest_holding"] = largest_processes;
  if (fs::exists(fs::path(s.bin_dir) / "setup_node")) {
    result["one_process_counts"] = RunSetupCounts(s, true, largest_one_process);
    result["one_process_largest_holding"] = largest_one_process;
  }
  AddGoal(goals, printed,
          {"largest number of setups holding every stream >= 990 Hz, no watchdog trip, no slave "
           "proxy loss, one setup_node per setup",
           static_cast<double>(largest_one_process), ">=", 8.0, ""},
          "of 1, 2, 4, 8; each count held in every repetition");
  std::cout << "  reported: the same as three processes per setup (master_node + proxy_node + "
               "slave_node): "
            << largest_processes << " (docs/benchmarks.md: what each costs)\n";
  return result;
}

}  // namespace

json MachineState(const Settings& s) {
  json m;
  m["load_average"] = LoadAverage();
  const fs::path program = fs::path(s.bench_dir) / "engine_bench";
  const fs::path out = s.raw / ("machine_reference_" + std::to_string(NowS()) + ".json");
  if (fs::exists(program)) {
    Child child(program.string(),
                {"--benchmark_filter=BM_MachineReference", "--benchmark_out=" + out.string(),
                 "--benchmark_out_format=json", "--benchmark_min_time=0.1"},
                s.raw / "machine_reference.log");
    if (child.Wait(60.0) && fs::exists(out)) {
      const json doc = json::parse(ReadText(out));
      for (const json& b : doc.value("benchmarks", json::array())) {
        const std::string name = b.value("name", "");
        if (name == "BM_MachineReferenceLibm") m["exp_sin_ns"] = b.value("cpu_time", kNaN);
        if (name == "BM_MachineReferenceChain") m["chain16_ns"] = b.value("cpu_time", kNaN);
      }
    }
  }
  const double libm = Num(m, "/exp_sin_ns");
  m["state"] = !std::isfinite(libm) ? "unknown" : libm > kSlowLibmNs ? "slow" : "fast";
  return m;
}

void RunRealtimeSections(Settings& s, json& doc, std::vector<Goal>& goals) {
  if (!s.Has("realtime") && !s.Has("slaves16") && !s.Has("setups")) return;
  json& rt = doc["realtime"];
  json printed = json::array();
  rt["machine_before"] = MachineState(s);
  std::cout << "machine: load " << rt["machine_before"]["load_average"].get<std::string>()
            << ", exp + sin " << Fmt(rt["machine_before"].value("exp_sin_ns", json(nullptr)), 1)
            << " ns (" << rt["machine_before"]["state"].get<std::string>() << " state)\n";
  if (s.Has("realtime")) {
    rt["regularity"] = RunRealtimeRegularity(s, goals, printed);
    rt["round_trip"] = RunRealtimeRoundTrip(s, goals, printed);
  }
  if (s.Has("slaves16")) rt["slaves16"] = RunSlaves16(s, goals, printed);
  if (s.Has("setups")) rt["setups"] = RunSetups(s, goals, printed);
  rt["machine_after"] = MachineState(s);
  rt["goals"] = printed;
  std::cout << "machine after: load " << rt["machine_after"]["load_average"].get<std::string>()
            << ", exp + sin " << Fmt(rt["machine_after"].value("exp_sin_ns", json(nullptr)), 1)
            << " ns (" << rt["machine_after"]["state"].get<std::string>() << " state)\n";
}

void AppendRealtimeMarkdown(const fs::path& path, const json& doc) {
  if (!doc.contains("realtime")) return;
  const json& rt = doc["realtime"];
  std::ofstream md(path, std::ios::app);
  auto machine = [&](const char* key) {
    const json& m = rt[key];
    return "load average " + m.value("load_average", std::string("?")) + ", exp + sin " +
           Fmt(m.value("exp_sin_ns", json(nullptr)), 1) + " ns, 16 multiply-adds " +
           Fmt(m.value("chain16_ns", json(nullptr)), 1) + " ns (" +
           m.value("state", std::string("?")) + " state)";
  };
  md << "\n## Real-time quality and scale (issue 17)\n\nMachine before: "
     << machine("machine_before") << "; after: " << machine("machine_after") << ".\n\n"
     << "| Goal (ratio in the same run) | Value | Limit | Result | Figures "
        "|\n|---|---|---|---|---|\n";
  for (const json& g : rt["goals"]) {
    md << "| " << g["goal"].get<std::string>() << " | " << Fmt(g["value"], 2) << " | "
       << g["limit"].get<std::string>() << " | " << g["result"].get<std::string>() << " | "
       << g["detail"].get<std::string>() << " |\n";
  }
  if (rt.contains("regularity")) {
    md << "\n### 1 kHz regularity with and without the real-time options\n\n"
       << "| Loop | Load | Real-time | late >= 1 period / 10k | missed / 10k | p99 (us) | p99.9 "
          "(us) | max (us) |\n|---|---|---|---|---|---|---|---|\n";
    for (auto it = rt["regularity"].begin(); it != rt["regularity"].end(); ++it) {
      if (it.key() == "raw_runs") continue;
      const json& r = it.value();
      const std::string k = it.key();
      md << "| " << (k.rfind("master", 0) == 0 ? "master_node" : "bare loop") << " | "
         << (k.find("load") != std::string::npos ? "busy loop" : "none") << " | "
         << (k.find("_rt") != std::string::npos ? "on" : "off") << " | "
         << FmtSpreadUs(r["late_cycles_per_10k"], 1) << " | "
         << FmtSpreadUs(r["missed_periods_per_10k"], 1) << " | "
         << FmtSpreadUs(r["wakeup_lateness_us"]["p99"]) << " | "
         << FmtSpreadUs(r["wakeup_lateness_us"]["p999"]) << " | "
         << FmtSpreadUs(r["wakeup_lateness_us"]["max"]) << " |\n";
    }
  }
  if (rt.contains("round_trip")) {
    md << "\n### Where the time goes: the round trip by stage (us, p50 / p99)\n\n"
       << "own_step: the measurer's wake -> its write; out: write -> the responder's wake; "
          "responder: its wake -> its write; back: -> the measurer's DDS callback; pickup: -> the "
          "measurer's loop (next wake). Round trip = out + responder + back.\n\n"
       << "| Run | Round trip | own_step | out | responder | back | pickup | responder CPU/cycle "
          "(us) |\n|---|---|---|---|---|---|---|---|\n";
    for (const char* k : {"nodes_rt", "raw_rt", "nodes_off", "raw_off"}) {
      if (!rt["round_trip"].contains(k)) continue;
      const json& r = rt["round_trip"][k];
      md << "| " << k << " | " << FmtSpreadUs(r["round_trip_us"]["p50"]) << " / "
         << FmtSpreadUs(r["round_trip_us"]["p99"]);
      for (const char* st : {"own_step", "out", "responder", "back", "pickup"}) {
        md << " | " << FmtSpreadUs(r["stages_us"][st]["p50"]) << " / "
           << FmtSpreadUs(r["stages_us"][st]["p99"]);
      }
      md << " | " << Fmt(json(Num(r, "/responder_cpu_ns_per_cycle/median") / 1e3), 1) << " |\n";
    }
  }
  if (rt.contains("slaves16") && rt["slaves16"].contains("per_count")) {
    const json& nodes = rt["slaves16"];
    const json none = json::object();
    const json& one = nodes.contains("one_process") ? nodes["one_process"] : none;
    md << "\n### Round trip with 1..16 slaves (real-time on)\n\n| Slaves | p50 (us) | p99 (us) | "
          "proxy CPU/cycle (us) | one setup_node: p50 (us) | p99 (us) |\n"
          "|---|---|---|---|---|---|\n";
    for (std::size_t k = 0; k < nodes["per_count"].size(); ++k) {
      const json& c = nodes["per_count"][k];
      md << "| " << c["slaves"] << " | " << FmtSpreadUs(c["summary"]["round_trip_us"]["p50"])
         << " | " << FmtSpreadUs(c["summary"]["round_trip_us"]["p99"]) << " | "
         << Fmt(json(Num(c["summary"], "/responder_cpu_ns_per_cycle/median") / 1e3), 1);
      if (one.contains("per_count") && k < one["per_count"].size()) {
        const json& o = one["per_count"][k]["summary"]["round_trip_us"];
        md << " | " << FmtSpreadUs(o["p50"]) << " | " << FmtSpreadUs(o["p99"]);
      } else {
        md << " | - | -";
      }
      md << " |\n";
    }
    md << "\nGrowth per added slave (fit of ln p99 per repetition): "
       << FmtSpreadUs(nodes["growth_per_slave_percent"], 1) << " % with a process per slave";
    if (one.contains("growth_per_slave_percent")) {
      md << ", " << FmtSpreadUs(one["growth_per_slave_percent"], 1) << " % in one setup_node";
    }
    md << ".\n";
  }
  for (const auto& [key, title] :
       {std::pair<const char*, const char*>{"counts", "three processes per setup"},
        {"one_process_counts", "one setup_node per setup"}}) {
    if (!rt.contains("setups") || !rt["setups"].contains(key)) continue;
    md << "\n### Complete setups on one machine, " << title
       << " (real-time on)\n\n| Setups | worst RT p99 (us) | "
          "worst missed / 10k | slowest stream (Hz) | watchdog trips | slave proxy losses | "
          "holds | bare timer alongside: Hz, missed / 10k |\n"
          "|---|---|---|---|---|---|---|---|\n";
    for (const json& c : rt["setups"][key]) {
      md << "| " << c["setups"] << " | " << FmtSpreadUs(c["worst_round_trip_p99_us"]) << " | "
         << FmtSpreadUs(c["worst_missed_periods_per_10k"], 1) << " | "
         << FmtSpreadUs(c["slowest_stream_hz"]) << " | " << FmtSpreadUs(c["watchdog_trips"])
         << " | "
         << (c.contains("slave_proxy_losses") ? FmtSpreadUs(c["slave_proxy_losses"])
                                              : std::string("?"))
         << " | " << (c["holds_every_repetition"].get<bool>() ? "yes" : "no") << " | "
         << (c.contains("bare_timer_hz")
                 ? FmtSpreadUs(c["bare_timer_hz"]) + ", " +
                       FmtSpreadUs(c["bare_timer_missed_periods_per_10k"], 1)
                 : std::string("?"))
         << " |\n";
    }
    const std::string largest =
        std::string(key) == "counts" ? "largest_holding" : "one_process_largest_holding";
    md << "\nLargest count holding: " << rt["setups"].value(largest, 0) << ".\n";
  }
}

}  // namespace teleop::tools::benchmarks
