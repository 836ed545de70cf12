// build/bin/master_node: the master device (simulated by default) on DDS.
#include "master_node.hpp"

#include <vector>

int main(int argc, char** argv) {
  std::vector<char*> args(argv, argv + argc);
  teleop::master_node::StatsOptions stats;
  if (!teleop::master_node::TakeStatsOptions(args, stats, "master_node")) return 2;
  args.push_back(nullptr);
  return teleop::dds::RunNodeMain(
      static_cast<int>(args.size()) - 1, args.data(), "master_node",
      "Master device node: publishes rt/<ns>/teleop/master/state at master.rate_hz and renders "
      "rt/<ns>/teleop/master/force_command (watchdog, NaN/stale rejection, saturation).\n"
      "Benchmark options (teleop bench): --stats-json FILE writes round-trip and wake-up "
      "statistics after --stats-cycles N measured cycles (default 10000; the loop then ends), "
      "counted from --stats-warmup N cycles (default 500) after the first valid command, with "
      "--stats-drain N cycles (default 100) to collect the last answers.",
      [&stats](const teleop::dds::NodeContext& context) {
        teleop::master_node::MasterNode node(context, stats);
        return node.Run();
      });
}
