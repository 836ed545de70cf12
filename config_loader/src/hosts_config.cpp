#include <teleop/config/config.hpp>
#include <teleop/config/hosts_config.hpp>

#include <teleop/config/schema.hpp>

#include "hosts_reader.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

namespace teleop::config {

namespace {

using schema::AnyFinite;
using schema::Closed;
using schema::Table;

// The tables of the section (schema.hpp); the ranges are checked in AppendHostsProblems.
const Table<HostsConfig>& HostsTable() {
  static const Table<HostsConfig> t = {
      {"launcher", &HostsConfig::launcher, "", AnyFinite(),
       "Host of `teleop launch` itself (its monitor and relay); empty: the proxy's host."},
      {"discovery", &HostsConfig::discovery, "", AnyFinite(),
       "peers: the participants find each other by unicast to every host's address (works with "
       "DDS Security); server: through a Fast DDS Discovery Server (Fast DDS 2.9: --insecure "
       "only)."},
      {"discovery_port", &HostsConfig::discovery_port, "", Closed(1024.0, 65534.0),
       "UDP port of the Fast DDS Discovery Server (a host of its own; a backup: next port)."},
      {"discovery_backup", &HostsConfig::discovery_backup, "", AnyFinite(),
       "A backup Discovery Server on another host: discovery survives the loss of either."},
  };
  return t;
}

const Table<HostConfig>& HostEntryTable() {
  static const Table<HostConfig> t = {
      {"name", &HostConfig::name, "", AnyFinite(), "The host's name: 1 to 12 of [A-Za-z0-9_]."},
      {"monotonic_offset_s", &HostConfig::monotonic_offset_s, "s", Closed(-1e6, 1e6),
       "Emulated hosts: the host's CLOCK_MONOTONIC minus the launcher's (a time namespace)."},
  };
  return t;
}

bool ValidHostName(const std::string& name) {
  if (name.empty() || name.size() > 12) return false;
  return std::all_of(name.begin(), name.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_';
  });
}

/// "slave:3" -> 3; -1 when `node` is not of that form.
int SlaveIdOf(const std::string& node) {
  if (node.rfind("slave:", 0) != 0 || node.size() == 6 || node.size() > 15) return -1;
  int id = 0;
  for (std::size_t i = 6; i < node.size(); ++i) {
    if (node[i] < '0' || node[i] > '9') return -1;
    id = id * 10 + (node[i] - '0');
  }
  return id;
}

}  // namespace

void ReadHosts(yaml_tree::TreeReader& root, HostsConfig& hosts,
               std::vector<std::string>& problems) {
  root("hosts", HostsTable(), hosts);
  const YAML::Node list = root.Take("hosts", "list");
  if (!list.IsDefined() || list.IsNull()) return;
  if (!list.IsSequence()) {
    problems.push_back("hosts.list: expected a list of host entries, found " +
                       yaml_tree::Describe(list));
    return;
  }
  for (std::size_t i = 0; i < list.size(); ++i) {
    const std::string key = "hosts.list[" + std::to_string(i) + "]";
    HostConfig host;
    yaml_tree::TreeReader entry(list[i], key, problems);
    entry("", HostEntryTable(), host);
    const YAML::Node nodes = entry.Take("", "nodes");
    if (nodes.IsDefined() && !nodes.IsNull()) {
      if (!nodes.IsSequence()) {
        problems.push_back(key + ".nodes: expected a list of node names, found " +
                           yaml_tree::Describe(nodes));
      } else {
        for (std::size_t j = 0; j < nodes.size(); ++j) {
          if (!nodes[j].IsScalar()) {
            problems.push_back(key + ".nodes[" + std::to_string(j) +
                               "]: expected a node name, found " + yaml_tree::Describe(nodes[j]));
            continue;
          }
          host.nodes.push_back(nodes[j].Scalar());
        }
      }
    }
    entry.ReportUnknownKeys();
    hosts.list.push_back(host);
  }
}

HostsConfig ReadHostsText(const std::string& yaml_text, const std::string& origin) {
  YAML::Node document;
  try {
    document = YAML::Load(yaml_text);
  } catch (const YAML::Exception& error) {
    throw ConfigError(origin + ": not valid YAML: " + error.what());
  }
  std::vector<std::string> problems;
  HostsConfig hosts;
  yaml_tree::TreeReader root(document, "", problems);
  ReadHosts(root, hosts, problems);  // Other sections' keys are not looked at.
  if (!problems.empty()) throw ConfigError(origin + ": " + problems.front());
  return hosts;
}

HostsConfig ReadHostsFile(const std::string& path) {
  std::ifstream file(path);
  if (!file) throw ConfigError(path + ": cannot open the configuration file");
  std::stringstream text;
  text << file.rdbuf();
  return ReadHostsText(text.str(), path);
}

const HostConfig* HostOf(const HostsConfig& hosts, const std::string& node) {
  const HostConfig* any_slave = nullptr;
  for (const HostConfig& host : hosts.list) {
    for (const std::string& n : host.nodes) {
      if (n == node) return &host;
      if (n == "slaves" && node.rfind("slave:", 0) == 0) any_slave = &host;
    }
  }
  return any_slave;
}

const HostConfig* LauncherHost(const HostsConfig& hosts) {
  if (hosts.launcher.empty()) return HostOf(hosts, "proxy");
  for (const HostConfig& host : hosts.list) {
    if (host.name == hosts.launcher) return &host;
  }
  return nullptr;
}

void AppendHostsProblems(const TeleopConfig& c, const HostsConfig& hosts,
                         std::vector<std::string>& problems) {
  if (hosts.discovery_port < 1024 || hosts.discovery_port > 65534) {
    problems.push_back("hosts.discovery_port: expected an integer in [1024, 65534], found " +
                       std::to_string(hosts.discovery_port));
  }
  if (hosts.discovery != "peers" && hosts.discovery != "server") {
    problems.push_back("hosts.discovery: expected peers or server, found '" + hosts.discovery +
                       "'");
  }
  if (hosts.discovery_backup && hosts.discovery == "peers") {
    problems.push_back(
        "hosts.discovery_backup: expected false with hosts.discovery peers (no server to back "
        "up; set discovery: server), found true");
  }
  if (c.link.enabled && c.link.relay == "datagrams" && !hosts.enabled()) {
    problems.push_back(
        "link.relay: expected topics without emulated hosts (datagrams relays the frames "
        "between the hosts of a `hosts` section), found 'datagrams'");
  }
  if (!hosts.enabled()) {
    if (!hosts.launcher.empty()) {
      problems.push_back(
          "hosts.launcher: expected no host without hosts.list (every node on this "
          "machine), found '" +
          hosts.launcher + "'");
    }
    return;
  }
  std::set<int> slave_ids;
  for (const SlaveConfig& slave : c.slaves) slave_ids.insert(slave.id);
  std::set<std::string> names;
  // node -> where it was first placed ("hosts.list[i].nodes[j]").
  std::map<std::string, std::string> placed;
  std::string all_slaves_at;
  for (std::size_t i = 0; i < hosts.list.size(); ++i) {
    const HostConfig& host = hosts.list[i];
    const std::string key = "hosts.list[" + std::to_string(i) + "]";
    if (!ValidHostName(host.name) || host.name == "sw" || host.name == "ds" || host.name == "ds2") {
      problems.push_back(key + ".name: expected 1 to 12 characters of [A-Za-z0-9_] (a host " +
                         "name; sw, ds and ds2 are the launcher's own), found '" + host.name + "'");
    } else if (!names.insert(host.name).second) {
      problems.push_back(key + ".name: expected a name no other host has, found '" + host.name +
                         "' again");
    }
    if (host.monotonic_offset_s < -1'000'000 || host.monotonic_offset_s > 1'000'000) {
      problems.push_back(key +
                         ".monotonic_offset_s: expected an integer in [-1000000, 1000000] s, " +
                         "found " + std::to_string(host.monotonic_offset_s));
    }
    for (std::size_t j = 0; j < host.nodes.size(); ++j) {
      const std::string& node = host.nodes[j];
      const std::string at = key + ".nodes[" + std::to_string(j) + "]";
      const int id = SlaveIdOf(node);
      const bool known = node == "master" || node == "proxy" || node == "slaves" ||
                         (node == "link" && c.link.enabled) || id >= 0;
      if (!known) {
        problems.push_back(at + ": expected one of master, proxy, slaves, slave:ID (an id of " +
                           "`slaves`)" + std::string(c.link.enabled ? ", link" : "") +
                           (node == "link" ? " (link only with link.enabled)" : "") + ", found '" +
                           node + "'");
        continue;
      }
      if (id >= 0 && slave_ids.count(id) == 0) {
        problems.push_back(at + ": expected the id of an entry of `slaves`, found '" + node +
                           "' (no slave has id " + std::to_string(id) + ")");
        continue;
      }
      if (node == "slaves") {
        if (!all_slaves_at.empty()) {
          problems.push_back(at + ": expected `slaves` on one host, found it again (first at " +
                             all_slaves_at + ")");
        }
        all_slaves_at = at;
        continue;
      }
      const auto [first, inserted] = placed.emplace(node, at);
      if (!inserted) {
        problems.push_back(at + ": expected " + node + " on one host, found it again (first at " +
                           first->second + ")");
      }
    }
  }
  auto require_placed = [&](const std::string& node, const std::string& what) {
    if (placed.count(node) == 0 && (node.rfind("slave:", 0) != 0 || all_slaves_at.empty())) {
      problems.push_back("hosts.list: expected " + what + " on a host (in one entry's nodes), " +
                         "found it on none");
    }
  };
  require_placed("master", "master");
  require_placed("proxy", "proxy");
  if (c.link.enabled) require_placed("link", "link (link.enabled)");
  if (c.link.enabled && c.link.relay == "topics" && hosts.discovery_server()) {
    // Measured: through one Discovery Server the two domains' participants match each other, the
    // relay forwards its own output, and Fast DDS 2.9 crashed in its intraprocess delivery. With
    // static peers each domain has its own ports, as on one machine.
    problems.push_back(
        "link.relay: expected datagrams with hosts.discovery server (over the Discovery Server "
        "domains A and B are not kept apart, so the topic relay would forward its own output; "
        "static peers keep them apart), found 'topics'");
  }
  if (c.link.enabled && c.link.relay == "datagrams" && placed.count("master") != 0) {
    // The relay stands between the master's host and the bridge: nothing the link separates from
    // the master may share that host.
    const HostConfig* master = HostOf(hosts, "master");
    for (const std::string& node : master->nodes) {
      if (node == "master" || node == "link") continue;
      problems.push_back("hosts.list: expected " + node + " on a host other than the master's ('" +
                         master->name +
                         "') with link.relay datagrams (the relay joins that host to the "
                         "others), found it there");
    }
  }
  for (const SlaveConfig& slave : c.slaves) {
    const std::string node = "slave:" + std::to_string(slave.id);
    require_placed(node, "slave " + std::to_string(slave.id) + " (" + node + " or slaves)");
  }
  if (!hosts.launcher.empty() && names.count(hosts.launcher) == 0) {
    std::string list;
    for (const std::string& n : names) list += (list.empty() ? "" : ", ") + n;
    problems.push_back("hosts.launcher: expected the name of a host of hosts.list (" + list +
                       "), found '" + hosts.launcher + "'");
  }
}

}  // namespace teleop::config
