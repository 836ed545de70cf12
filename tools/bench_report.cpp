// `teleop bench`: statistics over runs (spreads, ratios, goals) and bench.md (bench.hpp).
#include "bench.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iomanip>
#include <map>
#include <sstream>

namespace teleop::tools::benchmarks {

bool Settings::Has(const std::string& s) const {
  return std::find(sections.begin(), sections.end(), s) != sections.end();
}

/// Median, min and max of a figure over repetitions.
json Spread(std::vector<double> v) {
  v.erase(std::remove_if(v.begin(), v.end(), [](double x) { return !std::isfinite(x); }), v.end());
  if (v.empty()) return {{"median", nullptr}, {"min", nullptr}, {"max", nullptr}, {"n", 0}};
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  const double median = n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
  return {{"median", median}, {"min", v.front()}, {"max", v.back()}, {"n", n}};
}

double Num(const json& j, const std::string& pointer) {
  const json::json_pointer p(pointer);
  if (!j.contains(p) || !j.at(p).is_number()) return kNaN;
  return j.at(p).get<double>();
}

/// Spread of `pointer` over the runs.
json SpreadOf(const std::vector<json>& runs, const std::string& pointer, double scale) {
  std::vector<double> v;
  for (const json& r : runs) v.push_back(Num(r, pointer) * scale);
  return Spread(v);
}

/// Summary of runs of one kind: spreads of the round trip and lateness percentiles, losses.
json ComparePairs(const RunPairs& runs, const std::string& a_name, const std::string& b_name) {
  json out;
  out[a_name] = SummariseRuns(runs.a);
  out[b_name] = SummariseRuns(runs.b);
  for (const char* p : {"p50", "p99"}) out["ratio"][p] = Ratio(runs.b, runs.a, p);
  return out;
}

json SummariseRuns(const std::vector<json>& runs) {
  std::vector<json> ok;
  for (const json& r : runs) {
    if (r.contains("stats")) ok.push_back(r);
  }
  json j;
  j["runs"] = runs.size();
  j["ok_runs"] = ok.size();
  for (const char* p : {"p50", "p90", "p99", "p999", "max"}) {
    j["round_trip_us"][p] = SpreadOf(ok, std::string("/stats/round_trip/") + p + "_ns", 1e-3);
    j["wakeup_lateness_us"][p] =
        SpreadOf(ok, std::string("/stats/wakeup_lateness/") + p + "_ns", 1e-3);
  }
  std::vector<double> lost, late, missed, loop_alloc, loop_cpu, resp_cpu, resp_alloc, cycles;
  for (const json& r : ok) {
    const json& st = r["stats"];
    const double n = st.value("cycles", 0.0);
    cycles.push_back(n);
    lost.push_back(st.value("lost_samples", 0.0));
    late.push_back(n > 0 ? st.value("late_cycles", 0.0) * 1e4 / n : kNaN);
    missed.push_back(n > 0 ? st.value("missed_periods", 0.0) * 1e4 / n : kNaN);
    const double allocs = st.value("loop_allocations", -1.0);
    loop_alloc.push_back(allocs >= 0 && n > 0 ? allocs / n : kNaN);
    loop_cpu.push_back(n > 0 ? st.value("loop_cpu_ns", 0.0) / n : kNaN);
    if (r.contains("responders") && !r["responders"].empty()) {
      const json& first = r["responders"][0];
      resp_cpu.push_back(first.value("cpu_ns_per_cycle", kNaN));
      resp_alloc.push_back(first.value("main_thread_allocations_per_cycle", kNaN));
    }
  }
  j["cycles"] = Spread(cycles);
  j["lost_samples"] = Spread(lost);
  j["late_cycles_per_10k"] = Spread(late);
  j["missed_periods_per_10k"] = Spread(missed);
  j["loop_allocations_per_cycle"] = Spread(loop_alloc);
  j["loop_cpu_ns_per_cycle"] = Spread(loop_cpu);
  j["responder_cpu_ns_per_cycle"] = Spread(resp_cpu);
  j["responder_allocations_per_cycle"] = Spread(resp_alloc);
  return j;
}

/// Ratio ours / raw of a percentile, paired by repetition.
json Ratio(const std::vector<json>& ours, const std::vector<json>& raw, const std::string& p) {
  std::vector<double> v;
  for (std::size_t i = 0; i < std::min(ours.size(), raw.size()); ++i) {
    const double a = Num(ours[i], "/stats/round_trip/" + p + "_ns");
    const double b = Num(raw[i], "/stats/round_trip/" + p + "_ns");
    v.push_back(b > 0 ? a / b : kNaN);
  }
  return Spread(v);
}

std::string Fmt(const json& v, int precision) {
  if (!v.is_number()) return "-";
  std::ostringstream o;
  o << std::fixed << std::setprecision(precision) << v.get<double>();
  return o.str();
}
namespace {
// Milliseconds of the day of a line stamped "[HH:MM:SS.mmm]", -1 when it is not.
long long LineStampMs(const std::string& line) {
  int h = 0, m = 0, s = 0, ms = 0;
  char close = 0;
  if (std::sscanf(line.c_str(), "[%2d:%2d:%2d.%3d%c", &h, &m, &s, &ms, &close) != 5 ||
      close != ']') {
    return -1;
  }
  return ((h * 60LL + m) * 60LL + s) * 1000LL + ms;
}
}  // namespace

long long CountLoggedBefore(const std::string& log, const std::string& needle,
                            const std::string& until, const std::string& until_needle) {
  long long end = -1;
  std::istringstream until_lines(until);
  for (std::string line; std::getline(until_lines, line);) {
    if (line.find(until_needle) != std::string::npos) {
      end = LineStampMs(line);
      break;
    }
  }
  if (end < 0) return -1;
  long long count = 0;
  std::istringstream lines(log);
  for (std::string line; std::getline(lines, line);) {
    if (line.find(needle) == std::string::npos) continue;
    const long long at = LineStampMs(line);
    if (at >= 0 && at < end) ++count;
  }
  return count;
}

namespace {
/// "median [min-max]" of a Spread.
std::string FmtSpread(const json& s, int precision = 1) {
  if (!s.is_object() || !s.contains("median") || !s["median"].is_number()) return "-";
  if (s.value("n", 0) <= 1) return Fmt(s["median"], precision);
  return Fmt(s["median"], precision) + " [" + Fmt(s["min"], precision) + "-" +
         Fmt(s["max"], precision) + "]";
}
}  // namespace

json GoalsJson(const std::vector<Goal>& goals) {
  json a = json::array();
  for (const Goal& g : goals) {
    const bool known = std::isfinite(g.value);
    const bool met = known && (g.comparison == "<=" ? g.value <= g.limit : g.value >= g.limit);
    a.push_back({{"goal", g.what},
                 {"value", known ? json(g.value) : json(nullptr)},
                 {"limit", g.comparison + " " + Fmt(g.limit, 2) + " " + g.unit},
                 {"met", known ? json(met) : json(nullptr)}});
  }
  return a;
}

void WriteMarkdown(const fs::path& path, const json& doc) {
  std::ofstream md(path);
  const json& m = doc["machine"];
  md << "# teleop bench\n\n`" << doc["command"].get<std::string>() << "` ("
     << (doc["quick"].get<bool>() ? "quick" : "full") << "), " << doc["date"].get<std::string>()
     << ", " << Fmt(doc["duration_s"], 0) << " s.\n\n"
     << "Machine: " << m["cores"] << " cores (" << m["cpu"].get<std::string>() << "), kernel "
     << m["kernel"].get<std::string>() << "; load average at start "
     << m["load_start"].get<std::string>() << ", at end " << m["load_end"].get<std::string>()
     << ". Figures: median [min-max] over the repetitions.\n\n";

  md << "## Goals\n\n| Goal | Value | Limit | Met |\n|---|---|---|---|\n";
  for (const json& g : doc["goals"]) {
    md << "| " << g["goal"].get<std::string>() << " | " << Fmt(g["value"], 2) << " | "
       << g["limit"].get<std::string>() << " | "
       << (g["met"].is_boolean() ? (g["met"].get<bool>() ? "yes" : "**no**") : "-") << " |\n";
  }
  md << "\n";

  if (doc.contains("core")) {
    const json& core = doc["core"];
    md << "## Core (Google Benchmark, ns per call)\n\nCPU time is what the goals use: on a shared "
          "machine the wall time also holds the time the benchmark was preempted.\n\n"
          "| Benchmark | Label | CPU median | CPU stddev | Wall median |\n|---|---|---|---|---|\n";
    for (const char* program : {"engine_bench", "closest_point_bench"}) {
      if (!core.contains(program)) continue;
      for (auto it = core[program].begin(); it != core[program].end(); ++it) {
        if (it.key() == "_context") continue;
        const json& e = it.value();
        md << "| " << it.key() << " | " << e.value("label", "") << " | "
           << Fmt(e.value("median_cpu_ns", json(nullptr))) << " | "
           << Fmt(e.value("stddev_cpu_ns", json(nullptr))) << " | "
           << Fmt(e.value("median_ns", json(nullptr))) << " |\n";
      }
    }
    if (core.contains("lockstep_real_time_factor")) {
      md << "\nLockstep simulator at 1 kHz: " << Fmt(core["lockstep_real_time_factor"], 0)
         << " simulated seconds per wall second.\n";
    }
    if (core.contains("engine_bench") && core["engine_bench"].contains("BM_MachineReferenceLibm")) {
      md << "\nMachine reference in the same run (no project code): "
         << Fmt(core["engine_bench"]["BM_MachineReferenceLibm"].value("median_cpu_ns",
                                                                      json(nullptr)))
         << " ns per exp + sin, "
         << Fmt(core["engine_bench"]["BM_MachineReferenceChain"].value("median_cpu_ns",
                                                                       json(nullptr)))
         << " ns per 16 dependent multiply-adds. When the first rises and the second does not, the "
            "machine's shared core is contended and the rows above are slow with it "
            "(docs/benchmarks.md, \"The machine's two states\").\n";
    }
    if (core.contains("closest_point_growth")) {
      md << "\nClosest point growth from 1e2 to 1e6 samples (time ratio): global "
         << Fmt(core["closest_point_growth"]["global"], 2) << "x, global on a walk "
         << Fmt(core["closest_point_growth"]["global_walk"], 2) << "x, windowed "
         << Fmt(core["closest_point_growth"]["windowed"], 2) << "x (linear would be 10000x).\n";
    }
    md << "\n";
  }

  if (doc.contains("round_trip")) {
    md << "## Round trip, master publish -> matching force command (us)\n\n"
       << "| Transport | Loop | p50 | p90 | p99 | p99.9 | max | lost | responder CPU/cycle (us) |\n"
       << "|---|---|---|---|---|---|---|---|---|\n";
    for (auto it = doc["round_trip"].begin(); it != doc["round_trip"].end(); ++it) {
      for (const char* who : {"nodes", "raw"}) {
        const json& s = it.value()[who];
        md << "| " << it.key() << " | "
           << (std::string(who) == "nodes" ? "master+proxy" : "raw ping-pong");
        for (const char* p : {"p50", "p90", "p99", "p999", "max"})
          md << " | " << FmtSpread(s["round_trip_us"][p], 0);
        md << " | " << FmtSpread(s["lost_samples"], 0) << " | "
           << FmtSpread(s["responder_cpu_ns_per_cycle"].is_object()
                            ? json{{"median", Num(s, "/responder_cpu_ns_per_cycle/median") / 1e3},
                                   {"min", Num(s, "/responder_cpu_ns_per_cycle/min") / 1e3},
                                   {"max", Num(s, "/responder_cpu_ns_per_cycle/max") / 1e3},
                                   {"n", s["responder_cpu_ns_per_cycle"].value("n", 0)}}
                            : json(nullptr),
                        1)
           << " |\n";
      }
      md << "| " << it.key() << " | **ratio ours/raw** | "
         << FmtSpread(it.value()["ratio"]["p50"], 2) << " | | "
         << FmtSpread(it.value()["ratio"]["p99"], 2) << " | | | | |\n";
    }
    md << "\n";
  }

  if (doc.contains("security")) {
    const json& sec = doc["security"];
    md << "## DDS Security: round trip secure vs insecure, UDP only (us)\n\n"
       << "master_node + proxy_node with `--secure` (PKI-DH, Access-Permissions, AES-GCM-GMAC; "
          "docs/security.md) and without, alternating in the same run.\n\n"
       << "| Nodes | p50 | p90 | p99 | p99.9 | max | lost | proxy CPU/cycle (us) |\n"
       << "|---|---|---|---|---|---|---|---|\n";
    for (const char* who : {"insecure", "secure"}) {
      const json& r = sec[who];
      md << "| " << who;
      for (const char* p : {"p50", "p90", "p99", "p999", "max"})
        md << " | " << FmtSpread(r["round_trip_us"][p], 0);
      md << " | " << FmtSpread(r["lost_samples"], 0) << " | "
         << Fmt(json(Num(r, "/responder_cpu_ns_per_cycle/median") / 1e3), 1) << " |\n";
    }
    md << "| **ratio secure/insecure** | " << FmtSpread(sec["ratio"]["p50"], 2) << " | | "
       << FmtSpread(sec["ratio"]["p99"], 2) << " | | | | |\n";
    if (sec.contains("realtime")) {
      const json& rt = sec["realtime"];
      for (const char* who : {"insecure", "secure"}) {
        const json& r = rt[who];
        md << "| " << who << ", nodes at --realtime";
        for (const char* p : {"p50", "p90", "p99", "p999", "max"})
          md << " | " << FmtSpread(r["round_trip_us"][p], 0);
        md << " | " << FmtSpread(r["lost_samples"], 0) << " | "
           << Fmt(json(Num(r, "/responder_cpu_ns_per_cycle/median") / 1e3), 1) << " |\n";
      }
      md << "| **ratio secure/insecure, nodes at --realtime** | "
         << FmtSpread(rt["ratio"]["p50"], 2) << " | | " << FmtSpread(rt["ratio"]["p99"], 2)
         << " | | | | |\n";
    }
    md << "\n";
  }

  WriteObserversMarkdown(md, doc);

  if (doc.contains("regularity")) {
    md << "## 1 kHz regularity: wake-up lateness (us) and missed periods\n\n"
       << "| Loop | CPU load | p50 | p90 | p99 | p99.9 | max | late >= 1 period / 10k | missed "
          "periods / 10k |\n"
       << "|---|---|---|---|---|---|---|---|---|\n";
    for (auto it = doc["regularity"].begin(); it != doc["regularity"].end(); ++it) {
      const json& s = it.value();
      md << "| " << s["loop"].get<std::string>() << " | "
         << (s["load"].get<bool>() ? "busy loop" : "none");
      for (const char* p : {"p50", "p90", "p99", "p999", "max"})
        md << " | " << FmtSpread(s["wakeup_lateness_us"][p], 0);
      md << " | " << FmtSpread(s["late_cycles_per_10k"], 1) << " | "
         << FmtSpread(s["missed_periods_per_10k"], 1) << " |\n";
    }
    md << "\n";
  }

  if (doc.contains("allocations")) {
    md << "## Heap allocations per cycle in the loop threads (steady state)\n\n| Process | "
          "Allocations / cycle |\n|---|---|\n";
    for (auto it = doc["allocations"].begin(); it != doc["allocations"].end(); ++it) {
      md << "| " << it.key() << " | " << FmtSpread(it.value(), 3) << " |\n";
    }
    md << "\n";
  }
  if (doc.contains("memory_kb")) {
    md << "## Resident memory (kB, at the end of the steady window)\n\n| Process | VmRSS | VmHWM "
          "|\n|---|---|---|\n";
    for (auto it = doc["memory_kb"].begin(); it != doc["memory_kb"].end(); ++it) {
      md << "| " << it.key() << " | " << FmtSpread(it.value()["vm_rss_kb"], 0) << " | "
         << FmtSpread(it.value()["vm_hwm_kb"], 0) << " |\n";
    }
    md << "\n";
  }
  if (doc.contains("scaling")) {
    md << "## Scaling with slaves on one proxy\n\n";
    if (doc["scaling"].contains("missing")) {
      md << "Missing: " << doc["scaling"]["missing"].get<std::string>() << "\n\n";
    } else {
      md << "| Slaves | RT p50 (us) | RT p99 (us) | RT max (us) | lost | proxy CPU/cycle (us) "
            "|\n|---|---|---|---|---|---|\n";
      for (const json& r : doc["scaling"]["runs"]) {
        md << "| " << r["slaves"] << " | " << FmtSpread(r["summary"]["round_trip_us"]["p50"], 0)
           << " | " << FmtSpread(r["summary"]["round_trip_us"]["p99"], 0) << " | "
           << FmtSpread(r["summary"]["round_trip_us"]["max"], 0) << " | "
           << FmtSpread(r["summary"]["lost_samples"], 0) << " | "
           << Fmt(json(Num(r["summary"], "/responder_cpu_ns_per_cycle/median") / 1e3), 1) << " |\n";
      }
      md << "\np99 growth per added slave (geometric, 1 -> 8): "
         << Fmt(doc["scaling"]["p99_growth_per_slave_percent"], 1) << " %.\n\n";
    }
  }
  if (doc.contains("delay")) {
    md << "## Passivity under delay over DDS (" << doc["delay"]["config"].get<std::string>()
       << " through link_node)\n\n| one-way (ms) | TDPA | energy pumped into the hand (J) | "
          "max force (N) | force p-p, last 1 s before release (N) |\n|---|---|---|---|---|\n";
    for (const json& r : doc["delay"]["runs"]) {
      md << "| " << Fmt(r["delay_ms"], 0) << " | " << (r["tdpa"].get<bool>() ? "on" : "off")
         << " | " << Fmt(r.value("energy_pumped_J", json(nullptr)), 4) << " | "
         << Fmt(r.value("max_force_N", json(nullptr)), 2) << " | "
         << Fmt(r.value("late_force_pp_N", json(nullptr)), 3) << " |\n";
    }
    md << "\n";
  }
  md << "Raw data: `raw/` (Google Benchmark JSON, each loop's --stats-json, logs).\n";
}

}  // namespace teleop::tools::benchmarks
