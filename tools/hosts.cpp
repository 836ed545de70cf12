// Emulated hosts: network namespaces on a private bridge, the Discovery Server (hosts.hpp).
#include "hosts.hpp"

#include <signal.h>
#include <unistd.h>

#include <fstream>
#include <iostream>
#include <set>
#include <sstream>
#include <stdexcept>

namespace teleop::tools {

namespace {

namespace fs = std::filesystem;

constexpr const char* kPrefix = "tlh";       // Every namespace of teleop launch: tlh<PID>-.
constexpr const char* kSubnet = "10.77.0.";  // Host i: 10.77.0.(10 + i)/24.
constexpr const char* kSwitch = "sw";        // The bridge's namespace: tlh<PID>-sw.

std::string FindProgram(const std::vector<std::string>& candidates) {
  for (const std::string& c : candidates) {
    if (access(c.c_str(), X_OK) == 0) return c;
  }
  return "";
}

std::string IpProgram() {
  static const std::string ip = FindProgram({"/usr/sbin/ip", "/sbin/ip", "/usr/bin/ip", "/bin/ip"});
  if (ip.empty()) throw std::runtime_error("hosts: the `ip` program (iproute2) is not installed");
  return ip;
}

/// Runs `ip args...`; throws with its output when it fails (unless `may_fail`).
bool Ip(const std::vector<std::string>& args, bool may_fail = false) {
  const std::string log = "/tmp/teleop_ip_" + std::to_string(getpid()) + ".log";
  rt::ChildProcess ip(IpProgram(), args, log);
  const bool ended = ip.Wait(10.0);
  const bool ok = ended && ip.ExitCode() == 0;
  std::string output;
  {
    std::ifstream file(log);
    std::stringstream text;
    text << file.rdbuf();
    output = text.str();
  }
  std::error_code ignored;
  fs::remove(log, ignored);
  if (!ok && !may_fail) {
    std::string command = "ip";
    for (const std::string& a : args) command += " " + a;
    while (!output.empty() && output.back() == '\n') output.pop_back();
    throw std::runtime_error(
        "hosts: `" + command + "` failed (" + ip.DescribeExit() + "): " + output +
        (geteuid() != 0 ? " (network namespaces need root: CAP_SYS_ADMIN)" : ""));
  }
  return ok;
}

/// True while `pid` runs a program called teleop (a launcher that may own namespaces).
bool LauncherAlive(long pid) {
  std::ifstream comm("/proc/" + std::to_string(pid) + "/comm");
  std::string name;
  return comm && std::getline(comm, name) && name == "teleop";
}

}  // namespace

std::string ChildProgram() { return (rt::ExecutableDir() / "teleop_netns_exec").string(); }

std::vector<std::string> ChildCommand(const std::string& netns, int signal,
                                      const std::string& program,
                                      const std::vector<std::string>& args) {
  std::vector<std::string> out = {netns, std::to_string(getpid()), std::to_string(signal), program};
  out.insert(out.end(), args.begin(), args.end());
  return out;
}

int RemoveStaleHosts() {
  std::error_code error;
  if (!fs::is_directory("/run/netns", error)) return 0;
  std::set<std::string> stale;
  for (const fs::directory_entry& entry : fs::directory_iterator("/run/netns", error)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind(kPrefix, 0) != 0) continue;
    const std::size_t dash = name.find('-');
    if (dash == std::string::npos) continue;
    const std::string digits = name.substr(3, dash - 3);
    if (digits.empty() || digits.find_first_not_of("0123456789") != std::string::npos) continue;
    const long pid = std::stol(digits);
    if (pid == getpid() || LauncherAlive(pid)) continue;
    stale.insert(name);
  }
  for (const std::string& name : stale) {
    // A node whose launcher died got its death signal; whatever still runs inside is killed.
    const std::string log = "/tmp/teleop_ip_pids_" + std::to_string(getpid()) + ".log";
    {
      rt::ChildProcess pids(IpProgram(), {"netns", "pids", name}, log);
      pids.Wait(10.0);
    }
    std::ifstream file(log);
    long pid = 0;
    while (file >> pid) {
      if (pid > 1) kill(static_cast<pid_t>(pid), SIGKILL);
    }
    fs::remove(log, error);
    Ip({"netns", "del", name}, true);
    std::cerr << "teleop launch: removed network namespace " << name
              << " of a launcher that no longer runs\n";
  }
  return static_cast<int>(stale.size());
}

EmulatedHosts::EmulatedHosts(const config::HostsConfig& hosts, const std::string& relay_host)
    : config_(hosts), prefix_(std::string(kPrefix) + std::to_string(getpid()) + "-") {
  if (hosts.list.size() > 200) throw std::runtime_error("hosts: at most 200 hosts");
  RemoveStaleHosts();
  created_ = true;
  try {
    const std::string sw = prefix_ + kSwitch;
    Ip({"netns", "add", sw});
    Ip({"-n", sw, "link", "add", "br0", "type", "bridge"});
    Ip({"-n", sw, "link", "set", "br0", "up"});
    // The Discovery Server(s) on hosts of their own ("ds", "ds2": 10.77.0.2, .3), the
    // configuration's hosts from 10.77.0.10.
    std::vector<std::pair<std::string, std::string>> all;
    if (hosts.discovery_server()) all.push_back({"ds", std::string(kSubnet) + "2"});
    if (hosts.discovery_server() && hosts.discovery_backup) {
      all.push_back({"ds2", std::string(kSubnet) + "3"});
    }
    for (std::size_t i = 0; i < hosts.list.size(); ++i) {
      all.push_back({hosts.list[i].name, kSubnet + std::to_string(10 + i)});
    }
    for (std::size_t i = 0; i < all.size(); ++i) {
      Host host;
      host.name = all[i].first;
      host.netns = prefix_ + host.name;
      host.address = all[i].second;
      const std::string port = "p" + std::to_string(i);
      Ip({"netns", "add", host.netns});
      hosts_.push_back(host);
      // The pair is made inside the host's namespace, its other end moved to the bridge's: no
      // interface of the launcher's own namespace is touched.
      Ip({"-n", host.netns, "link", "add", "h0", "type", "veth", "peer", "name", port, "netns",
          sw});
      Ip({"-n", host.netns, "addr", "add", host.address + "/24", "dev", "h0"});
      Ip({"-n", host.netns, "link", "set", "h0", "multicast", "off"});
      Ip({"-n", host.netns, "link", "set", "h0", "up"});
      Ip({"-n", host.netns, "link", "set", "lo", "up"});
      if (host.name == relay_host) {
        relay_ports_ = port + ",ra";  // Joined to the bridge by the relay, not by the kernel.
      } else {
        Ip({"-n", sw, "link", "set", port, "master", "br0"});
      }
      Ip({"-n", sw, "link", "set", port, "up"});
    }
    if (!relay_host.empty()) {
      if (relay_ports_.empty())
        throw std::runtime_error("hosts: no host named '" + relay_host + "'");
      Ip({"-n", sw, "link", "add", "ra", "type", "veth", "peer", "name", "rb"});
      Ip({"-n", sw, "link", "set", "rb", "master", "br0"});
      Ip({"-n", sw, "link", "set", "ra", "up"});
      Ip({"-n", sw, "link", "set", "rb", "up"});
    }
  } catch (...) {
    Remove();
    throw;
  }
  if (hosts.discovery_server()) {
    servers_ = Address("ds") + ":" + std::to_string(hosts.discovery_port);
    if (hosts.discovery_backup) {
      servers_ += ";" + Address("ds2") + ":" + std::to_string(hosts.discovery_port + 1);
    }
  } else {
    for (const config::HostConfig& host : hosts.list) {
      peers_ += (peers_.empty() ? "" : ";") + Address(host.name);
    }
  }
}

EmulatedHosts::~EmulatedHosts() { Remove(); }

void EmulatedHosts::Remove() {
  for (auto& server : discovery_) server->Stop(SIGTERM, 2.0);
  for (std::size_t id = 0; id < discovery_.size(); ++id) {
    std::error_code ignored;
    fs::remove("/tmp/" + prefix_ + "discovery" + std::to_string(id) + ".log", ignored);
  }
  discovery_.clear();
  if (!created_) return;
  created_ = false;
  for (const Host& host : hosts_) Ip({"netns", "del", host.netns}, true);
  Ip({"netns", "del", prefix_ + kSwitch}, true);
  hosts_.clear();
}

const EmulatedHosts::Host& EmulatedHosts::Find(const std::string& name) const {
  for (const Host& host : hosts_) {
    if (host.name == name) return host;
  }
  throw std::runtime_error("hosts: no host named '" + name + "'");
}

std::string EmulatedHosts::Namespace(const std::string& name) const { return Find(name).netns; }
std::string EmulatedHosts::SwitchNamespace() const { return prefix_ + kSwitch; }
std::string EmulatedHosts::Address(const std::string& name) const { return Find(name).address; }

std::vector<std::string> EmulatedHosts::Environment(const std::string& name) const {
  std::vector<std::string> env = {"TELEOP_DDS_INTERFACE=" + Address(name)};
  if (config_.discovery_server()) {
    env.push_back("ROS_DISCOVERY_SERVER=" + servers_);
  } else {
    env.push_back("ROS_STATIC_PEERS=" + peers_);
  }
  return env;
}

void EmulatedHosts::SetEnvironment(const std::string& name) const {
  for (const std::string& variable : Environment(name)) {
    const std::size_t equals = variable.find('=');
    setenv(variable.substr(0, equals).c_str(), variable.substr(equals + 1).c_str(), 1);
  }
}

void EmulatedHosts::StartDiscovery() {
  if (!config_.discovery_server()) return;
  const std::string program =
      FindProgram({"/usr/bin/fast-discovery-server", "/usr/local/bin/fast-discovery-server"});
  if (program.empty()) {
    throw std::runtime_error(
        "hosts: fast-discovery-server (package fastdds-tools) is not installed; the Discovery "
        "Server is how the hosts find each other");
  }
  std::vector<std::string> server_hosts = {"ds"};
  if (config_.discovery_backup) server_hosts.push_back("ds2");
  for (std::size_t id = 0; id < server_hosts.size(); ++id) {
    const Host& host = Find(server_hosts[id]);
    const std::vector<std::string> args = {
        "-i", std::to_string(id),
        "-l", host.address,
        "-p", std::to_string(config_.discovery_port + static_cast<int>(id))};
    discovery_.push_back(std::make_unique<rt::ChildProcess>(
        ChildProgram(), ChildCommand(host.netns, SIGKILL, program, args),
        "/tmp/" + prefix_ + "discovery" + std::to_string(id) + ".log"));
  }
}

void EmulatedHosts::Enter(const std::string& name) const {
  rt::EnterNetworkNamespace(Namespace(name));
}

std::string EmulatedHosts::Describe() const {
  std::ostringstream out;
  // After the server hosts.
  const std::size_t first = config_.discovery_server() ? (config_.discovery_backup ? 2 : 1) : 0;
  for (std::size_t i = 0; i < config_.list.size(); ++i) {
    const config::HostConfig& c = config_.list[i];
    const Host& h = hosts_[first + i];
    out << "  host " << c.name << ": namespace " << h.netns << ", " << h.address
        << ", CLOCK_MONOTONIC " << (c.monotonic_offset_s >= 0 ? "+" : "") << c.monotonic_offset_s
        << " s, nodes";
    for (const std::string& n : c.nodes) out << " " << n;
    out << "\n";
  }
  if (config_.discovery_server()) {
    out << "  Discovery Server(s): " << servers_ << " (ROS_DISCOVERY_SERVER; namespace " << prefix_
        << "ds" << (config_.discovery_backup ? ", " + prefix_ + "ds2" : "")
        << "), UDP unicast only\n";
  } else {
    out << "  discovery: static peers " << peers_
        << " (ROS_STATIC_PEERS; no server, no multicast), UDP unicast only\n";
  }
  return out.str();
}

}  // namespace teleop::tools
