#pragma once
// `teleop launch`: starts one slave_node per `slaves` entry, the proxy and the master from one
// configuration (or one setup_node running them all), monitors them, relays steering commands,
// stops them (launch_command.cpp).

#include "dds_options.hpp"

#include <string>

namespace teleop::tools {

/// Runs the setup of `config_path` (empty: config/demo.yaml) for `duration_s` (0: until SIGINT
/// or SIGTERM); `record_csv` non-empty: every sample received is written there. `realtime`: the
/// nodes run with --realtime (the `realtime` section's options, docs/realtime.md) when the system
/// allows SCHED_FIFO, else a one-line message says why not. `one_process`: the whole setup is
/// one setup_node (setup_node/main.cpp; refused with `link` or `hosts`, which place nodes apart).
/// Exit code.
int Launch(const std::string& config_path, const DdsOptions& options, double duration_s,
           const std::string& record_csv, bool realtime = false, bool one_process = false);

}  // namespace teleop::tools
