// build/bin/setup_node: a complete setup in one process. The master, the proxy and every slave of
// the configuration's `slaves` list run as they do in master_node, proxy_node and slave_node:
// the same classes, each with its own DDS participant and its own loop thread, joined by the same
// topics. Between participants of one process Fast DDS delivers in the writer's thread (its
// intra-process delivery), so a cycle costs no socket, no receive thread and no copy through the
// kernel; other processes (teleop view, monitor, record, a slave_node elsewhere) still see every
// topic over the network. Measured: docs/benchmarks.md; when to use it: docs/deployment.md.
#include "master_node.hpp"
#include "proxy_node.hpp"
#include "slave_node.hpp"

#include <teleop/config/config.hpp>
#include <teleop/dds/log_format.hpp>
#include <teleop/dds/node_main.hpp>
#include <teleop/dds/security.hpp>

#include <spdlog/spdlog.h>

#include <algorithm>
#include <atomic>
#include <exception>
#include <functional>
#include <list>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace {

using teleop::dds::NodeContext;

/// The context of one node of the setup: the process's, named for the node, with the loop's
/// real-time options of its own `realtime.<node>` section (the process part is the proxy's
/// mlockall, applied by RunNodeMain; the DDS threads stay SCHED_OTHER: NodeOptions).
NodeContext NodeContextFor(const NodeContext& process, const std::string& node_name,
                           int slave_index) {
  NodeContext node = process;
  node.node_name = node_name;
  node.slave_index = slave_index;
  if (node_name != "proxy_node") {
    if (const teleop::config::RealtimeNodeConfig* own =
            teleop::config::RealtimeFor(process.config.realtime, node_name)) {
      node.realtime.loop_priority = own->priority;
      node.realtime.cpu = own->cpu;
    }
  }
  return node;
}

/// Runs the nodes of one setup, each on its own thread; the first to end (its duration, a
/// signal, the master's --stats-cycles, a failure) stops the others. Returns the worst exit code
/// (RunNodeMain's: 2 bad configuration or a refused keystore, 1 runtime failure).
class Setup {
 public:
  void Add(NodeContext context, std::function<int(const NodeContext&)> body) {
    nodes_.push_back({std::move(context), std::move(body)});
  }
  int Run() {
    std::vector<std::thread> threads;
    for (Node& n : nodes_) threads.emplace_back([this, &n] { RunNode(n); });
    for (std::thread& t : threads) t.join();
    return worst_.load();
  }

 private:
  struct Node {
    NodeContext context;
    std::function<int(const NodeContext&)> body;
  };
  void RunNode(const Node& n) {
    const teleop::dds::ScopedLogNode log_node(n.context.node_name);
    int code = 1;
    try {
      code = n.body(n.context);
    } catch (const teleop::config::ConfigError& e) {
      spdlog::error("bad configuration: {}", e.what());
      code = 2;
    } catch (const teleop::dds::SecurityError& e) {
      spdlog::error("refusing to start: DDS Security: {}", e.what());
      code = 2;
    } catch (const std::exception& e) {
      spdlog::error("fatal: {}", e.what());
      code = 1;
    }
    int seen = worst_.load();
    while (code > seen && !worst_.compare_exchange_weak(seen, code)) {
    }
    // A setup without one of its nodes is not a setup: the others stop too.
    teleop::dds::RequestStop();
  }
  std::list<Node> nodes_;  // Stable addresses: each thread holds its node.
  std::atomic<int> worst_{0};
};

}  // namespace

int main(int argc, char** argv) {
  std::vector<char*> args(argv, argv + argc);
  teleop::master_node::StatsOptions stats;
  if (!teleop::master_node::TakeStatsOptions(args, stats, "setup_node")) return 2;
  args.push_back(nullptr);
  teleop::dds::NodeOptions options;
  options.dds_threads_sched_other = true;
  return teleop::dds::RunNodeMain(
      static_cast<int>(args.size()) - 1, args.data(), "setup_node",
      "A complete setup in one process: the master (master_node), the proxy (proxy_node) and "
      "every entry of `slaves` (slave_node), each with its own participant and loop thread, "
      "joined by the same topics; Fast DDS delivers between them in-process, other processes see "
      "every topic as usual (docs/deployment.md). The setup ends when one of its nodes ends. "
      "--realtime: each loop takes its realtime.<node> section, the DDS threads stay SCHED_OTHER; "
      "--rt-priority and --rt-cpu set the proxy's loop. The master's benchmark options "
      "(--stats-json FILE, --stats-cycles, --stats-warmup, --stats-drain) as for master_node.",
      [&stats](const NodeContext& context) {
        Setup setup;
        setup.Add(NodeContextFor(context, "proxy_node", -1), [](const NodeContext& c) {
          teleop::proxy_node::ProxyNode node(c);
          return node.Run();
        });
        for (std::size_t i = 0; i < context.config.slaves.size(); ++i) {
          setup.Add(NodeContextFor(context, "slave_node", static_cast<int>(i)),
                    [](const NodeContext& c) {
                      teleop::slave_node::SlaveNode node(c);
                      return node.Run();
                    });
        }
        setup.Add(NodeContextFor(context, "master_node", -1), [&stats](const NodeContext& c) {
          teleop::master_node::MasterNode node(c, stats);
          return node.Run();
        });
        spdlog::info("setup: master, proxy and {} slave(s) in this process",
                     context.config.slaves.size());
        return setup.Run();
      },
      options);
}
