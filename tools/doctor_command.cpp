// `teleop doctor`: reads what a deployment depends on (/dev/shm, rlimits and capabilities, the
// domain's UDP ports, the clocks, a Discovery Server, the keystore) and prints one OK/WARN/FAIL
// line per check with its fix; exit code 1 when any check fails. The judging is in
// doctor_checks.cpp (pure, unit-tested); this file only gathers the facts.
#include "commands.hpp"
#include "doctor_checks.hpp"

#include <teleop/config/config.hpp>
#include <teleop/dds/participant.hpp>
#include <teleop/dds/security.hpp>

#include <arpa/inet.h>
#include <ifaddrs.h>
#include <netdb.h>
#include <netinet/in.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <sys/timex.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace teleop::tools {

namespace {

using namespace doctor;

struct DoctorArgs {
  std::string config;
  std::optional<int> domain;
  std::optional<std::string> secure;
  std::optional<std::string> discovery_server;
  int participants = 10;
};

std::string ReadFirstLine(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  return line;
}

std::vector<std::string> DevShmNames() {
  std::vector<std::string> names;
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator("/dev/shm", ec)) {
    names.push_back(entry.path().filename().string());
  }
  return names;
}

RealtimeFacts GatherRealtime() {
  RealtimeFacts f;
  rlimit limit{};
  if (getrlimit(RLIMIT_RTPRIO, &limit) == 0) {
    f.rtprio_soft =
        limit.rlim_cur == RLIM_INFINITY ? UINT64_MAX : static_cast<std::uint64_t>(limit.rlim_cur);
  }
  // CapEff of /proc/self/status, bit 23 = CAP_SYS_NICE.
  std::ifstream status("/proc/self/status");
  for (std::string line; std::getline(status, line);) {
    if (line.rfind("CapEff:", 0) == 0) {
      const unsigned long long caps = std::strtoull(line.c_str() + 7, nullptr, 16);
      f.cap_sys_nice = (caps >> 23) & 1ULL;
    }
  }
  const std::string runtime = ReadFirstLine("/proc/sys/kernel/sched_rt_runtime_us");
  if (!runtime.empty()) f.rt_runtime_us = std::atoll(runtime.c_str());
  const std::string period = ReadFirstLine("/proc/sys/kernel/sched_rt_period_us");
  if (!period.empty()) f.rt_period_us = std::atoll(period.c_str());
  return f;
}

int ProbeUdpPort(int port) {
  const int fd = socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return errno;
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_port = htons(static_cast<std::uint16_t>(port));
  address.sin_addr.s_addr = htonl(INADDR_ANY);
  const int rc = bind(fd, reinterpret_cast<const sockaddr*>(&address), sizeof(address));
  const int error = rc == 0 ? 0 : errno;
  close(fd);
  return error;
}

std::vector<PortProbe> ProbePorts(int domain, int participants) {
  const RtpsPorts ports = PortsOfDomain(domain, participants);
  std::vector<int> all{ports.discovery_multicast, ports.user_multicast};
  all.insert(all.end(), ports.discovery_unicast.begin(), ports.discovery_unicast.end());
  all.insert(all.end(), ports.user_unicast.begin(), ports.user_unicast.end());
  std::vector<PortProbe> probes;
  for (const int port : all) probes.push_back({port, ProbeUdpPort(port)});
  return probes;
}

ClockFacts GatherClocks() {
  ClockFacts f;
  timespec res{};
  if (clock_getres(CLOCK_MONOTONIC, &res) == 0) {
    f.monotonic_resolution_ns = res.tv_sec * 1'000'000'000LL + res.tv_nsec;
  }
  const std::string dir = "/sys/devices/system/clocksource/clocksource0/";
  f.clocksource = ReadFirstLine(dir + "current_clocksource");
  f.available_clocksources = ReadFirstLine(dir + "available_clocksource");
  timex tx{};
  const int state = adjtimex(&tx);
  if (state >= 0) f.synchronised = state != TIME_ERROR;
  return f;
}

bool IsLocalAddress(const sockaddr_in& address) {
  if ((ntohl(address.sin_addr.s_addr) >> 24) == 127) return true;
  ifaddrs* list = nullptr;
  if (getifaddrs(&list) != 0) return false;
  bool local = false;
  for (ifaddrs* i = list; i != nullptr; i = i->ifa_next) {
    if (i->ifa_addr != nullptr && i->ifa_addr->sa_family == AF_INET &&
        reinterpret_cast<const sockaddr_in*>(i->ifa_addr)->sin_addr.s_addr ==
            address.sin_addr.s_addr) {
      local = true;
    }
  }
  freeifaddrs(list);
  return local;
}

ServerProbe ProbeServer(const ServerAddress& server) {
  ServerProbe probe;
  probe.address = server;
  addrinfo hints{};
  hints.ai_family = AF_INET;
  hints.ai_socktype = SOCK_DGRAM;
  addrinfo* found = nullptr;
  const int rc = getaddrinfo(server.host.c_str(), nullptr, &hints, &found);
  if (rc != 0 || found == nullptr) {
    probe.resolve_error = gai_strerror(rc);
    return probe;
  }
  sockaddr_in address = *reinterpret_cast<const sockaddr_in*>(found->ai_addr);
  freeaddrinfo(found);
  address.sin_port = htons(static_cast<std::uint16_t>(server.port));
  const int fd = socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd < 0 || connect(fd, reinterpret_cast<const sockaddr*>(&address), sizeof(address)) != 0) {
    probe.route_error = std::strerror(errno);
  }
  if (fd >= 0) close(fd);
  if (probe.route_error.empty() && IsLocalAddress(address)) {
    const int error = ProbeUdpPort(server.port);
    probe.local_bound = error == EADDRINUSE;
  }
  return probe;
}

StaticPeersFacts GatherStaticPeers(bool discovery_server) {
  StaticPeersFacts f;
  if (const char* peers = std::getenv("ROS_STATIC_PEERS")) f.configured = peers;
  f.discovery_server = discovery_server;
  if (const char* address = std::getenv("TELEOP_DDS_INTERFACE")) f.interface_address = address;
  if (!f.interface_address.empty()) {
    sockaddr_in address{};
    address.sin_family = AF_INET;
    f.interface_local = inet_pton(AF_INET, f.interface_address.c_str(), &address.sin_addr) == 1 &&
                        IsLocalAddress(address);
  }
  if (f.configured.empty()) return f;
  std::vector<std::string> peers;
  try {
    peers = dds::ParseStaticPeers(f.configured);
  } catch (const std::exception& error) {
    f.parse_error = error.what();
    return f;
  }
  for (const std::string& peer : peers) {
    const ServerProbe probe = ProbeServer({peer, 7410});  // A participant's metatraffic port.
    StaticPeersFacts::Peer p;
    p.address = peer;
    p.route_error = probe.route_error.empty() ? probe.resolve_error : probe.route_error;
    sockaddr_in address{};
    address.sin_family = AF_INET;
    p.local = inet_pton(AF_INET, peer.c_str(), &address.sin_addr) == 1 && IsLocalAddress(address);
    f.peers.push_back(p);
  }
  return f;
}

KeystoreFacts GatherKeystore(const std::string& dir, int domain) {
  KeystoreFacts f;
  f.dir = dir;
  if (dir.empty()) return f;
  f.is_keystore = dds::IsKeystore(dir);
  if (!f.is_keystore) return f;
  for (const dds::SecurityRole& role : dds::KeystoreRoles(dir)) {
    ++f.roles;
    try {
      dds::CheckKeystore(dir, role, domain);
    } catch (const dds::SecurityError& e) {
      f.role_errors.push_back(role.Name() + ": " + e.what());
    }
  }
  return f;
}

int RunDoctor(const DoctorArgs& args) {
  config::TeleopConfig config;
  std::vector<CheckResult> results;
  if (!args.config.empty()) {
    try {
      config = config::LoadConfigFile(args.config);
      results.push_back({"configuration", Status::kOk, args.config + " loads", ""});
    } catch (const std::exception& e) {
      results.push_back({"configuration", Status::kFail, args.config + ": " + e.what(),
                         "correct the key named (docs/configuration.md)"});
    }
  }
  const int domain = args.domain.value_or(config.dds.domain);
  std::string security_dir = config.dds.security_dir;
  if (!security_dir.empty() && security_dir[0] != '/' && !args.config.empty()) {
    security_dir = (std::filesystem::absolute(args.config).parent_path() / security_dir).string();
  }
  if (args.secure) security_dir = *args.secure;

  results.push_back(CheckSharedMemory(DevShmNames()));
  results.push_back(CheckRealtime(GatherRealtime()));
  results.push_back(CheckPorts(domain, ProbePorts(domain, args.participants)));
  for (CheckResult& r : CheckClocks(GatherClocks())) results.push_back(r);
  std::string servers;
  if (args.discovery_server) {
    servers = *args.discovery_server;
  } else if (const char* env = std::getenv("ROS_DISCOVERY_SERVER")) {
    servers = env;
  }
  std::string parse_error;
  std::vector<ServerProbe> probes;
  for (const ServerAddress& a : ParseDiscoveryServers(servers, parse_error)) {
    probes.push_back(ProbeServer(a));
  }
  results.push_back(CheckDiscoveryServers(servers, parse_error, probes));
  results.push_back(CheckStaticPeers(GatherStaticPeers(!servers.empty())));
  results.push_back(CheckKeystore(GatherKeystore(security_dir, domain)));

  for (const CheckResult& r : results) std::cout << FormatResult(r);
  const int code = ExitCode(results);
  std::cout << (code == 0 ? "doctor: nothing fails" : "doctor: some checks FAIL (see fix)") << "\n";
  return code;
}

}  // namespace

void RegisterDoctorCommand(CLI::App& app, int& exit_code) {
  auto args = std::make_shared<DoctorArgs>();
  auto* doctor = app.add_subcommand(
      "doctor",
      "Check what a deployment needs (Fast DDS shared-memory leftovers, real-time scheduling, "
      "the domain's UDP ports, clocks, Discovery Server, static peers, keystore): OK/WARN/FAIL "
      "with a fix "
      "each; exit code 1 on FAIL");
  doctor->add_option("-c,--config", args->config, "Configuration to load and check against")
      ->check(CLI::ExistingFile);
  doctor->add_option("-d,--domain", args->domain, "DDS domain id (default: dds.domain)")
      ->check(CLI::Range(0, 232));
  doctor->add_option("--secure", args->secure,
                     "Keystore to check (default: dds.security_dir; none: security off)");
  doctor->add_option("--discovery-server", args->discovery_server,
                     "Discovery Servers, host:port;... (default: $ROS_DISCOVERY_SERVER)");
  doctor
      ->add_option("--participants", args->participants,
                   "Participant ids whose unicast ports are tried (default 10)")
      ->check(CLI::Range(1, 120));
  doctor->callback([args, &exit_code] { exit_code = RunDoctor(*args); });
}

}  // namespace teleop::tools
