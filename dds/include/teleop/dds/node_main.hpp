#pragma once
// The common `main` of the nodes: command line (--config, --domain, --namespace, --udp-only,
// --secure DIR, --duration, --log-level, --log-format text|json, --realtime and --rt-*, --help;
// --slave-id for the slave node), configuration loading, logging to stderr (text, or one JSON
// object per line), SIGINT and SIGTERM, and the exit codes: 0 done, 1 runtime failure, 2 bad
// command line or configuration, or a keystore refused (SecurityError: missing, tampered or
// expired file, named in the message).

#include <teleop/config/config.hpp>
#include <teleop/rt/realtime.hpp>

#include <cstdint>
#include <functional>
#include <string>

namespace teleop::dds {

struct NodeContext {
  /// "master_node", "proxy_node", "slave_node": what its log lines and real-time options are
  /// named by. Helper threads a node starts name it with ScopedLogNode (log_format.hpp).
  std::string node_name;
  config::TeleopConfig config;
  std::string config_path;  ///< "" when the built-in defaults are used.
  double duration_s = 0.0;  ///< > 0: stop after this long.
  std::int64_t start_ns = 0;
  /// With NodeOptions::slave_id: index into config.slaves of the entry this node runs
  /// (`--slave-id N`, default the first entry); -1 otherwise.
  int slave_index = -1;
  /// This node's real-time options (`realtime` section and --realtime/--rt-* flags; enabled
  /// false: none). The process part (mlockall, the DDS threads' priority) is applied before
  /// `body` runs; the loop applies the rest with EnterLoop().
  rt::RealtimeRequest realtime;
  rt::RealtimeLimits realtime_limits;

  /// True once SIGINT/SIGTERM arrived or the duration elapsed. Lock-free; safe in the loops.
  bool ShouldStop(std::int64_t now_ns) const noexcept;
  /// On the loop thread, after every helper thread is started and right before the first
  /// deadline: the loop's SCHED_FIFO priority and CPU (docs/realtime.md). Logs what was applied
  /// or the one-line reason it was refused. Helper threads started before it call
  /// rt::MakeThisThreadNormal() first, or they would run at the DDS threads' priority.
  void EnterLoop() const;
};

/// Node-specific command-line options.
struct NodeOptions {
  /// Adds `--slave-id N`: the `slaves` entry to run. An id not in the configuration, or an empty
  /// `slaves` list, is a configuration error (exit 2).
  bool slave_id = false;
  /// The Fast DDS threads stay SCHED_OTHER whatever the `dds_priority` asked (setup_node: with
  /// several participants in one process, two of its SCHED_FIFO threads livelocked, each
  /// spinning on the other's lock on its own CPU; docs/realtime.md). The loops keep theirs.
  bool dds_threads_sched_other = false;
};

/// Runs `body` with the parsed context; `body` returns the exit code. Exceptions from `body`:
/// config::ConfigError -> 2, anything else -> 1, each with a one-line message on stderr.
int RunNodeMain(int argc, char** argv, const std::string& node_name, const std::string& description,
                const std::function<int(const NodeContext&)>& body,
                const NodeOptions& options = {});

/// Environment variable: an integer number of seconds N makes the node enter, before anything
/// else, a new time namespace whose CLOCK_MONOTONIC reads N s more than its parent's (root only;
/// `teleop launch` sets it per node from TELEOP_CLOCK_OFFSETS; docs/deployment.md). A value
/// that cannot be applied is exit code 2.
inline constexpr const char* kMonotonicOffsetVariable = "TELEOP_MONOTONIC_OFFSET_S";

/// Asks every loop of this process to stop (what the signal handler does).
void RequestStop() noexcept;

}  // namespace teleop::dds
