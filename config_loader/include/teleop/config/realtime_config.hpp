#pragma once
// Key `realtime` of the configuration: the real-time options of each node's loop (docs/realtime.md,
// rt/realtime.hpp applies them). Off by default; `--realtime` on a node's command line or on
// `teleop launch` turns them on. Where the system refuses (not root, RLIMIT_RTPRIO 0, no RT
// budget), the node logs one line and runs SCHED_OTHER.

#include <string>
#include <vector>

namespace teleop::config {

/// One node's options (keys `realtime.master`, `realtime.proxy`, `realtime.slave`). link_node
/// keeps its own rule (its release threads SCHED_FIFO 20 where allowed, docs/link.md).
struct RealtimeNodeConfig {
  int priority = 80;      ///< SCHED_FIFO priority of the loop thread, 1..99; 0: SCHED_OTHER.
  int dds_priority = 70;  ///< SCHED_FIFO priority of the DDS threads (<= priority); 0: SCHED_OTHER.
  int cpu = -1;           ///< CPU the loop thread is pinned to; -1: any.
};

struct RealtimeConfig {
  bool enabled = false;     ///< Apply the options below (also: the node flag --realtime).
  bool lock_memory = true;  ///< mlockall(MCL_CURRENT | MCL_FUTURE) at start.
  RealtimeNodeConfig master;
  RealtimeNodeConfig proxy;
  RealtimeNodeConfig slave;
};

/// The options of the node named `node_name` ("master_node", "proxy_node", "slave_node"; for
/// "setup_node", which runs them all in one process, the proxy's: docs/deployment.md); nullptr
/// for any other program (link_node: docs/link.md).
const RealtimeNodeConfig* RealtimeFor(const RealtimeConfig& realtime, const std::string& node_name);

/// The rule no single key states: a node's DDS threads at most at its loop's priority.
void AppendRealtimeProblems(const RealtimeConfig& realtime, std::vector<std::string>& problems);

}  // namespace teleop::config
