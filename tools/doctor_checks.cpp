#include "doctor_checks.hpp"

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <sstream>

namespace teleop::tools::doctor {

namespace {

bool StartsWith(const std::string& s, const std::string& prefix) {
  return s.compare(0, prefix.size(), prefix) == 0;
}

}  // namespace

const char* StatusName(Status status) {
  switch (status) {
    case Status::kOk:
      return "OK";
    case Status::kWarn:
      return "WARN";
    case Status::kFail:
      return "FAIL";
  }
  return "?";
}

std::string FormatResult(const CheckResult& result) {
  std::string name = StatusName(result.status);
  name.resize(5, ' ');
  std::string line = name + result.name + ": " + result.detail + "\n";
  if (result.status != Status::kOk && !result.fix.empty()) line += "     fix: " + result.fix + "\n";
  return line;
}

int ExitCode(const std::vector<CheckResult>& results) {
  for (const CheckResult& r : results) {
    if (r.status == Status::kFail) return 1;
  }
  return 0;
}

CheckResult CheckSharedMemory(const std::vector<std::string>& dev_shm_names) {
  CheckResult r{"shared memory", Status::kOk, "", ""};
  int count = 0;
  std::string first;
  for (const std::string& name : dev_shm_names) {
    if (StartsWith(name, "fastrtps_") || StartsWith(name, "sem.fastrtps_") ||
        StartsWith(name, "fast_datasharing")) {
      if (count++ == 0) first = name;
    }
  }
  if (count == 0) {
    r.detail = "no Fast DDS segments in /dev/shm";
    return r;
  }
  r.status = Status::kWarn;
  r.detail = std::to_string(count) + " Fast DDS file(s) in /dev/shm (e.g. " + first +
             "): a running participant's, or leftovers of a process that died; a node with the "
             "shared-memory transport can stall on a dead peer's segment";
  r.fix =
      "`fastdds shm clean` (removes the segments no process holds), or with no DDS process "
      "running: rm /dev/shm/fastrtps_* /dev/shm/sem.fastrtps_*";
  return r;
}

CheckResult CheckRealtime(const RealtimeFacts& facts) {
  CheckResult r{"real-time", Status::kOk, "", ""};
  std::ostringstream detail;
  detail << "RLIMIT_RTPRIO "
         << (facts.rtprio_soft == UINT64_MAX ? std::string("unlimited")
                                             : std::to_string(facts.rtprio_soft))
         << ", CAP_SYS_NICE " << (facts.cap_sys_nice ? "yes" : "no") << ", sched_rt_runtime_us ";
  if (facts.rt_runtime_us) {
    detail << *facts.rt_runtime_us << " of " << facts.rt_period_us;
  } else {
    detail << "unknown";
  }
  r.detail = detail.str();
  if (facts.rt_runtime_us && *facts.rt_runtime_us == 0) {
    r.status = Status::kFail;
    r.detail += ": the kernel gives SCHED_FIFO tasks no time";
    r.fix =
        "sysctl -w kernel.sched_rt_runtime_us=950000 (and in /etc/sysctl.d/ to keep it; in a "
        "container, give its cgroup a real-time budget: docker --cpu-rt-runtime=950000)";
    return r;
  }
  if (!facts.cap_sys_nice && facts.rtprio_soft == 0) {
    r.status = Status::kWarn;
    r.detail +=
        ": this user may not use SCHED_FIFO; the 1 kHz loops run at normal priority and "
        "their jitter grows with the load";
    r.fix =
        "allow it: echo '@realtime - rtprio 98' > /etc/security/limits.d/teleop.conf, add "
        "the user to group realtime and log in again; or run the nodes as root";
    return r;
  }
  r.detail += ": SCHED_FIFO allowed";
  return r;
}

RtpsPorts PortsOfDomain(int domain, int participants) {
  constexpr int kPb = 7400, kDg = 250, kPg = 2, kD0 = 0, kD1 = 10, kD2 = 1, kD3 = 11;
  RtpsPorts p;
  const int base = kPb + kDg * domain;
  p.discovery_multicast = base + kD0;
  p.user_multicast = base + kD2;
  for (int id = 0; id < participants && base + kD3 + kPg * id <= 65535; ++id) {
    p.discovery_unicast.push_back(base + kD1 + kPg * id);
    p.user_unicast.push_back(base + kD3 + kPg * id);
  }
  return p;
}

CheckResult CheckPorts(int domain, const std::vector<PortProbe>& probes) {
  CheckResult r{"ports", Status::kOk, "", ""};
  std::string held;
  std::string failed;
  int held_count = 0;
  for (const PortProbe& probe : probes) {
    if (probe.bind_errno == 0) continue;
    if (probe.bind_errno == EADDRINUSE) {
      if (held_count++ < 6) held += (held.empty() ? "" : ", ") + std::to_string(probe.port);
    } else {
      failed += (failed.empty() ? "" : "; ") + std::to_string(probe.port) + ": " +
                std::strerror(probe.bind_errno);
    }
  }
  const std::string domain_text = "domain " + std::to_string(domain);
  if (!failed.empty()) {
    r.status = Status::kFail;
    r.detail = domain_text + ": UDP ports cannot be bound (" + failed + ")";
    r.fix =
        "the nodes need UDP sockets on these ports: check the firewall or sandbox (seccomp, "
        "network namespace without lo up: ip link set lo up)";
    return r;
  }
  if (held_count > 0) {
    r.status = Status::kWarn;
    r.detail = domain_text + ": " + std::to_string(held_count) + " of " +
               std::to_string(probes.size()) + " RTPS ports held (" + held +
               (held_count > 6 ? ", ..." : "") + "): a DDS participant already runs on this domain";
    r.fix =
        "if it is not your running system, pick a free domain (--domain N or dds.domain) or "
        "a namespace (dds.namespace) so the two do not see each other's topics";
    return r;
  }
  r.detail = domain_text + ": all " + std::to_string(probes.size()) + " RTPS ports free";
  return r;
}

std::vector<CheckResult> CheckClocks(const ClockFacts& facts) {
  std::vector<CheckResult> out;
  CheckResult res{"clock resolution", Status::kOk, "", ""};
  res.detail =
      "CLOCK_MONOTONIC resolution " + std::to_string(facts.monotonic_resolution_ns) + " ns";
  if (facts.monotonic_resolution_ns > 1000) {
    res.status = Status::kFail;
    res.detail += ": coarser than 1 us, the 1 kHz deadlines cannot be kept";
    res.fix =
        "boot a kernel with high-resolution timers (CONFIG_HIGH_RES_TIMERS, not "
        "highres=off on the command line)";
  }
  out.push_back(res);

  CheckResult source{"clock source", Status::kOk, "", ""};
  if (facts.clocksource.empty()) {
    source.detail = "unknown (/sys/devices/system/clocksource not readable)";
  } else {
    source.detail = facts.clocksource;
    const bool slow = facts.clocksource == "hpet" || facts.clocksource == "acpi_pm" ||
                      facts.clocksource == "jiffies";
    const bool tsc = (" " + facts.available_clocksources + " ").find(" tsc ") != std::string::npos;
    if (slow && tsc) {
      source.status = Status::kWarn;
      source.detail += ": each clock read costs ~1 us (tsc is available)";
      source.fix =
          "echo tsc > /sys/devices/system/clocksource/clocksource0/current_clocksource "
          "(or clocksource=tsc on the kernel command line)";
    }
  }
  out.push_back(source);

  CheckResult sync{"clock sync", Status::kOk, "", ""};
  if (!facts.synchronised) {
    sync.detail = "unknown (adjtimex failed)";
  } else if (*facts.synchronised) {
    sync.detail = "system clock synchronised (NTP/PTP)";
  } else {
    sync.status = Status::kWarn;
    sync.detail =
        "system clock not synchronised: wall-clock stamps of two hosts (recordings, "
        "logs) disagree; the nodes' ClockSync still corrects the ages they judge";
    sync.fix = "apt-get install chrony (or linuxptp for sub-microsecond sync between hosts)";
  }
  out.push_back(sync);
  return out;
}

std::vector<ServerAddress> ParseDiscoveryServers(const std::string& text, std::string& error) {
  std::vector<ServerAddress> out;
  error.clear();
  std::size_t start = 0;
  while (start <= text.size()) {
    const std::size_t end = std::min(text.find(';', start), text.size());
    std::string entry = text.substr(start, end - start);
    start = end + 1;
    while (!entry.empty() && entry.back() == ' ') entry.pop_back();
    while (!entry.empty() && entry.front() == ' ') entry.erase(0, 1);
    if (entry.empty()) {
      if (end == text.size()) break;
      continue;
    }
    ServerAddress address;
    const std::size_t colon = entry.rfind(':');
    address.host = entry.substr(0, colon);
    if (colon != std::string::npos) {
      const std::string port = entry.substr(colon + 1);
      char* stop = nullptr;
      const long value = std::strtol(port.c_str(), &stop, 10);
      if (port.empty() || *stop != '\0' || value < 1 || value > 65535) {
        error =
            "'" + entry + "': expected host:port with a port in [1, 65535], found '" + port + "'";
        return {};
      }
      address.port = static_cast<int>(value);
    }
    if (address.host.empty()) {
      error = "'" + entry + "': expected host[:port], found no host";
      return {};
    }
    out.push_back(address);
    if (end == text.size()) break;
  }
  return out;
}

CheckResult CheckStaticPeers(const StaticPeersFacts& f) {
  CheckResult r{"static peers", Status::kOk, "", ""};
  if (f.configured.empty()) {
    r.detail = "not configured (ROS_STATIC_PEERS unset)";
    return r;
  }
  if (f.discovery_server) {
    r.status = Status::kFail;
    r.detail = "ROS_STATIC_PEERS and ROS_DISCOVERY_SERVER are both set: every participant refuses";
    r.fix = "unset one: static peers (they work with DDS Security) or the Discovery Server";
    return r;
  }
  if (!f.parse_error.empty()) {
    r.status = Status::kFail;
    r.detail = f.parse_error;
    r.fix = "list IPv4 addresses separated by ';': ROS_STATIC_PEERS=\"192.168.1.10;192.168.1.20\"";
    return r;
  }
  if (!f.interface_address.empty() && !f.interface_local) {
    r.status = Status::kFail;
    r.detail = "TELEOP_DDS_INTERFACE=" + f.interface_address +
               " is no address of this host: the participants bind UDP to it and cannot start";
    r.fix = "set TELEOP_DDS_INTERFACE to this host's address on the network of its peers";
    return r;
  }
  bool lists_this_host = false;
  for (const StaticPeersFacts::Peer& p : f.peers) {
    if (!p.route_error.empty()) {
      r.status = Status::kFail;
      r.detail = p.address + ": no route (" + p.route_error + ")";
      r.fix = "check the address and this host's routes (ip route get " + p.address + ")";
      return r;
    }
    lists_this_host = lists_this_host || p.local;
  }
  r.detail = std::to_string(f.peers.size()) +
             " peer(s), each routed; discovery by unicast to "
             "their participant ids 0-47, nothing sent by multicast";
  if (!f.interface_address.empty()) r.detail += ", UDP on " + f.interface_address;
  if (!lists_this_host && !f.interface_address.empty()) {
    r.status = Status::kWarn;
    r.detail += "; no address of this host is listed";
    r.fix = "add " + f.interface_address +
            " to ROS_STATIC_PEERS if other participants run on this host (nodes, teleop status)";
  }
  return r;
}

CheckResult CheckDiscoveryServers(const std::string& configured, const std::string& parse_error,
                                  const std::vector<ServerProbe>& probes) {
  CheckResult r{"discovery server", Status::kOk, "", ""};
  if (configured.empty()) {
    r.detail = "not configured (discovery by multicast and loopback peers)";
    return r;
  }
  if (!parse_error.empty()) {
    r.status = Status::kFail;
    r.detail = configured + ": " + parse_error;
    r.fix = "write it as Fast DDS reads ROS_DISCOVERY_SERVER: host:port;host:port";
    return r;
  }
  std::string good;
  for (const ServerProbe& p : probes) {
    const std::string name = p.address.host + ":" + std::to_string(p.address.port);
    if (!p.resolve_error.empty()) {
      r.status = Status::kFail;
      r.detail = name + ": does not resolve (" + p.resolve_error + ")";
      r.fix = "use an IP address or a name in /etc/hosts or DNS";
      return r;
    }
    if (!p.route_error.empty()) {
      r.status = Status::kFail;
      r.detail = name + ": no route (" + p.route_error + ")";
      r.fix = "check the interface and routes to the server's network (ip route get ADDRESS)";
      return r;
    }
    if (p.local_bound && !*p.local_bound) {
      r.status = Status::kFail;
      r.detail = name + ": an address of this host, and nothing listens on UDP " +
                 std::to_string(p.address.port);
      r.fix = "start the server: fastdds discovery -i 0 -l " + p.address.host + " -p " +
              std::to_string(p.address.port);
      return r;
    }
    good += (good.empty() ? "" : ", ") + name + (p.local_bound ? " (listening here)" : "");
  }
  r.detail = good + ": resolved and routed (a remote server's answer is not tried: UDP)";
  return r;
}

CheckResult CheckKeystore(const KeystoreFacts& facts) {
  CheckResult r{"keystore", Status::kOk, "", ""};
  if (facts.dir.empty()) {
    r.detail = "DDS Security off (no dds.security_dir, no --secure)";
    return r;
  }
  if (!facts.is_keystore) {
    r.status = Status::kFail;
    r.detail = facts.dir + ": not a keystore of `teleop keys create`";
    r.fix = "teleop keys create " + facts.dir + " (docs/security.md)";
    return r;
  }
  if (!facts.role_errors.empty()) {
    r.status = Status::kFail;
    r.detail = facts.dir + ": " + std::to_string(facts.role_errors.size()) + " of " +
               std::to_string(facts.roles) + " roles refused: " + facts.role_errors.front();
    r.fix = "renew it: teleop keys create " + facts.dir +
            " --force (with the same --slaves, --domain, --namespace; docs/security.md), then "
            "`teleop keys check " +
            facts.dir + "`";
    return r;
  }
  r.detail = facts.dir + ": " + std::to_string(facts.roles) + " roles valid";
  return r;
}

}  // namespace teleop::tools::doctor
