// build/bin/slave_node: a simulated slave tool following the proxy (docs/slave.md).
#include "slave_node.hpp"

int main(int argc, char** argv) {
  teleop::dds::NodeOptions options;
  options.slave_id = true;
  return teleop::dds::RunNodeMain(
      argc, argv, "slave_node",
      "Simulated slave node: follows rt/<ns>/teleop/proxy/state through the second virtual "
      "coupling (scaled, filtered, clutched, limited), publishes rt/<ns>/teleop/slave/state.",
      [](const teleop::dds::NodeContext& context) {
        teleop::slave_node::SlaveNode node(context);
        return node.Run();
      },
      options);
}
