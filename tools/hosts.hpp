#pragma once
// Emulated hosts for `teleop launch` (config key `hosts`, docs/deployment.md): one network
// namespace per host, each joined to a private bridge (its own namespace) by a veth pair, on
// 10.77.0.0/24 with no route anywhere else. Discovery (`hosts.discovery`): by unicast to every
// host's address (peers), or through a Fast DDS Discovery Server (and optionally a backup) on a
// host of its own (server: tlh<PID>-ds, 10.77.0.2; -ds2, 10.77.0.3), so that no participant
// shares a namespace with it. Every child is started through teleop_netns_exec, which enters its
// host's namespace and dies with the launcher (PR_SET_PDEATHSIG). Setup-time code: it allocates and
// throws.
//
// Names: /run/netns/tlh<PID>-<host>, tlh<PID>-ds and tlh<PID>-sw, PID the launcher's. The
// destructor removes them; a launcher that was SIGKILLed leaves them, and the next launch removes
// every tlh<PID>-* whose PID no longer runs a `teleop` process (after SIGKILLing what still runs
// inside).

#include <teleop/config/hosts_config.hpp>
#include <teleop/rt/process.hpp>

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

namespace teleop::tools {

class EmulatedHosts {
 public:
  /// Removes the leftovers of dead launchers and creates the namespaces, the bridge and the
  /// veths of `hosts`. With `relay_host` (a host's name; empty: none) that host's port is left
  /// off the bridge, and a veth pair `ra` / `rb` (rb on the bridge) is made beside it: the
  /// datagram relay (link.relay: datagrams) joins the two. Throws std::runtime_error saying what
  /// failed (e.g. not root).
  explicit EmulatedHosts(const config::HostsConfig& hosts, const std::string& relay_host = "");
  ~EmulatedHosts();
  EmulatedHosts(const EmulatedHosts&) = delete;
  EmulatedHosts& operator=(const EmulatedHosts&) = delete;

  /// The namespace of host `name` ("tlh<PID>-name"; "ds" and "ds2": the servers').
  std::string Namespace(const std::string& name) const;
  /// The IPv4 address of host `name` on the bridge.
  std::string Address(const std::string& name) const;
  /// The environment of a participant on host `name`: its interface (TELEOP_DDS_INTERFACE) and
  /// its discovery, ROS_STATIC_PEERS ("IP;IP;...", every host) or ROS_DISCOVERY_SERVER
  /// ("IP:PORT" or "IP:PORT;IP:PORT").
  std::vector<std::string> Environment(const std::string& name) const;
  /// Sets the variables of Environment(name) in this process (for its later participants).
  void SetEnvironment(const std::string& name) const;
  /// With hosts.discovery server, starts the Discovery Server(s) (fast-discovery-server) in
  /// their hosts; with peers, nothing.
  void StartDiscovery();
  /// The datagram relay's two interfaces in the bridge's namespace, "PORT_A,PORT_B" (A: the
  /// relay host's port, B: `ra`), or "" without a relay host.
  const std::string& RelayPorts() const { return relay_ports_; }
  /// The bridge's namespace (where the relay's ports are).
  std::string SwitchNamespace() const;
  /// Moves the calling thread (and the threads it creates later) into host `name`'s namespace.
  void Enter(const std::string& name) const;

  /// One line per host: "operator: tlh123-operator 10.77.0.10, clock +1000 s, nodes master".
  std::string Describe() const;

 private:
  struct Host {
    std::string name, netns, address;
  };
  const Host& Find(const std::string& name) const;
  void Remove();

  config::HostsConfig config_;
  std::string prefix_;  // "tlh<PID>-"
  std::vector<Host> hosts_;
  std::string servers_;  // ROS_DISCOVERY_SERVER (hosts.discovery server).
  std::string peers_;    // ROS_STATIC_PEERS (hosts.discovery peers).
  std::string relay_ports_;
  std::vector<std::unique_ptr<rt::ChildProcess>> discovery_;
  bool created_ = false;
};

/// Program and arguments that run `program args` on `netns` ("-": this namespace) and end it with
/// `signal` when the launcher dies (teleop_netns_exec beside the launcher's executable).
std::vector<std::string> ChildCommand(const std::string& netns, int signal,
                                      const std::string& program,
                                      const std::vector<std::string>& args);
std::string ChildProgram();

/// Removes the namespaces of launchers that no longer run; returns how many were removed.
int RemoveStaleHosts();

}  // namespace teleop::tools
