#include <teleop/config/realtime_config.hpp>

namespace teleop::config {

const RealtimeNodeConfig* RealtimeFor(const RealtimeConfig& r, const std::string& node_name) {
  if (node_name == "master_node") return &r.master;
  // setup_node (master, proxy and slaves in one process): the proxy's for the process part.
  if (node_name == "proxy_node" || node_name == "setup_node") return &r.proxy;
  if (node_name == "slave_node") return &r.slave;
  return nullptr;
}

void AppendRealtimeProblems(const RealtimeConfig& r, std::vector<std::string>& problems) {
  for (const auto& [name, n] :
       {std::pair<const char*, const RealtimeNodeConfig&>{"master", r.master},
        {"proxy", r.proxy},
        {"slave", r.slave}}) {
    if (n.priority > 0 && n.dds_priority > n.priority) {
      problems.push_back(
          std::string("realtime.") + name + ".dds_priority: expected at most realtime." + name +
          ".priority (" + std::to_string(n.priority) +
          ": the DDS threads must not preempt the loop), found " + std::to_string(n.dds_priority));
    }
  }
}

}  // namespace teleop::config
