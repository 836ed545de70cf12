#pragma once
// `teleop doctor`: what a deployment needs, checked from facts gathered by doctor_command.cpp.
// Each check here is a pure function of those facts (tests/tools/doctor_checks_test.cpp); the
// command only reads the system.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace teleop::tools::doctor {

enum class Status { kOk, kWarn, kFail };

struct CheckResult {
  std::string name;  ///< "shared memory", "real-time", ...
  Status status = Status::kOk;
  std::string detail;  ///< What was found.
  std::string fix;     ///< What to do; empty for OK.
};

/// "OK", "WARN" or "FAIL".
const char* StatusName(Status status);
/// One result as printed: `OK   name: detail` and, unless OK, `     fix: ...` below.
std::string FormatResult(const CheckResult& result);
/// 1 when any result is FAIL, else 0 (WARN alone passes).
int ExitCode(const std::vector<CheckResult>& results);

/// Fast DDS's shared-memory transport leaves `fastrtps_*` segments, their `_el` lock files and
/// `sem.fastrtps_*` semaphores in /dev/shm when a process dies. `dev_shm_names`: the entries of
/// /dev/shm. Leftovers are WARN (a node with the shared-memory transport can stall on a dead
/// peer's segment, docs/dds.md "Transports").
CheckResult CheckSharedMemory(const std::vector<std::string>& dev_shm_names);

/// What decides whether a process may use SCHED_FIFO.
struct RealtimeFacts {
  std::uint64_t rtprio_soft = 0;  ///< RLIMIT_RTPRIO soft limit (RLIM_INFINITY as UINT64_MAX).
  bool cap_sys_nice = false;      ///< Effective CAP_SYS_NICE (root has it).
  /// /proc/sys/kernel/sched_rt_runtime_us (-1: unlimited), absent when unreadable; us.
  std::optional<long long> rt_runtime_us;
  long long rt_period_us = 1'000'000;  ///< /proc/sys/kernel/sched_rt_period_us; us.
};
/// FAIL when the kernel gives real-time tasks no time (sched_rt_runtime_us 0); WARN when this
/// user may not use SCHED_FIFO (no CAP_SYS_NICE, RLIMIT_RTPRIO 0): the loops then run at normal
/// priority and their jitter depends on the machine's load; OK otherwise.
CheckResult CheckRealtime(const RealtimeFacts& facts);

/// The RTPS well-known UDP ports (RTPS 2.x section 9.6.1.1, Fast DDS's defaults PB 7400,
/// DG 250, PG 2, d0 0, d1 10, d2 1, d3 11) of `domain` for participant ids 0..participants-1,
/// those whose ports are at most 65535 (domain 232 has room for 63).
struct RtpsPorts {
  int discovery_multicast = 0;         ///< PB + DG * domain + d0.
  int user_multicast = 0;              ///< PB + DG * domain + d2.
  std::vector<int> discovery_unicast;  ///< PB + DG * domain + d1 + PG * id.
  std::vector<int> user_unicast;       ///< PB + DG * domain + d3 + PG * id.
};
RtpsPorts PortsOfDomain(int domain, int participants);

/// One UDP port tried with bind() on INADDR_ANY without SO_REUSEADDR.
struct PortProbe {
  int port = 0;
  int bind_errno = 0;  ///< 0: it bound (free); EADDRINUSE: some socket holds it.
};
/// OK when every port of `domain` is free; WARN when some are held (a DDS participant already
/// runs on this domain: yours, or another system that would see your topics); FAIL on any other
/// bind error (the nodes could not open their sockets either).
CheckResult CheckPorts(int domain, const std::vector<PortProbe>& probes);

struct ClockFacts {
  long long monotonic_resolution_ns = 1;  ///< clock_getres(CLOCK_MONOTONIC).
  std::string clocksource;                ///< /sys/.../current_clocksource, "" if unreadable.
  std::string available_clocksources;     ///< .../available_clocksource, space-separated.
  /// adjtimex(): false when the kernel says the system clock is not synchronised (TIME_ERROR),
  /// absent when unknown.
  std::optional<bool> synchronised;
};
/// FAIL when CLOCK_MONOTONIC is coarser than 1 us (the 1 kHz deadlines need it); WARN for a slow
/// clock source (hpet, acpi_pm: each clock read costs ~1 us) when tsc is available, and for a
/// system clock that is not synchronised (recordings and logs of two hosts disagree; the link's
/// ClockSync corrects the stamps it compares, docs/dds.md "Clocks").
std::vector<CheckResult> CheckClocks(const ClockFacts& facts);

/// A Discovery Server address as Fast DDS takes it from ROS_DISCOVERY_SERVER: "host[:port]"
/// entries separated by ';' (an empty entry keeps its server id free), port 11811 by default.
struct ServerAddress {
  std::string host;
  int port = 11811;
};
/// The addresses of `text`, or a message naming the bad entry in `error`.
std::vector<ServerAddress> ParseDiscoveryServers(const std::string& text, std::string& error);

/// What was learned about one server: resolved, a route to it, and, for an address of this
/// host, whether its UDP port is held (a server listens).
struct ServerProbe {
  ServerAddress address;
  std::string resolve_error;        ///< "" when the host resolved.
  std::string route_error;          ///< "" when a UDP socket could connect() (a route exists).
  std::optional<bool> local_bound;  ///< For a local address: is the port held?
};
/// OK when not configured or every server resolves and is routed (and listens, where local);
/// FAIL for an entry that does not parse, does not resolve, has no route, or is local and not
/// listening. A remote server's answer is not tried (UDP has no handshake): the detail says so.
CheckResult CheckDiscoveryServers(const std::string& configured, const std::string& parse_error,
                                  const std::vector<ServerProbe>& probes);

/// Static peers (ROS_STATIC_PEERS, docs/deployment.md "The network"), as gathered.
struct StaticPeersFacts {
  std::string configured;         ///< ROS_STATIC_PEERS ("": unset).
  std::string parse_error;        ///< dds::ParseStaticPeers's message, "" when it parsed.
  bool discovery_server = false;  ///< ROS_DISCOVERY_SERVER set too.
  std::string interface_address;  ///< TELEOP_DDS_INTERFACE ("": every interface).
  bool interface_local = true;    ///< It is an address of this host.
  /// Each peer and why a UDP socket could not connect() to it ("" when a route exists), and
  /// whether it is an address of this host.
  struct Peer {
    std::string address, route_error;
    bool local = false;
  };
  std::vector<Peer> peers;
};
/// OK when not configured or every peer parses and is routed; FAIL beside ROS_DISCOVERY_SERVER
/// (the participant refuses both), for an entry that is no IPv4 address, a peer without a route,
/// or a TELEOP_DDS_INTERFACE that is no address of this host; WARN when the list names no address
/// of this host while the interface is one: other participants of this host are then not found.
CheckResult CheckStaticPeers(const StaticPeersFacts& facts);

/// The keystore check (dds::CheckKeystore of every role, as a node does before it starts).
struct KeystoreFacts {
  std::string dir;                       ///< "" when security is off.
  bool is_keystore = false;              ///< dds::IsKeystore(dir).
  std::vector<std::string> role_errors;  ///< "role: message" of each role refused.
  int roles = 0;                         ///< Roles found.
};
CheckResult CheckKeystore(const KeystoreFacts& facts);

}  // namespace teleop::tools::doctor
