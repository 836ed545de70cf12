// `teleop bench [--quick] --out DIR`: every benchmark of docs/benchmarks.md in one run.
//
//  1. core: build/bench/*_bench (Google Benchmark, JSON), medians and spread over repetitions;
//  2. round trip through master_node + proxy_node (master_node --stats-json: publish -> arrival
//     of the command with the matching master_seq, stamped in the DDS callback);
//  3. the same against build/bench/raw_pingpong (same types, QoS, transports, no engine), in the
//     same run, alternating, for UDP only (the default) and shared memory + UDP;
//  4. 1 kHz regularity: the master loop and build/bench/bare_loop, with and without a busy-loop
//     process on the other core;
//  5. scaling with 1, 2, 4, 8 slave_node processes on one proxy;
//  5b. DDS Security: the round trip of 3. with every node secure vs insecure, alternating in
//     the same run (a keystore of `teleop keys create` in DIR/raw/keys);
//  5d. the round trip with and without `teleop view` (+ a client) and `teleop record --mcap`;
//  6. heap allocations per cycle of each loop thread (build/bench/libteleop_alloc_counter.so,
//     LD_PRELOAD) and each process's VmRSS / VmHWM.
// Writes DIR/bench.json and DIR/bench.md; the processes' logs and raw JSON go to DIR/raw/.
#include "bench.hpp"
#include "cli_checks.hpp"
#include "commands.hpp"
#include "progress.hpp"

#include <sys/utsname.h>
#include <unistd.h>

#include <cmath>
#include <ctime>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <thread>

namespace teleop::tools {

namespace {

using namespace benchmarks;

int RunBench(Settings& s, const std::string& command_line) {
  const double start = NowS();
  fs::create_directories(s.raw);
  s.domain = 150 + static_cast<int>(getpid() % 80);
  json doc;
  doc["command"] = command_line;
  doc["quick"] = s.quick;
  {
    const std::time_t t = std::time(nullptr);
    char buf[64];
    std::strftime(buf, sizeof(buf), "%Y-%m-%d %H:%M:%S %Z", std::localtime(&t));
    doc["date"] = buf;
  }
  utsname u{};
  uname(&u);
  std::string cpu = "?";
  {
    std::ifstream in("/proc/cpuinfo");
    std::string line;
    while (std::getline(in, line)) {
      if (line.rfind("model name", 0) == 0) {
        cpu = line.substr(line.find(':') + 2);
        break;
      }
    }
  }
  doc["machine"] = {{"cores", std::thread::hardware_concurrency()},
                    {"cpu", cpu},
                    {"kernel", std::string(u.sysname) + " " + u.release},
                    {"load_start", LoadAverage()}};
  doc["settings"] = {
      {"core_repetitions", s.core_repetitions}, {"core_min_time_s", s.core_min_time},
      {"dds_repetitions", s.dds_repetitions},   {"round_trip_cycles", s.cycles},
      {"regularity_cycles", s.load_cycles},     {"scaling_cycles", s.scaling_cycles}};
  std::vector<Goal> goals;

  // 1. Core.
  if (s.Has("core")) {
    std::cout << "core benchmarks\n";
    json core;
    core["engine_bench"] = RunGoogleBenchmark(s, "engine_bench");
    core["closest_point_bench"] = RunGoogleBenchmark(s, "closest_point_bench");
    double worst_analytic = 0.0, worst_polyline = 0.0;
    std::string worst_label;
    for (auto it = core["engine_bench"].begin(); it != core["engine_bench"].end(); ++it) {
      if (it.key().rfind("BM_FixtureStep/", 0) != 0) continue;
      const double t = it.value().value("median_cpu_ns", kNaN);
      const int curve = std::atoi(it.key().c_str() + 15);
      if (curve < 3 && t > worst_analytic) {
        worst_analytic = t;
        worst_label = it.value().value("label", "");
      }
      if (curve == 3) worst_polyline = std::max(worst_polyline, t);
    }
    const json& lock = core["engine_bench"]["BM_LockstepSimulator"];
    core["lockstep_real_time_factor"] = lock.value("median_real_time_factor", json(kNaN));
    auto closest = [&](const std::string& name) {
      return core["closest_point_bench"].value(name, json::object()).value("median_cpu_ns", kNaN);
    };
    double worst_window = 0.0;
    for (const char* n : {"100", "10000", "1000000"}) {
      worst_window = std::max(worst_window, closest(std::string("PolylineClosestInWindow/") + n));
    }
    core["closest_point_growth"] = {
        {"global", closest("PolylineClosestGlobal/1000000") / closest("PolylineClosestGlobal/100")},
        {"global_walk",
         closest("PolylineClosestGlobalWalk/1000000") / closest("PolylineClosestGlobalWalk/100")},
        {"windowed",
         closest("PolylineClosestInWindow/1000000") / closest("PolylineClosestInWindow/100")}};
    goals.push_back({"fixture step, analytic curves, worst (" + worst_label + ")", worst_analytic,
                     "<=", 200, "ns"});
    goals.push_back(
        {"fixture step, polylines up to 1e6 samples, worst", worst_polyline, "<=", 200, "ns"});
    goals.push_back(
        {"windowed closest point, polyline, worst of 1e2..1e6", worst_window, "<=", 300, "ns"});
    goals.push_back({"global closest point, polyline of 1e6 samples",
                     closest("PolylineClosestGlobal/1000000"), "<=", 5000, "ns"});
    goals.push_back({"lockstep simulator real-time factor", Num(core, "/lockstep_real_time_factor"),
                     ">=", 5000, "x"});
    {
      // Which of the machine's two states the core rows were measured in (docs/benchmarks.md).
      const double libm = core["engine_bench"]
                              .value("BM_MachineReferenceLibm", json::object())
                              .value("median_cpu_ns", kNaN);
      const std::string state = !std::isfinite(libm) ? "unknown" : libm > 13.8 ? "slow" : "fast";
      core["machine_state"] = state;
      for (std::size_t i = goals.size() - 5; i < goals.size(); ++i) {
        goals[i].what += " [machine " + state + "]";
      }
    }
    core["engine_bench"].erase("_context");
    core["closest_point_bench"].erase("_context");
    doc["core"] = core;
  }

  // 2-4. Round trip vs raw, both transports; regularity with load; bare loop.
  json allocations = json::object(), memory = json::object();
  std::vector<json> all_node_runs;
  auto collect_memory = [&](const std::vector<json>& runs, const std::string& suffix) {
    std::map<std::string, std::vector<json>> per;
    for (const json& r : runs) {
      for (auto it = r["memory_kb"].begin(); it != r["memory_kb"].end(); ++it) {
        per[it.key() + suffix].push_back(it.value());
      }
    }
    for (auto& [who, v] : per)
      memory[who] = {{"vm_rss_kb", SpreadOf(v, "/vm_rss_kb")},
                     {"vm_hwm_kb", SpreadOf(v, "/vm_hwm_kb")}};
  };
  if (s.Has("roundtrip")) {
    std::cout << "round trip: nodes vs raw Fast DDS, " << s.dds_repetitions << " repetition(s)\n";
    std::map<std::string, std::vector<json>> ours, raw;
    for (int rep = 0; rep < s.dds_repetitions; ++rep) {
      for (bool udp : {false, true}) {
        const std::string t = udp ? "udp_only" : "shared_memory";
        // Alternate the order so that a drift of the machine does not favour one side.
        RunSpec a{"nodes", udp, false, 0, s.cycles, ""}, b{"raw", udp, false, 0, s.cycles, ""};
        if (rep % 2 == 1) std::swap(a, b);
        for (const RunSpec& spec : {a, b}) {
          json run = RunLoop(s, spec);
          (spec.kind == "nodes" ? ours : raw)[t].push_back(run);
        }
      }
    }
    json rt;
    for (const char* t : {"udp_only", "shared_memory"}) {
      rt[t]["nodes"] = SummariseRuns(ours[t]);
      rt[t]["raw"] = SummariseRuns(raw[t]);
      rt[t]["ratio"]["p50"] = Ratio(ours[t], raw[t], "p50");
      rt[t]["ratio"]["p99"] = Ratio(ours[t], raw[t], "p99");
      goals.push_back({std::string("round trip / raw ping-pong at p50, ") + t,
                       Num(rt[t], "/ratio/p50/median"), "<=", 1.2, "x"});
      goals.push_back({std::string("round trip / raw ping-pong at p99, ") + t,
                       Num(rt[t], "/ratio/p99/median"), "<=", 1.5, "x"});
      all_node_runs.insert(all_node_runs.end(), ours[t].begin(), ours[t].end());
      collect_memory(raw[t], "");
    }
    doc["round_trip"] = rt;
    doc["raw_runs"] = {{"nodes", ours}, {"raw", raw}};
    json reg;
    json quiet = SummariseRuns(ours["udp_only"]);
    quiet["loop"] = "master_node (UDP only, the default)";
    quiet["load"] = false;
    reg["master_quiet"] = quiet;
    doc["regularity"] = reg;
  }
  if (s.Has("regularity")) {
    std::cout << "1 kHz regularity\n";
    std::vector<json> loaded, bare, bare_loaded;
    for (int rep = 0; rep < s.dds_repetitions; ++rep) {
      loaded.push_back(RunLoop(s, RunSpec{"nodes", true, true, 0, s.load_cycles, ""}));
      bare.push_back(RunBareLoop(s, false));
      bare_loaded.push_back(RunBareLoop(s, true));
    }
    all_node_runs.insert(all_node_runs.end(), loaded.begin(), loaded.end());
    json& reg = doc["regularity"];
    json l = SummariseRuns(loaded);
    l["loop"] = "master_node (UDP only, the default)";
    l["load"] = true;
    reg["master_loaded"] = l;
    json b = SummariseRuns(bare);
    b["loop"] = "bare clock_nanosleep";
    b["load"] = false;
    reg["bare_quiet"] = b;
    json bl = SummariseRuns(bare_loaded);
    bl["loop"] = "bare clock_nanosleep";
    bl["load"] = true;
    reg["bare_loaded"] = bl;
    doc["raw_runs"]["regularity"] = {
        {"master_loaded", loaded}, {"bare", bare}, {"bare_loaded", bare_loaded}};
  }
  if (!all_node_runs.empty()) {
    collect_memory(all_node_runs, "");
    // Per transport: Fast DDS's shared-memory transport allocates in DataWriter::write
    // (docs/benchmarks.md), UDP does not; the raw ping-pong shows the library's own share.
    for (bool udp : {false, true}) {
      std::vector<json> nodes_runs, raw_runs;
      for (const json& r : all_node_runs) {
        if (r.value("udp_only", false) == udp) nodes_runs.push_back(r);
      }
      if (doc.contains("raw_runs") && doc["raw_runs"].contains("raw")) {
        for (const json& r :
             doc["raw_runs"]["raw"].value(udp ? "udp_only" : "shared_memory", json::array())) {
          raw_runs.push_back(r);
        }
      }
      if (nodes_runs.empty()) continue;
      const std::string t = udp ? ", UDP only" : ", shared memory + UDP";
      const json all = SummariseRuns(nodes_runs);
      allocations["master_node loop" + t] = all["loop_allocations_per_cycle"];
      allocations["proxy_node loop" + t] = all["responder_allocations_per_cycle"];
      if (!raw_runs.empty()) {
        const json raw = SummariseRuns(raw_runs);
        allocations["raw ping loop" + t] = raw["loop_allocations_per_cycle"];
        allocations["raw pong loop" + t] = raw["responder_allocations_per_cycle"];
      }
      goals.push_back({"heap allocations per cycle, master_node loop" + t + " (worst run)",
                       Num(all, "/loop_allocations_per_cycle/max"), "<=", 0.0, ""});
      goals.push_back({"heap allocations per cycle, proxy_node loop" + t + " (worst run)",
                       Num(all, "/responder_allocations_per_cycle/max"), "<=", 0.0, ""});
    }
  }

  // 5b. Security: secure vs insecure round trip, UDP only, alternating (bench_security.cpp).
  if (s.Has("security")) RunSecuritySection(s, doc, goals);

  // 5c. The link emulator's added latency at delay 0 (docs/link.md): the same nodes, UDP only,
  // in one domain and through link_node (two hops per round trip), alternating; then the
  // datagram relay against the same two emulated hosts without it (docs/link.md, "Datagrams").
  if (s.Has("link")) {
    std::cout << "round trip: nodes direct vs through link_node at delay 0 (topics; datagrams on "
                 "two emulated hosts), "
              << s.dds_repetitions << " repetition(s)\n";
    std::vector<json> direct, through, hosted, relayed;
    for (int rep = 0; rep < s.dds_repetitions; ++rep) {
      RunSpec a{"nodes", true, false, 0, s.cycles, ""};
      RunSpec b{"link", true, false, 0, s.cycles, ""};
      RunSpec c{"hosts", true, false, 0, s.cycles, ""};
      RunSpec d{"datagram", true, false, 0, s.cycles, ""};
      if (rep % 2 == 1) {
        std::swap(a, b);
        std::swap(c, d);
      }
      for (const RunSpec& spec : {a, b, c, d}) {
        (spec.kind == "link"       ? through
         : spec.kind == "hosts"    ? hosted
         : spec.kind == "datagram" ? relayed
                                   : direct)
            .push_back(RunLoop(s, spec));
      }
    }
    json lk;
    lk["transport"] = "udp_only";
    lk["direct"] = SummariseRuns(direct);
    lk["link"] = SummariseRuns(through);
    lk["hosts"] = SummariseRuns(hosted);
    lk["datagram"] = SummariseRuns(relayed);
    for (const char* p : {"p50", "p99"}) {
      lk["added_us"][p] = Num(lk, std::string("/link/round_trip_us/") + p + "/median") -
                          Num(lk, std::string("/direct/round_trip_us/") + p + "/median");
      lk["datagram_added_us"][p] =
          Num(lk, std::string("/datagram/round_trip_us/") + p + "/median") -
          Num(lk, std::string("/hosts/round_trip_us/") + p + "/median");
    }
    doc["link"] = lk;
    doc["raw_runs"]["link"] = {
        {"direct", direct}, {"link", through}, {"hosts", hosted}, {"datagram", relayed}};
    goals.push_back(
        {"round trip added by link_node at delay 0, p50 (datagram relay, emulated hosts)",
         Num(lk, "/datagram_added_us/p50"), "<=", 50.0, "us"});
    std::cout << "  added by the topic relay at p50: " << Fmt(lk["added_us"]["p50"])
              << " us, at p99: " << Fmt(lk["added_us"]["p99"])
              << " us; by the datagram relay at p50: " << Fmt(lk["datagram_added_us"]["p50"])
              << " us, at p99: " << Fmt(lk["datagram_added_us"]["p99"]) << " us\n";
  }

  // 5d. Passivity under delay over DDS (docs/passivity.md, "The sweep over DDS").
  if (s.Has("delay")) {
    std::cout << "delay sweep over DDS: slave_wall.yaml through link_node, TDPA off and on\n";
    doc["delay"] = RunDelaySweepOverDds(s, goals);
  }
  // 5d. The observers of issue 14 (bench_observers.cpp).
  if (s.Has("observers")) doc["observers"] = RunObserversSection(s, goals);
  // 7. Issue 17: real-time options, stage breakdown, 16 slaves, setups (bench_realtime.cpp).
  RunRealtimeSections(s, doc, goals);
  // 5d. Emulated hosts (docs/deployment.md): the round trip with the master and the proxy in two
  // network namespaces over the Discovery Server vs both on loopback (UDP only, alternating); the
  // clock offset estimate's error over an idle link. (link_node's added latency on these hosts,
  // the datagram relay's, is the link section's.)
  if (s.Has("hosts")) {
    std::cout << "round trip: nodes on loopback vs on two emulated hosts, " << s.dds_repetitions
              << " repetition(s)\n";
    const RunPairs runs = RunAlternating(s, RunSpec{"nodes", true, false, 0, s.cycles, ""},
                                         RunSpec{"hosts", true, false, 0, s.cycles, ""});
    const std::vector<json>& direct = runs.a;
    const std::vector<json>& hosted = runs.b;
    json h;
    h["transport"] = "udp_only";
    h["loopback"] = SummariseRuns(direct);
    h["hosts"] = SummariseRuns(hosted);
    for (const char* p : {"p50", "p99"}) {
      h["hosts_added_us"][p] = Num(h, std::string("/hosts/round_trip_us/") + p + "/median") -
                               Num(h, std::string("/loopback/round_trip_us/") + p + "/median");
    }
    h["offset"] = HostsOffsetRun(s);
    doc["hosts"] = h;
    doc["raw_runs"]["hosts"] = {{"loopback", direct}, {"hosts", hosted}};
    goals.push_back({"clock offset estimate's error, emulated hosts, idle link",
                     Num(h, "/offset/error_us"), "<=", 200.0, "us"});
    std::cout << "  added by two emulated hosts at p50: " << Fmt(h["hosts_added_us"]["p50"])
              << " us; offset estimate's error " << Fmt(h["offset"]["error_us"]) << " us\n";
  }

  // 5. Scaling (last).
  if (s.Has("scaling")) {
    std::cout << "scaling with slaves\n";
    std::string why;
    if (!SlavesReady(s, why)) {
      doc["scaling"] = {{"missing", why}};
      std::cout << "  skipped: " << why << "\n";
    } else {
      json runs = json::array();
      std::vector<json> slave_runs;
      std::map<int, double> p99;
      for (int n : {1, 2, 4, 8}) {
        std::vector<json> reps;
        for (int rep = 0; rep < s.dds_repetitions; ++rep) {
          reps.push_back(RunLoop(s, RunSpec{"nodes", true, false, n, s.scaling_cycles, ""}));
        }
        json summary = SummariseRuns(reps);
        p99[n] = Num(summary, "/round_trip_us/p99/median");
        runs.push_back({{"slaves", n}, {"summary", summary}, {"runs", reps}});
        slave_runs.insert(slave_runs.end(), reps.begin(), reps.end());
      }
      const double growth = 100.0 * (std::pow(p99[8] / p99[1], 1.0 / 7.0) - 1.0);
      doc["scaling"] = {{"runs", runs}, {"p99_growth_per_slave_percent", growth}};
      goals.push_back({"round-trip p99 growth per added slave (1 -> 8)", growth, "<=", 5.0, "%"});
      // Slaves' own loops: allocations of their main threads.
      std::vector<double> slave_allocs;
      for (const json& r : slave_runs) {
        for (std::size_t i = 1; i < r["responders"].size(); ++i) {
          slave_allocs.push_back(
              r["responders"][i].value("main_thread_allocations_per_cycle", kNaN));
        }
      }
      allocations["slave_node loop"] = Spread(slave_allocs);
      goals.push_back({"heap allocations per cycle, slave_node loop (worst run)",
                       Spread(slave_allocs).value("max", json(kNaN)).is_number()
                           ? Spread(slave_allocs)["max"].get<double>()
                           : kNaN,
                       "<=", 0.0, ""});
      collect_memory(slave_runs, " (with slaves)");
    }
  }
  if (!allocations.empty()) doc["allocations"] = allocations;
  if (!memory.empty()) doc["memory_kb"] = memory;
  doc["goals"] = GoalsJson(goals);
  doc["machine"]["load_end"] = LoadAverage();
  doc["duration_s"] = NowS() - start;

  std::ofstream(s.out / "bench.json") << doc.dump(2) << "\n";
  WriteMarkdown(s.out / "bench.md", doc);
  AppendRealtimeMarkdown(s.out / "bench.md", doc);
  std::cout << "wrote " << (s.out / "bench.json").string() << " and "
            << (s.out / "bench.md").string() << " in " << std::fixed << std::setprecision(0)
            << NowS() - start << " s\n";
  int failed = 0;
  for (const json& g : doc["goals"]) {
    if (g["met"].is_boolean() && !g["met"].get<bool>()) {
      std::cout << "  goal missed: " << g["goal"].get<std::string>() << ": " << Fmt(g["value"], 2)
                << " (limit " << g["limit"].get<std::string>() << ")\n";
      ++failed;
    }
  }
  std::cout << (doc["goals"].size() - failed) << " of " << doc["goals"].size() << " goals met\n";
  return 0;
}

}  // namespace

void RegisterBenchCommands(CLI::App& app, int& exit_code) {
  auto settings = std::make_shared<Settings>();
  auto sections = std::make_shared<std::vector<std::string>>();
  auto repetitions = std::make_shared<int>(0);
  auto cycles = std::make_shared<unsigned>(0);
  CLI::App* cmd = app.add_subcommand(
      "bench",
      "benchmarks: the core in ns, the round trip of our nodes vs raw Fast DDS, 1 kHz "
      "regularity, allocations, memory and scaling with slaves (docs/benchmarks.md)");
  cmd->add_flag("--quick", settings->quick, "shorter runs (under two minutes)");
  cmd->add_option("-o,--out", settings->out, "output directory (bench.json, bench.md, raw/)")
      ->required();
  cmd->add_option(
         "--sections", *sections,
         "what to run: core, roundtrip, regularity, security, link, hosts, delay, observers, "
         "scaling, realtime, slaves16, setups (default: all)")
      ->check(CLI::IsMember({"core", "roundtrip", "regularity", "security", "link", "hosts",
                             "delay", "observers", "scaling", "realtime", "slaves16", "setups"}))
      ->delimiter(',');
  cmd->add_option("--repetitions", *repetitions,
                  "repetitions of each distributed run (default 1 quick, 3 full)")
      ->check(CLI::Range(1, 20));
  cmd->add_option("--cycles", *cycles, "round-trip cycles per run (default 10000)")
      ->check(CLI::Range(1000u, 1000000u));
  cmd->callback([settings, sections, repetitions, cycles, &exit_code] {
    Settings& s = *settings;
    s.sections = sections->empty()
                     ? std::vector<std::string>{"core",    "roundtrip", "regularity", "security",
                                                "link",    "hosts",     "delay",      "observers",
                                                "scaling", "realtime",  "slaves16",   "setups"}
                     : *sections;
    s.core_repetitions = s.quick ? 3 : 5;
    s.core_min_time = s.quick ? 0.03 : 0.3;
    s.dds_repetitions = *repetitions > 0 ? *repetitions : s.quick ? 1 : 3;
    s.cycles = *cycles > 0 ? *cycles : 10000;
    s.load_cycles = s.quick ? 4000 : 10000;
    s.scaling_cycles = s.quick ? 3000 : 10000;
    s.raw = s.out / "raw";
    std::string line = "teleop bench";
    if (s.quick) line += " --quick";
    line += " --out " + s.out.string();
    if (!sections->empty()) {
      line += " --sections ";
      for (std::size_t i = 0; i < sections->size(); ++i) line += (i ? "," : "") + (*sections)[i];
    }
    if (*repetitions > 0) line += " --repetitions " + std::to_string(*repetitions);
    if (*cycles > 0) line += " --cycles " + std::to_string(*cycles);
    Progress progress("bench");  // Elapsed time on stderr; wakes 2 Hz at most, off any loop.
    exit_code = RunBench(s, line);
  });
}

}  // namespace teleop::tools
