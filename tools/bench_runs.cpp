// `teleop bench`: the processes of one run (bench.hpp): Google Benchmark programs, master_node +
// proxy_node (+ slaves) against raw_pingpong, the bare loop; each with its CPU time, heap
// allocations (build/bench/libteleop_alloc_counter.so, LD_PRELOAD) and memory.
#include "bench.hpp"
#include "hosts.hpp"

#include <teleop/bench/alloc_counter.hpp>
#include <teleop/config/config.hpp>
#include <teleop/rt/process.hpp>
#include <teleop/rt/realtime.hpp>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <ctime>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <thread>

namespace teleop::tools::benchmarks {

namespace {

using Clock = std::chrono::steady_clock;
using Child = rt::ChildProcess;

void SleepS(double s) {
  if (s > 0) std::this_thread::sleep_for(std::chrono::duration<double>(s));
}

/// A busy-loop process (the CPU load of the regularity runs), bounded in time: it exits by
/// itself after `seconds` even if this process dies.
class BusyLoad {
 public:
  explicit BusyLoad(double seconds) {
    pid_ = fork();
    if (pid_ == 0) {
      timespec ts{};
      clock_gettime(CLOCK_MONOTONIC, &ts);
      const double until = static_cast<double>(ts.tv_sec) + ts.tv_nsec * 1e-9 + seconds;
      volatile double x = 0.0;
      for (;;) {
        for (int i = 0; i < 100000; ++i) x = x + 1.0;
        clock_gettime(CLOCK_MONOTONIC, &ts);
        if (static_cast<double>(ts.tv_sec) + ts.tv_nsec * 1e-9 > until) _exit(0);
      }
    }
    if (pid_ < 0) throw std::runtime_error("cannot fork the CPU load process");
  }
  ~BusyLoad() {
    kill(pid_, SIGKILL);
    int status = 0;
    waitpid(pid_, &status, 0);
  }
  BusyLoad(const BusyLoad&) = delete;
  BusyLoad& operator=(const BusyLoad&) = delete;

 private:
  pid_t pid_ = -1;
};

/// CPU time of the process's main thread (the control loop of every node), ns; -1 if unknown.
long long MainThreadCpuNs(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/task/" + std::to_string(pid) + "/schedstat");
  long long ns = -1;
  if (!(in >> ns)) return -1;
  return ns;
}

/// VmRSS and VmHWM of a process, kB (-1 when unreadable).
json Memory(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  long long rss = -1, hwm = -1;
  while (std::getline(in, line)) {
    if (line.rfind("VmRSS:", 0) == 0) rss = std::atoll(line.c_str() + 6);
    if (line.rfind("VmHWM:", 0) == 0) hwm = std::atoll(line.c_str() + 6);
  }
  return {{"vm_rss_kb", rss}, {"vm_hwm_kb", hwm}};
}

std::string Tag(const RunSpec& r, int counter) {
  std::string t = r.kind + (r.udp_only ? "_udp" : "_shm");
  if (r.load) t += "_load";
  if (r.slaves > 0) t += "_" + std::to_string(r.slaves) + "slaves";
  if (!r.keystore.empty()) t += "_secure";
  if (r.observers) t += "_observed";
  if (r.realtime) t += "_rt";
  return t + "_" + std::to_string(counter);
}

/// The run's configuration file under raw/.
fs::path WriteConfig(const Settings& s, const std::string& tag, const std::string& name_space,
                     bool udp_only, int slaves) {
  const fs::path demo = fs::path(s.config_dir) / "demo.yaml";
  const std::string base = ReadText(demo);
  if (base.empty()) throw std::runtime_error(demo.string() + " not found");
  const fs::path path = s.raw / (tag + ".yaml");
  std::ofstream(path) << BenchConfigYaml(base, demo.string(), s.domain, name_space, udp_only,
                                         slaves);
  return path;
}

}  // namespace

double NowS() { return std::chrono::duration<double>(Clock::now().time_since_epoch()).count(); }

std::string ReadText(const fs::path& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string LoadAverage() {
  std::ifstream in("/proc/loadavg");
  std::string a, b, c;
  in >> a >> b >> c;
  return a + " " + b + " " + c;
}

std::string BenchConfigYaml(const std::string& base_yaml, const std::string& origin, int domain,
                            const std::string& name_space, bool udp_only, int slaves) {
  YAML::Node root = YAML::Load(base_yaml);
  YAML::Node dds(YAML::NodeType::Map);
  dds["domain"] = domain;
  dds["namespace"] = name_space;
  dds["udp_only"] = udp_only;
  root["dds"] = dds;
  if (slaves > 0) {
    YAML::Node list(YAML::NodeType::Sequence);
    for (int i = 1; i <= slaves; ++i) {
      YAML::Node slave(YAML::NodeType::Map);
      slave["id"] = i;
      list.push_back(slave);
    }
    root["slaves"] = list;
  }
  YAML::Emitter out;
  out << root;
  const std::string text = std::string(out.c_str()) + "\n";
  config::LoadConfigText(text, origin + " (teleop bench overrides)");  // Throws on a bad key.
  return text;
}

json RunGoogleBenchmark(const Settings& s, const std::string& name) {
  const fs::path program = fs::path(s.bench_dir) / name;
  const fs::path out = s.raw / (name + ".json");
  if (!fs::exists(program))
    throw std::runtime_error(program.string() + " not found (build it first)");
  std::ostringstream min_time;
  min_time << s.core_min_time;
  std::cout << "  " << name << " (" << s.core_repetitions << " repetitions)..." << std::flush;
  const double t0 = NowS();
  {
    Child child(
        program.string(),
        {"--benchmark_format=json", "--benchmark_out=" + out.string(),
         "--benchmark_out_format=json",
         "--benchmark_repetitions=" + std::to_string(s.core_repetitions),
         "--benchmark_min_time=" + min_time.str(), "--benchmark_report_aggregates_only=true"},
        s.raw / (name + ".log"), {});
    if (!child.Wait(600.0)) throw std::runtime_error(name + " did not finish in 10 minutes");
    if (child.ExitCode() != 0) {
      throw std::runtime_error(name + " failed (exit " + std::to_string(child.ExitCode()) +
                               "), see " + (s.raw / (name + ".log")).string());
    }
  }
  std::cout << " " << std::fixed << std::setprecision(1) << NowS() - t0 << " s\n";
  const json doc = json::parse(ReadText(out));
  // One entry per benchmark: median / stddev / cv of real time (ns) and of its counters.
  json result = json::object();
  for (const json& b : doc.at("benchmarks")) {
    if (b.value("run_type", "") != "aggregate") continue;
    const std::string agg = b.value("aggregate_name", "");
    if (agg != "median" && agg != "stddev" && agg != "mean" && agg != "min" && agg != "max")
      continue;
    const std::string run = b.value("run_name", b.value("name", ""));
    const std::string unit = b.value("time_unit", "ns");
    const double to_ns = unit == "ns" ? 1.0 : unit == "us" ? 1e3 : unit == "ms" ? 1e6 : 1e9;
    json& entry = result[run];
    entry["repetitions"] = b.value("repetitions", s.core_repetitions);
    if (b.contains("label")) entry["label"] = b["label"];
    entry[agg + "_ns"] = b.value("real_time", kNaN) * to_ns;
    entry[agg + "_cpu_ns"] = b.value("cpu_time", kNaN) * to_ns;
    if (b.contains("real_time_factor")) entry[agg + "_real_time_factor"] = b["real_time_factor"];
  }
  result["_context"] = doc.value("context", json::object());
  return result;
}

/// One measured run: (master_node + proxy_node [+ slaves]) or (raw ping + pong). Returns the
/// measuring side's statistics plus the responder's CPU time, allocations and memory.
std::string WhyRealtimeRefused() {
  return rt::WhyFifoRefused(rt::ReadRealtimeLimits(), config::RealtimeConfig{}.master.priority);
}

RunPairs RunAlternating(Settings& s, const RunSpec& a, const RunSpec& b) {
  RunPairs out;
  for (int rep = 0; rep < s.dds_repetitions; ++rep) {
    if (rep % 2 == 0) {
      out.a.push_back(RunLoop(s, a));
      out.b.push_back(RunLoop(s, b));
    } else {
      out.b.push_back(RunLoop(s, b));
      out.a.push_back(RunLoop(s, a));
    }
  }
  return out;
}

json RunLoop(Settings& s, const RunSpec& spec) {
  const std::string tag = Tag(spec, ++s.run_counter);
  const std::string name_space =
      "bench_" + std::to_string(getpid()) + "_" + std::to_string(s.run_counter);
  const fs::path alloc_dir = s.raw / "alloc";
  fs::create_directories(alloc_dir);
  const std::string counter_lib = (fs::path(s.bench_dir) / "libteleop_alloc_counter.so").string();
  std::vector<std::string> env;
  if (fs::exists(counter_lib)) {
    env = {"LD_PRELOAD=" + counter_lib, "TELEOP_ALLOC_COUNTER_DIR=" + alloc_dir.string()};
  }
  const fs::path stats = s.raw / (tag + ".json");
  fs::remove(stats);
  const double rate_hz = 1000.0;
  const double expected_s = spec.cycles / rate_hz;
  const double timeout_s = 20.0 + 2.0 * expected_s;
  std::ostringstream timeout;
  timeout << timeout_s;
  std::cout << "  " << tag << ": " << spec.cycles << " cycles"
            << (spec.load ? " with CPU load" : "") << "..." << std::flush;
  const double t0 = NowS();

  std::unique_ptr<BusyLoad> load;
  if (spec.load) load = std::make_unique<BusyLoad>(timeout_s + 5.0);
  // kind "hosts": the master and the proxy on two emulated hosts, the Discovery Server
  // (tools/hosts.hpp); outlives the children.
  // kind "datagram": the same hosts, the operator's behind link_node's datagram relay at delay 0.
  std::unique_ptr<EmulatedHosts> hosts;
  if (spec.kind == "hosts" || spec.kind == "datagram") {
    config::HostsConfig h;
    h.list = {{"operator", {"master"}, 0}, {"lab", {"proxy", "slaves"}, 0}};
    hosts = std::make_unique<EmulatedHosts>(h, spec.kind == "datagram" ? "operator" : "");
    hosts->StartDiscovery();
  }
  auto start = [&](const std::string& program, const std::vector<std::string>& args,
                   const fs::path& log, const char* host) {
    if (!hosts) return std::make_unique<Child>(program, args, log, env);
    std::vector<std::string> host_env = env;
    for (std::string& variable : hosts->Environment(host)) host_env.push_back(variable);
    return std::make_unique<Child>(ChildProgram(),
                                   ChildCommand(hosts->Namespace(host), SIGTERM, program, args),
                                   log, host_env);
  };
  std::vector<std::unique_ptr<Child>> responders;  // proxy / pong first, then slaves.
  std::unique_ptr<Child> measurer;
  std::unique_ptr<Child> emulator;       // kind "link": link_node at delay 0 (docs/link.md).
  std::shared_ptr<Observers> observers;  // spec.observers: view + client, recorder.
  if (spec.kind == "nodes" || spec.kind == "link" || spec.kind == "hosts" ||
      spec.kind == "datagram") {
    const fs::path config =
        WriteConfig(s, tag, name_space, spec.udp_only, std::max(spec.slaves, 1));
    std::vector<std::string> common = {"--config", config.string(), "--log-level", "warn"};
    if (spec.realtime) common.push_back("--realtime");
    if (!spec.keystore.empty()) common.insert(common.end(), {"--secure", spec.keystore});
    // "link": the master in the configuration's domain, the proxy and the slaves in the next
    // one, link_node between them with the default link section (no impairment).
    std::vector<std::string> far = common;
    if (spec.kind == "link") {
      const std::string domain_b = std::to_string(s.domain + 1);
      std::vector<std::string> args = common;
      args.insert(args.end(), {"--domain-b", domain_b});
      emulator = start(s.bin_dir + "/link_node", args, s.raw / (tag + "_link.log"), "lab");
      far.insert(far.end(), {"--domain", domain_b});
    }
    if (spec.kind == "datagram") {
      // Its packet sockets in the bridge's namespace, its participant on the lab's host.
      std::vector<std::string> args = common;
      args.insert(args.end(),
                  {"--datagrams", hosts->RelayPorts(), "--dds-netns", hosts->Namespace("lab")});
      std::vector<std::string> link_env = env;
      for (std::string& variable : hosts->Environment("lab")) link_env.push_back(variable);
      emulator = std::make_unique<Child>(
          ChildProgram(),
          ChildCommand(hosts->SwitchNamespace(), SIGTERM, s.bin_dir + "/link_node", args),
          s.raw / (tag + "_link.log"), link_env);
    }
    responders.push_back(
        start(s.bin_dir + "/proxy_node", far, s.raw / (tag + "_proxy.log"), "lab"));
    for (int i = 1; i <= spec.slaves; ++i) {
      std::vector<std::string> args = far;
      args.insert(args.end(), {"--slave-id", std::to_string(i)});
      responders.push_back(start(s.bin_dir + "/slave_node", args,
                                 s.raw / (tag + "_slave" + std::to_string(i) + ".log"), "lab"));
    }
    if (spec.observers) observers = StartObservers(s, tag, config);
    std::vector<std::string> args = common;
    args.insert(args.end(), {"--stats-json", stats.string(), "--stats-cycles",
                             std::to_string(spec.cycles), "--duration", timeout.str()});
    measurer = start(s.bin_dir + "/master_node", args, s.raw / (tag + "_master.log"), "operator");
  } else if (spec.kind == "setup") {
    // One setup_node: the master, the proxy and the slaves in one process (docs/deployment.md).
    // No responder process: the proxy's CPU is not sampled (its loop is not the main thread).
    const fs::path config =
        WriteConfig(s, tag, name_space, spec.udp_only, std::max(spec.slaves, 1));
    std::vector<std::string> args = {"--config", config.string(), "--log-level", "warn"};
    if (spec.realtime) args.push_back("--realtime");
    args.insert(args.end(), {"--stats-json", stats.string(), "--stats-cycles",
                             std::to_string(spec.cycles), "--duration", timeout.str()});
    measurer = start(s.bin_dir + "/setup_node", args, s.raw / (tag + "_setup.log"), "operator");
  } else {
    std::vector<std::string> common = {"--domain", std::to_string(s.domain), "--namespace",
                                       name_space};
    common.push_back(spec.udp_only ? "--udp-only" : "--shared-memory");
    if (spec.realtime) common.push_back("--realtime");
    std::vector<std::string> pong = common;
    pong.insert(pong.end(), {"--role", "pong", "--duration", timeout.str()});
    responders.push_back(std::make_unique<Child>(s.bench_dir + "/raw_pingpong", pong,
                                                 s.raw / (tag + "_pong.log"), env));
    std::vector<std::string> ping = common;
    ping.insert(ping.end(), {"--role", "ping", "--stats-json", stats.string(), "--cycles",
                             std::to_string(spec.cycles), "--duration", timeout.str()});
    measurer = std::make_unique<Child>(s.bench_dir + "/raw_pingpong", ping,
                                       s.raw / (tag + "_ping.log"), env);
  }

  // A steady window of the responders (the measurer reports its own): from 2.5 s after the start
  // (discovery and warm-up done) to just before the measurer can have finished.
  const double window_start = std::min(2.5, 0.5 * expected_s);
  const double window_end = std::max(window_start + 0.5, expected_s);
  auto sample = [&](std::vector<long long>& cpu, std::vector<bench::AllocSnapshot>& allocs) {
    for (auto& r : responders) {
      cpu.push_back(MainThreadCpuNs(r->pid()));
      allocs.push_back(bench::ReadAllocCounters(alloc_dir.string(), r->pid()));
    }
  };
  std::vector<long long> cpu0, cpu1;
  std::vector<bench::AllocSnapshot> alloc0, alloc1;
  SleepS(t0 + window_start - NowS());
  const double w0 = NowS();
  sample(cpu0, alloc0);
  SleepS(t0 + window_end - NowS());
  const double w1 = NowS();
  sample(cpu1, alloc1);
  json memory = json::object();
  memory[measurer->name() == "raw_pingpong" ? "ping"
         : spec.kind == "setup"             ? "setup_node"
                                            : "master_node"] = Memory(measurer->pid());
  for (std::size_t i = 0; i < responders.size(); ++i) {
    const std::string who = spec.kind == "raw" ? "pong"
                            : i == 0           ? "proxy_node"
                                               : "slave_node_" + std::to_string(i);
    memory[who] = Memory(responders[i]->pid());
  }
  const bool finished = measurer->Wait(timeout_s + 5.0 - (NowS() - t0));
  if (!finished) measurer->Stop(SIGINT, 3.0);
  json observed = observers ? StopObservers(*observers) : json();
  for (auto& r : responders) r->Stop(SIGINT, 3.0);
  if (emulator) {
    memory["link_node"] = Memory(emulator->pid());
    emulator->Stop(SIGINT, 3.0);
  }
  load.reset();

  json run;
  run["tag"] = tag;
  run["kind"] = spec.kind;
  run["udp_only"] = spec.udp_only;
  run["load"] = spec.load;
  run["slaves"] = spec.slaves;
  run["secure"] = !spec.keystore.empty();
  run["realtime"] = spec.realtime;
  run["memory_kb"] = memory;
  if (observers) run["observers"] = observed;
  if (fs::exists(stats)) {
    run["stats"] = json::parse(ReadText(stats));
  } else {
    run["error"] = "no statistics written (exit " + std::to_string(measurer->ExitCode()) +
                   "), see " + (s.raw / (tag + "_*.log")).string();
  }
  const double window_cycles = (w1 - w0) * rate_hz;
  json resp = json::array();
  for (std::size_t i = 0; i < responders.size(); ++i) {
    json r;
    r["program"] = responders[i]->name();
    r["window_s"] = w1 - w0;
    r["cpu_ns_per_cycle"] = cpu0[i] >= 0 && cpu1[i] >= 0
                                ? json(static_cast<double>(cpu1[i] - cpu0[i]) / window_cycles)
                                : json(nullptr);
    if (alloc0[i].valid && alloc1[i].valid) {
      r["main_thread_allocations"] = alloc1[i].main_thread - alloc0[i].main_thread;
      r["main_thread_allocations_per_cycle"] =
          static_cast<double>(alloc1[i].main_thread - alloc0[i].main_thread) / window_cycles;
      r["process_allocations_per_cycle"] =
          static_cast<double>(alloc1[i].total - alloc0[i].total) / window_cycles;
    }
    resp.push_back(r);
  }
  run["responders"] = resp;
  if (run.contains("stats")) {
    const json& st = run["stats"];
    std::cout << std::fixed << " p50 " << std::setprecision(0)
              << Num(st, "/round_trip/p50_ns") / 1e3 << " us, p99 "
              << Num(st, "/round_trip/p99_ns") / 1e3 << " us, lost " << st.value("lost_samples", 0)
              << " (" << std::setprecision(1) << NowS() - t0 << " s)\n";
  } else {
    std::cout << " FAILED: " << run["error"].get<std::string>() << "\n";
  }
  return run;
}

json RunBareLoop(Settings& s, bool with_load, bool realtime) {
  const std::string tag = std::string("bare_loop") + (with_load ? "_load" : "") +
                          (realtime ? "_rt" : "") + "_" + std::to_string(++s.run_counter);
  const fs::path stats = s.raw / (tag + ".json");
  std::cout << "  " << tag << ": " << s.load_cycles << " cycles..." << std::flush;
  std::unique_ptr<BusyLoad> load;
  const double timeout_s = 10.0 + 2.0 * s.load_cycles / 1000.0;
  if (with_load) load = std::make_unique<BusyLoad>(timeout_s);
  std::vector<std::string> args = {"--cycles", std::to_string(s.load_cycles), "--stats-json",
                                   stats.string()};
  if (realtime) args.push_back("--realtime");
  Child child(s.bench_dir + "/bare_loop", args, s.raw / (tag + ".log"), {});
  if (!child.Wait(timeout_s)) child.Stop(SIGINT, 3.0);
  load.reset();
  json run;
  run["tag"] = tag;
  run["load"] = with_load;
  run["realtime"] = realtime;
  if (fs::exists(stats)) {
    run["stats"] = json::parse(ReadText(stats));
    std::cout << std::fixed << " lateness p99 " << std::setprecision(0)
              << Num(run["stats"], "/wakeup_lateness/p99_ns") / 1e3 << " us\n";
  } else {
    run["error"] = "bare_loop wrote no statistics";
    std::cout << " FAILED\n";
  }
  return run;
}

json HostsOffsetRun(Settings& s) {
  const std::string tag = "hosts_offset_" + std::to_string(++s.run_counter);
  const fs::path demo = fs::path(s.config_dir) / "demo.yaml";
  const fs::path config = s.raw / (tag + ".yaml");
  std::ofstream(config) << BenchConfigYaml(ReadText(demo), demo.string(), s.domain,
                                           "bench_" + std::to_string(getpid()) + "_" + tag, true, 1)
                        << "\nhosts:\n  list:\n"
                        << "    - {name: operator, nodes: [master], monotonic_offset_s: 1000}\n"
                        << "    - {name: lab, nodes: [proxy, slaves]}\n";
  const double duration = 3.0 + s.cycles / 1000.0;
  std::ostringstream d;
  d << duration;
  const fs::path log = s.raw / (tag + ".log");
  std::cout << "  " << tag << ": teleop launch on two emulated hosts, the master's clock +1000 s, "
            << d.str() << " s..." << std::flush;
  Child launch(s.bin_dir + "/teleop",
               {"launch", config.string(), "--duration", d.str(), "--insecure"}, log, {});
  json result;
  if (!launch.Wait(duration + 30.0)) launch.Stop(SIGINT, 5.0);
  const std::string text = ReadText(log);
  const std::string label = "clock master<-proxy: offset ";
  const std::size_t at = text.find(label);
  if (launch.ExitCode() != 0 || at == std::string::npos) {
    result["error"] = "teleop launch failed (exit " + std::to_string(launch.ExitCode()) +
                      "), see " + log.string();
    std::cout << " failed\n";
    return result;
  }
  double offset_s = kNaN, delay_ms = kNaN, uncertainty_ms = kNaN;
  std::sscanf(text.c_str() + at + label.size(), "%lf s, one-way delay %lf ms, uncertainty %lf ms",
              &offset_s, &delay_ms, &uncertainty_ms);
  // The proxy's clock minus the master's: -1000 s exactly (a time namespace's whole seconds).
  result["true_offset_s"] = -1000.0;
  result["estimate_s"] = offset_s;
  result["error_us"] = std::abs(offset_s + 1000.0) * 1e6;
  result["one_way_delay_ms"] = delay_ms;
  result["uncertainty_ms"] = uncertainty_ms;
  std::cout << " error " << std::abs(offset_s + 1000.0) * 1e6 << " us\n";
  return result;
}

bool SlavesReady(const Settings& s, std::string& why) {
  const std::string program = s.bin_dir + "/slave_node";
  if (!fs::exists(program)) {
    why = program + " not built";
    return false;
  }
  const fs::path log = s.raw / "slave_node_help.log";
  Child help(program, {"--help"}, log, {});
  help.Wait(10.0);
  if (ReadText(log).find("--slave-id") == std::string::npos) {
    why = "slave_node has no --slave-id option yet";
    return false;
  }
  return true;
}

}  // namespace teleop::tools::benchmarks
