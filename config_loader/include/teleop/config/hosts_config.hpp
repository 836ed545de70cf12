#pragma once
// Key `hosts` of the configuration: which named host each node runs on (docs/deployment.md).
// Only `teleop launch` uses it, so it is not part of TeleopConfig (the nodes never see it):
// LoadConfigFile validates it with the rest, ReadHostsFile reads it.
// Absent or with an empty `list`, every node is a plain process of the launcher's host. With
// hosts, `teleop launch` emulates each as a network namespace on a private bridge and the nodes
// discover each other by unicast to every host's address, or through a Fast DDS Discovery Server
// on a host of its own (`hosts.discovery`, tools/hosts.cpp).

#include <string>
#include <vector>

namespace teleop::config {

struct TeleopConfig;

/// One entry of `hosts.list`.
struct HostConfig {
  std::string name;                ///< [A-Za-z0-9_]{1,12}, unique.
  std::vector<std::string> nodes;  ///< master, proxy, slaves, slave:ID, link.
  int monotonic_offset_s = 0;      ///< Its CLOCK_MONOTONIC minus the launcher's, s (emulated).
};

struct HostsConfig {
  /// Host of `teleop launch` itself (its monitor and relay); empty: the proxy's host.
  std::string launcher;
  /// How the hosts' participants find each other: "peers" (SIMPLE discovery by unicast to every
  /// host's address, ROS_STATIC_PEERS; works with DDS Security) or "server" (a Fast DDS
  /// Discovery Server on a host of its own, ROS_DISCOVERY_SERVER; Fast DDS 2.9: insecure only).
  std::string discovery = "peers";
  int discovery_port = 11811;     ///< UDP port of the Discovery Server (a host of its own).
  bool discovery_backup = false;  ///< A backup Discovery Server (another host, the next port).
  std::vector<HostConfig> list;   ///< key `hosts.list`; empty: no hosts, one machine.

  bool enabled() const { return !list.empty(); }
  bool discovery_server() const { return discovery == "server"; }
};

/// The `hosts` section of a configuration file that LoadConfigFile accepted (an empty
/// HostsConfig when the file has none). Throws ConfigError when the file cannot be read.
HostsConfig ReadHostsFile(const std::string& path);
/// Same from YAML text (`origin` names it in messages).
HostsConfig ReadHostsText(const std::string& yaml_text, const std::string& origin = "<text>");

/// The host `node` ("master", "proxy", "link" or "slave:ID") runs on; nullptr when none.
const HostConfig* HostOf(const HostsConfig& hosts, const std::string& node);
/// The host of the launcher: `launcher`, or the proxy's.
const HostConfig* LauncherHost(const HostsConfig& hosts);

/// The rules of `hosts` no single key states, each "hosts....: expected ..., found ...":
/// valid unique names, known node names, every node of the configuration on exactly one host,
/// the launcher on a listed host.
void AppendHostsProblems(const TeleopConfig& config, const HostsConfig& hosts,
                         std::vector<std::string>& problems);

}  // namespace teleop::config
