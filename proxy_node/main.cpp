// build/bin/proxy_node: the fixture engine between the master and the slaves, on DDS.
#include "proxy_node.hpp"

int main(int argc, char** argv) {
  return teleop::dds::RunNodeMain(
      argc, argv, "proxy_node",
      "Proxy node: steps the fixture engine on every rt/<ns>/teleop/master/state sample, publishes "
      "the force command and rt/<ns>/teleop/proxy/state; follows fixture/command and trajectory.",
      [](const teleop::dds::NodeContext& context) {
        teleop::proxy_node::ProxyNode node(context);
        return node.Run();
      });
}
