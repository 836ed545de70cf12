#pragma once
// The common `main` of the nodes: command line (--config, --domain, --namespace, --udp-only,
// --duration, --log-level, --help), configuration loading, logging to stderr, SIGINT/SIGTERM,
// and the exit codes: 0 done, 1 runtime failure, 2 bad command line or configuration.

#include <teleop/config/config.hpp>

#include <cstdint>
#include <functional>
#include <string>

namespace teleop::dds {

struct NodeContext {
  config::TeleopConfig config;
  std::string config_path;  ///< "" when the built-in defaults are used.
  double duration_s = 0.0;  ///< > 0: stop after this long.
  std::int64_t start_ns = 0;

  /// True once SIGINT/SIGTERM arrived or the duration elapsed. Lock-free; safe in the loops.
  bool ShouldStop(std::int64_t now_ns) const noexcept;
};

/// Runs `body` with the parsed context; `body` returns the exit code. Exceptions from `body`:
/// config::ConfigError -> 2, anything else -> 1, each with a one-line message on stderr.
int RunNodeMain(int argc, char** argv, const std::string& node_name,
                const std::string& description,
                const std::function<int(const NodeContext&)>& body);

/// Asks every loop of this process to stop (what the signal handler does).
void RequestStop() noexcept;

}  // namespace teleop::dds
