// build/bin/master_node: the master device (simulated by default) on DDS.
#include "master_node.hpp"

#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

namespace {

/// Takes the benchmark options (not part of the common node command line) out of argv.
/// Returns false with a message on stderr for a missing or malformed value.
bool TakeStatsOptions(std::vector<char*>& args, teleop::master_node::StatsOptions& stats) {
  std::vector<char*> rest;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string arg = args[i];
    const bool is_path = arg == "--stats-json";
    const bool is_count =
        arg == "--stats-cycles" || arg == "--stats-warmup" || arg == "--stats-drain";
    if (!is_path && !is_count) {
      rest.push_back(args[i]);
      continue;
    }
    if (i + 1 >= args.size()) {
      std::fprintf(stderr, "master_node: %s needs a value\n", arg.c_str());
      return false;
    }
    const std::string value = args[++i];
    if (is_path) {
      stats.json_path = value;
      continue;
    }
    char* end = nullptr;
    const unsigned long long n = std::strtoull(value.c_str(), &end, 10);
    if (value.empty() || *end != '\0' || value[0] == '-' || (arg == "--stats-cycles" && n == 0)) {
      std::fprintf(stderr, "master_node: %s: expected a %s integer, found '%s'\n", arg.c_str(),
                   arg == "--stats-cycles" ? "positive" : "non-negative", value.c_str());
      return false;
    }
    if (arg == "--stats-cycles") stats.cycles = n;
    if (arg == "--stats-warmup") stats.warmup_cycles = n;
    if (arg == "--stats-drain") stats.drain_cycles = n;
  }
  args = rest;
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<char*> args(argv, argv + argc);
  teleop::master_node::StatsOptions stats;
  if (!TakeStatsOptions(args, stats)) return 2;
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
