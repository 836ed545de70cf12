// `teleop launch`: the nodes of one configuration as child processes, the monitor's status line
// and report, and the relay that keeps steering commands alive for a restarted proxy.
// Over 500 lines: the launch is one sequence (validate, keystore, place on hosts, start in order,
// monitor, report, stop) whose steps share the placement and the children; the monitor and the
// hosts are in their own files (monitor.hpp, hosts.cpp).
#include "hosts.hpp"
#include "install_dirs.hpp"
#include "launch.hpp"
#include "monitor.hpp"

#include <teleop/config/config.hpp>
#include <teleop/dds/node_main.hpp>
#include <teleop/dds/participant.hpp>
#include <teleop/dds/security.hpp>
#include <teleop/rt/clock.hpp>
#include <teleop/rt/process.hpp>
#include <teleop/rt/signals.hpp>

#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <memory>
#include <mutex>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace teleop::tools {

namespace {

namespace fs = std::filesystem;
using namespace teleop_msgs::msg;

/// Keeps the newest fixture command and trajectory alive (transient-local) for late-joining or
/// restarted proxies, after the `teleop fixture|trajectory` process that issued them has exited.
///
/// The listeners never write: Fast DDS delivers a write in-process, synchronously, to the readers
/// of the same participant, this relay's own reader included, so a write from inside a listener
/// re-enters that reader while its listener holds it (it deadlocked: docs/dds.md, "The launcher's
/// relay"). A listener only keeps the newest revision in a one-slot mailbox per topic and wakes
/// the relay's own thread, which writes with no lock held.
class Relay {
 public:
  explicit Relay(dds::Participant& p) {
    fixture_writer_ = p.MakeWriter<FixtureCommand>();
    trajectory_writer_ = p.MakeWriter<Trajectory>();
    thread_ = std::thread([this] { Run(); });
    fixture_reader_ =
        p.MakeReader<FixtureCommand>([this](const FixtureCommand& m) { Offer(fixture_, m); });
    trajectory_reader_ =
        p.MakeReader<Trajectory>([this](const Trajectory& m) { Offer(trajectory_, m); });
  }
  ~Relay() {
    trajectory_reader_.reset();
    fixture_reader_.reset();
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
    }
    wake_.notify_one();
    thread_.join();
    trajectory_writer_.reset();
    fixture_writer_.reset();
  }
  Relay(const Relay&) = delete;
  Relay& operator=(const Relay&) = delete;

 private:
  /// The newest revision seen of one topic and, until the thread writes it, the sample.
  template <typename Msg>
  struct Mailbox {
    std::uint64_t revision = 0;
    std::optional<Msg> pending;
  };

  /// Listener side: copies a newer revision into the mailbox (the relay's own re-publication
  /// comes back here with the same revision and is dropped).
  template <typename Msg>
  void Offer(Mailbox<Msg>& box, const Msg& m) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (m.revision() <= box.revision) return;
      box.revision = m.revision();
      box.pending = m;
    }
    wake_.notify_one();
  }

  void Run() {
    std::unique_lock<std::mutex> lock(mutex_);
    for (;;) {
      wake_.wait(lock, [this] { return stop_ || fixture_.pending || trajectory_.pending; });
      if (stop_) return;
      std::optional<FixtureCommand> fixture;
      std::optional<Trajectory> trajectory;
      fixture.swap(fixture_.pending);
      trajectory.swap(trajectory_.pending);
      lock.unlock();
      if (fixture) fixture_writer_->Write(*fixture);
      if (trajectory) trajectory_writer_->Write(*trajectory);
      lock.lock();
    }
  }

  std::mutex mutex_;
  std::condition_variable wake_;
  bool stop_ = false;
  Mailbox<FixtureCommand> fixture_;
  Mailbox<Trajectory> trajectory_;
  std::unique_ptr<dds::Writer<FixtureCommand>> fixture_writer_;
  std::unique_ptr<dds::Writer<Trajectory>> trajectory_writer_;
  std::thread thread_;
  std::unique_ptr<dds::Reader<FixtureCommand>> fixture_reader_;
  std::unique_ptr<dds::Reader<Trajectory>> trajectory_reader_;
};

/// A node started by `teleop launch` (its output is the launcher's).
struct Node {
  std::string name;  // "slave_node 1", "proxy_node", "master_node".
  std::unique_ptr<rt::ChildProcess> process;
};

/// Decides the security of a launch (docs/security.md) and returns the line that says it.
/// --insecure: off (refused when the file sets dds.security_dir: the nodes would read it); an
/// explicit keystore (--secure DIR, dds.security_dir): used as it is, every role of the setup
/// checked; else the keystore kept for the domain and namespace, created or re-created as needed
/// (dds::PrepareKeystore), and `dds_cfg.security_dir` set to it.
std::string PrepareSecurity(const config::TeleopConfig& cfg, const DdsOptions& options,
                            config::DdsConfig& dds_cfg) {
  if (options.insecure) {
    if (!cfg.dds.security_dir.empty()) {
      throw config::ConfigError("--insecure: the configuration sets dds.security_dir: '" +
                                cfg.dds.security_dir +
                                "', which the nodes would use; remove "
                                "the key from the file, or launch without --insecure");
    }
    return "security OFF (--insecure): any participant on domain " +
           std::to_string(dds_cfg.domain) + ", namespace '" + dds_cfg.name_space +
           "' can read every topic and command the nodes";
  }
  // Who runs where: with the topic relay the proxy and the slaves in domain B (link.domain).
  const bool topic_relay = cfg.link.enabled && cfg.link.relay == "topics";
  const int far_domain = topic_relay ? cfg.link.domain : dds_cfg.domain;
  std::vector<std::pair<dds::SecurityRole, int>> roles = {
      {{dds::RoleKind::kMaster, 0}, dds_cfg.domain},
      {{dds::RoleKind::kProxy, 0}, far_domain},
      {{dds::RoleKind::kLaunch, 0}, dds_cfg.domain}};
  for (const config::SlaveConfig& slave : cfg.slaves) {
    roles.push_back({{dds::RoleKind::kSlave, slave.id}, far_domain});
  }
  if (cfg.link.enabled) {
    roles.push_back({{dds::RoleKind::kLink, 0}, dds_cfg.domain});
    if (topic_relay) roles.push_back({{dds::RoleKind::kLink, 0}, far_domain});
  }
  if (!dds_cfg.security_dir.empty()) {
    for (const auto& [role, domain] : roles) {
      dds::CheckKeystore(dds_cfg.security_dir, role, domain);
    }
    return "security on: keystore " + dds_cfg.security_dir + " (given; every role checked)";
  }
  const std::string dir = dds::DefaultKeystoreDir(dds_cfg.domain, dds_cfg.name_space);
  dds::KeystoreOptions keys;
  keys.slave_ids.clear();
  for (const config::SlaveConfig& slave : cfg.slaves) keys.slave_ids.push_back(slave.id);
  keys.domain = dds_cfg.domain;
  keys.link = cfg.link.enabled;
  keys.link_domain = topic_relay ? cfg.link.domain : -1;
  keys.name_space = dds_cfg.name_space;
  dds::PreparedKeystore prepared;
  try {
    prepared = dds::PrepareKeystore(dir, keys);
  } catch (const dds::SecurityError& error) {
    throw dds::SecurityError(std::string(error.what()) +
                             "\n(the keystore teleop launch keeps "
                             "for this domain and namespace: remove " +
                             dir +
                             " and launch "
                             "again to create a new one, or give --secure DIR or --insecure)");
  }
  dds_cfg.security_dir = dir;
  using Action = dds::PreparedKeystore::Action;
  const std::string what = prepared.action == Action::kCreated ? "created now"
                           : prepared.action == Action::kRecreated
                               ? "re-created: it had " + prepared.reason
                               : "found";
  return "security on: keystore " + dir + " (" + what + ")";
}

/// link.enabled (docs/link.md): `args` with the domain replaced, for the nodes of domain B.
std::vector<std::string> OnDomain(std::vector<std::string> args, int domain) {
  for (std::size_t i = 0; i + 1 < args.size(); ++i) {
    if (args[i] == "--domain") args[i + 1] = std::to_string(domain);
  }
  return args;
}

/// TELEOP_CLOCK_OFFSETS="master=1000,proxy=-1000,slave=0,slave:2=5" (integer seconds): each node
/// named runs in its own time namespace, its CLOCK_MONOTONIC that many seconds from the
/// launcher's (nodes "on other hosts" on one machine: docs/deployment.md, "Clocks"). `slave`
/// applies to every slave, `slave:ID` to one (it wins). Returns the environment entry of `node`
/// ("" for none); a malformed variable is a ConfigError naming it, the expected and the found.
constexpr const char* kClockOffsetsVariable = "TELEOP_CLOCK_OFFSETS";
std::string ClockOffsetFor(const std::string& node, int slave_id) {
  const char* text = std::getenv(kClockOffsetsVariable);
  if (text == nullptr) return "";
  std::string found, any_slave;
  std::stringstream list(text);
  std::string item;
  while (std::getline(list, item, ',')) {
    if (item.empty()) continue;
    const std::size_t eq = item.find('=');
    const std::string key = item.substr(0, eq);
    const std::string value = eq == std::string::npos ? "" : item.substr(eq + 1);
    char* end = nullptr;
    const long long seconds = std::strtoll(value.c_str(), &end, 10);
    const bool known = key == "master" || key == "proxy" || key == "slave" ||
                       (key.rfind("slave:", 0) == 0 && key.size() > 6);
    if (!known || value.empty() || *end != '\0' || seconds < -1'000'000 || seconds > 1'000'000) {
      throw config::ConfigError(std::string(kClockOffsetsVariable) +
                                ": expected entries master=S, proxy=S, slave=S or slave:ID=S "
                                "(integer seconds in [-1000000, 1000000]) separated by commas, "
                                "found '" +
                                item + "'");
    }
    if (key == node) found = value;
    if (key == "slave") any_slave = value;
    if (node == "slave" && key == "slave:" + std::to_string(slave_id)) return value;
  }
  if (node == "slave" && found.empty()) return any_slave;
  return found;
}

std::vector<std::string> ClockEnvironment(const std::string& offset, const std::string& name) {
  if (offset.empty()) return {};
  std::cerr << "teleop launch: " << name << " in its own time namespace, CLOCK_MONOTONIC "
            << (offset[0] == '-' ? "" : "+") << offset << " s (" << kClockOffsetsVariable << ")\n";
  return {std::string(dds::kMonotonicOffsetVariable) + "=" + offset};
}

/// Where and how the children run: on emulated hosts (config key `hosts`, tools/hosts.hpp) or
/// as plain processes here; in both cases through teleop_netns_exec, so that they end with the
/// launcher (SIGTERM when it dies, even by SIGKILL).
class Placement {
 public:
  /// `datagrams`: link.relay datagrams, the master's host behind the datagram relay.
  Placement(const config::HostsConfig& hosts, config::DdsConfig& dds_cfg, bool datagrams)
      : hosts_cfg_(hosts), datagrams_(datagrams) {
    if (!hosts.enabled()) {
      try {
        RemoveStaleHosts();  // What a SIGKILLed launcher with hosts left behind.
      } catch (const std::exception& error) {
        std::cerr << "teleop launch: " << error.what() << "\n";
      }
      return;
    }
    if (std::getenv(kClockOffsetsVariable) != nullptr) {
      throw config::ConfigError(std::string(kClockOffsetsVariable) +
                                ": expected unset with a `hosts` section (each host's clock is "
                                "its hosts.list[i].monotonic_offset_s), found '" +
                                std::getenv(kClockOffsetsVariable) + "'");
    }
    // Between hosts there is no shared memory: UDP unicast only, discovery by the static peers
    // or the server (hosts.discovery).
    dds_cfg.udp_only = true;
    hosts_ = std::make_unique<EmulatedHosts>(
        hosts, datagrams ? config::HostOf(hosts, "master")->name : std::string());
    hosts_->StartDiscovery();
    // The launcher (its monitor and relay) lives on hosts.launcher (default: the proxy's host),
    // and discovers like every node (dds/src/participant.cpp).
    const std::string home = config::LauncherHost(hosts)->name;
    hosts_->Enter(home);
    hosts_->SetEnvironment(home);
    std::cerr << "teleop launch: emulated hosts (network namespaces on a private bridge):\n"
              << hosts_->Describe();
  }

  bool Emulated() const { return hosts_ != nullptr; }

  /// Starts `program` as `node` ("master", "proxy", "link", "slave:ID").
  std::unique_ptr<rt::ChildProcess> Start(const std::string& node, const fs::path& program,
                                          const std::vector<std::string>& args,
                                          const std::string& name) const {
    std::string netns = "-";
    std::vector<std::string> env;
    std::vector<std::string> all_args = args;
    if (hosts_) {
      const config::HostConfig* host = config::HostOf(hosts_cfg_, node);
      netns = hosts_->Namespace(host->name);
      if (node == "link" && datagrams_) {
        // Its packet sockets on the bridge's namespace, its participant on its host's.
        all_args.insert(all_args.end(),
                        {"--datagrams", hosts_->RelayPorts(), "--dds-netns", netns});
        netns = hosts_->SwitchNamespace();
      }
      if (host->monotonic_offset_s != 0) {
        env.push_back(std::string(dds::kMonotonicOffsetVariable) + "=" +
                      std::to_string(host->monotonic_offset_s));
      }
      for (std::string& variable : hosts_->Environment(host->name)) env.push_back(variable);
    } else if (node != "link") {
      const bool slave = node.rfind("slave:", 0) == 0;
      env = ClockEnvironment(
          ClockOffsetFor(slave ? "slave" : node, slave ? std::stoi(node.substr(6)) : 0), name);
    }
    return std::make_unique<rt::ChildProcess>(
        ChildProgram(), ChildCommand(netns, SIGTERM, program.string(), all_args), "", env);
  }

 private:
  const config::HostsConfig hosts_cfg_;
  const bool datagrams_;
  std::unique_ptr<EmulatedHosts> hosts_;
};

}  // namespace

int Launch(const std::string& config_arg, const DdsOptions& options, double duration,
           const std::string& record_csv, bool realtime, bool one_process) {
  fs::path config_path = config_arg;
  if (config_arg.empty()) {
    config_path = "config/demo.yaml";
    if (!fs::exists(config_path)) config_path = ConfigDir() + "/demo.yaml";
  }
  if (!fs::exists(config_path)) {
    throw config::ConfigError("configuration file " + config_path.string() + " not found");
  }
  config_path = fs::absolute(config_path);
  const config::TeleopConfig cfg = config::LoadConfigFile(config_path.string());
  config::DdsConfig dds_cfg = options.Resolve(cfg, config_path.string(), false);
  if (cfg.slaves.empty()) {
    throw config::ConfigError(config_path.string() +
                              ": slaves: expected at least one entry, found none");
  }
  const config::HostsConfig hosts_cfg = config::ReadHostsFile(config_path.string());
  if (hosts_cfg.enabled() && hosts_cfg.discovery_server() && !options.insecure) {
    // Tried: every client's secure builtin endpoints are refused by a plain server and nothing
    // flows; a server given an identity (fast-discovery-server -x) authenticates, but still
    // relays nothing. eProsima added the secure Discovery Server in Fast DDS 2.10.
    throw config::ConfigError(
        "hosts.discovery: expected peers for a secure launch (DDS Security through a Discovery "
        "Server needs Fast DDS 2.10; Debian 12 has 2.9), found 'server'; set discovery: peers "
        "or launch with --insecure (docs/deployment.md, \"Security across hosts\")");
  }
  if (one_process) {
    // One process has one clock and one network namespace.
    if (cfg.link.enabled) {
      throw config::ConfigError(
          "--one-process: expected link.enabled: false (the link emulator sits between "
          "processes), found true");
    }
    if (hosts_cfg.enabled()) {
      throw config::ConfigError(
          "--one-process: expected no `hosts` section (a process runs on one host), found " +
          std::to_string(hosts_cfg.list.size()) + " host(s)");
    }
    if (std::getenv(kClockOffsetsVariable) != nullptr) {
      throw config::ConfigError(std::string("--one-process: expected ") + kClockOffsetsVariable +
                                " unset (one process has one clock), found '" +
                                std::getenv(kClockOffsetsVariable) + "'");
    }
  }
  ClockOffsetFor("master", 0);  // A malformed TELEOP_CLOCK_OFFSETS fails before anything starts.
  const std::string security = PrepareSecurity(cfg, options, dds_cfg);

  std::vector<std::string> args = {"--config",    config_path.string(),
                                   "--domain",    std::to_string(dds_cfg.domain),
                                   "--namespace", dds_cfg.name_space};
  args.push_back(dds_cfg.udp_only ? "--udp-only" : "--shared-memory");
  if (!dds_cfg.security_dir.empty()) {
    args.push_back("--secure");
    args.push_back(dds_cfg.security_dir);
  }
  const bool secure = !dds_cfg.security_dir.empty();
  if (realtime || cfg.realtime.enabled) {
    // What the nodes will be granted (docs/realtime.md); refused: they run SCHED_OTHER.
    const rt::RealtimeLimits limits = rt::ReadRealtimeLimits();
    const std::string why = rt::WhyFifoRefused(limits, cfg.realtime.master.priority);
    if (why.empty()) {
      if (realtime) args.push_back("--realtime");
      std::cerr << "teleop launch: real-time options on: loops SCHED_FIFO (master "
                << cfg.realtime.master.priority << ", proxy " << cfg.realtime.proxy.priority
                << ", slaves " << cfg.realtime.slave.priority << "), DDS threads "
                << (one_process ? std::string("SCHED_OTHER (setup_node)")
                                : std::to_string(cfg.realtime.master.dds_priority))
                << (cfg.realtime.lock_memory ? ", mlockall" : "") << " (docs/realtime.md)\n";
    } else {
      std::cerr << "teleop launch: real-time options refused: " << why
                << "; the nodes run SCHED_OTHER\n";
    }
  }
  const fs::path bin = rt::ExecutableDir();
  for (const char* node : {"master_node", "proxy_node", "slave_node", "link_node",
                           "teleop_netns_exec", "setup_node"}) {
    if (std::string(node) == "link_node" && !cfg.link.enabled) continue;
    if (std::string(node) == "setup_node" && !one_process) continue;
    if (!fs::exists(bin / node)) {
      throw std::runtime_error((bin / node).string() + " not found: build all targets first");
    }
  }

  rt::InstallStopHandlers();
  const bool datagrams = cfg.link.enabled && cfg.link.relay == "datagrams";
  const Placement placement(hosts_cfg, dds_cfg, datagrams);
  for (std::string& arg : args) {
    if (placement.Emulated() && arg == "--shared-memory") arg = "--udp-only";
  }
  dds::Participant participant(dds_cfg, "teleop_launch");
  auto monitor = std::make_unique<Monitor>(participant, !record_csv.empty());
  auto relay = std::make_unique<Relay>(participant);

  std::cerr << "teleop launch: " << config_path.string() << " (" << Describe(dds_cfg)
            << (dds_cfg.udp_only ? ", UDP only" : ", shared memory + UDP") << ")\n";
  std::cerr << "teleop launch: " << security << "\n";
  std::vector<Node> children;
  // With link.enabled the master stays in domain A (the launcher's, and the CLI's) and the
  // proxy and the slaves run in domain B, link_node between them (docs/link.md).
  const std::vector<std::string> master_args = args;
  if (datagrams) {
    // One domain; the relay joins the master's host to the bridge (docs/link.md, "Datagrams").
    children.push_back(
        {"link_node", placement.Start("link", bin / "link_node", args, "link_node")});
    std::cerr << "teleop launch: link emulator: datagram relay between the master's host and the "
                 "bridge, domain "
              << dds_cfg.domain << "\n";
  } else if (cfg.link.enabled) {
    std::vector<std::string> link_args = args;
    link_args.push_back("--domain-b");
    link_args.push_back(std::to_string(cfg.link.domain));
    children.push_back(
        {"link_node", placement.Start("link", bin / "link_node", link_args, "link_node")});
    args = OnDomain(args, cfg.link.domain);
    std::cerr << "teleop launch: link emulator between domain " << dds_cfg.domain
              << " (master) and " << cfg.link.domain << " (proxy, slaves)\n";
  }
  if (one_process) {
    children.push_back(
        {"setup_node", placement.Start("proxy", bin / "setup_node", args, "setup_node")});
    std::cerr << "teleop launch: one process (setup_node): the master, the proxy and "
              << cfg.slaves.size() << " slave(s)\n";
  }
  // One slave_node per `slaves` entry, then the proxy, then the master.
  for (const config::SlaveConfig& slave :
       one_process ? std::vector<config::SlaveConfig>{} : cfg.slaves) {
    std::vector<std::string> slave_args = args;
    slave_args.push_back("--slave-id");
    slave_args.push_back(std::to_string(slave.id));
    const std::string name = "slave_node " + std::to_string(slave.id);
    children.push_back({name, placement.Start("slave:" + std::to_string(slave.id),
                                              bin / "slave_node", slave_args, name)});
  }
  std::cerr << "teleop launch: " << cfg.slaves.size() << " slave(s):";
  for (const config::SlaveConfig& slave : cfg.slaves) {
    std::cerr << " id " << slave.id << " scale " << core::FormatVector(slave.channel.scaling.scale)
              << " force scale " << slave.channel.coupling.force_scale
              << (slave.wall.enabled ? " (wall)" : "") << ";";
  }
  std::cerr << "\n";
  auto spawn = [&](const char* node, const char* role) {
    children.push_back({node, placement.Start(role, bin / node, args, node)});
  };
  if (!one_process) {
    spawn("proxy_node", "proxy");
    // The master starts once every slave hears the proxy (at most 5 s), so each slave takes its
    // anchor where the proxy starts: the simulated master holds still until its loop closes.
    // (In one setup_node they start together; the master holds still just the same.)
    const std::int64_t wait_until = rt::MonotonicNs() + 5'000'000'000LL;
    while (!monitor->SlavesHearProxy(cfg.slaves) && rt::MonotonicNs() < wait_until &&
           !rt::StopRequested()) {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    if (!monitor->SlavesHearProxy(cfg.slaves)) {
      std::cerr << "teleop launch: not every slave hears the proxy after 5 s; starting the master "
                   "anyway\n";
    }
    children.push_back({"master_node", placement.Start("master", bin / "master_node", master_args,
                                                       "master_node")});
  }
  if (cfg.ros2_mirror.enabled) {  // `teleop ros2-mirror` on the master's domain (docs/ros2.md).
    std::vector<std::string> mirror_args = master_args;
    mirror_args.insert(mirror_args.begin(), "ros2-mirror");
    // Secure: it reads with the keystore and writes the mirrors in the clear (docs/ros2.md).
    if (!secure) mirror_args.push_back("--insecure");
    children.push_back(
        {"ros2-mirror", placement.Start("master", bin / "teleop", mirror_args, "ros2-mirror")});
  }

  const bool tty = isatty(STDERR_FILENO) != 0;
  const std::int64_t start = rt::MonotonicNs();
  std::int64_t last_status = start;
  int exit_code = 0;
  bool stopping = false;
  std::string failure;
  while (!stopping) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    for (Node& child : children) {
      if (failure.empty() && !child.process->Running()) {
        failure = child.name + " died unexpectedly (" + child.process->DescribeExit() + ")";
        exit_code = 1;
        stopping = true;
      }
    }
    const std::int64_t now = rt::MonotonicNs();
    if (rt::StopRequested()) stopping = true;
    if (duration > 0 && static_cast<double>(now - start) * 1e-9 >= duration) stopping = true;
    const double since = static_cast<double>(now - last_status) * 1e-9;
    if (since >= (tty ? 0.5 : 1.0)) {
      last_status = now;
      const std::string line = monitor->StatusLine(since) + (secure ? " | secure" : " | INSECURE");
      if (tty) {
        std::cerr << "\r\033[K" << line << std::flush;
      } else {
        std::cerr << "[" << static_cast<int>(static_cast<double>(now - start) * 1e-9) << " s] "
                  << line << "\n";
      }
    }
  }
  if (tty) std::cerr << "\n";
  if (!failure.empty()) std::cerr << "teleop launch: " << failure << "\n";

  // Stop the children: SIGTERM, then SIGKILL after 3 s.
  std::vector<bool> was_running;
  for (Node& child : children) {
    was_running.push_back(child.process->Running());
    child.process->Signal(SIGTERM);
  }
  const std::int64_t term_sent = rt::MonotonicNs();
  for (std::size_t i = 0; i < children.size(); ++i) {
    Node& child = children[i];
    const double left_s = 3.0 - static_cast<double>(rt::MonotonicNs() - term_sent) * 1e-9;
    if (!child.process->Wait(std::max(left_s, 0.0))) {
      std::cerr << "teleop launch: " << child.name << " ignored SIGTERM for 3 s: SIGKILL\n";
      child.process->Stop(SIGKILL, 1.0);
      exit_code = 1;
    } else if (was_running[i] && child.process->ExitCode() != 0) {
      std::cerr << "teleop launch: " << child.name << " ended badly ("
                << child.process->DescribeExit() << ")\n";
      exit_code = 1;
    }
  }
  const double elapsed = static_cast<double>(rt::MonotonicNs() - start) * 1e-9;
  std::cerr << monitor->Report(elapsed);
  std::cerr << "  " << security << "\n";
  std::cerr << "  children:";
  for (const Node& child : children) {
    std::cerr << " " << child.name << " " << child.process->DescribeExit() << ";";
  }
  std::cerr << "\n";
  if (monitor->MasterCount() == 0) {
    std::cerr << "teleop launch: no master state was received: DDS discovery failed?\n";
    exit_code = 1;
  }
  const std::vector<std::uint32_t> heard = monitor->SlaveIds();
  for (const config::SlaveConfig& slave : cfg.slaves) {
    if (std::find(heard.begin(), heard.end(), static_cast<std::uint32_t>(slave.id)) ==
        heard.end()) {
      std::cerr << "teleop launch: no state of slave " << slave.id << " was received\n";
      exit_code = 1;
    }
  }
  if (!record_csv.empty()) {
    const fs::path csv = record_csv;
    if (csv.has_parent_path()) fs::create_directories(csv.parent_path());
    const std::size_t rows = monitor->WriteCsv(record_csv, start);
    std::cerr << "teleop launch: " << rows << " samples written to " << record_csv << "\n";
  }
  relay.reset();
  monitor.reset();
  return exit_code;
}

}  // namespace teleop::tools
