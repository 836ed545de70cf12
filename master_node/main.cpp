// build/bin/master_node: the master device (simulated by default) on DDS.
#include "master_node.hpp"

int main(int argc, char** argv) {
  return teleop::dds::RunNodeMain(
      argc, argv, "master_node",
      "Master device node: publishes rt/<ns>/teleop/master/state at master.rate_hz and renders "
      "rt/<ns>/teleop/master/force_command (watchdog, NaN/stale rejection, saturation).",
      [](const teleop::dds::NodeContext& context) {
        teleop::master_node::MasterNode node(context);
        return node.Run();
      });
}
