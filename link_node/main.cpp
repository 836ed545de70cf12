// build/bin/link_node: the link emulator between two DDS domains (docs/link.md).
#include "link_node.hpp"

#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

namespace {

/// Takes --domain-b N and --seed N (not part of the common node command line) out of argv.
/// Returns false with a message on stderr for a missing or malformed value.
bool TakeLinkOptions(std::vector<char*>& args, teleop::link_node::Options& options) {
  std::vector<char*> rest;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string arg = args[i];
    if (arg != "--domain-b" && arg != "--seed") {
      rest.push_back(args[i]);
      continue;
    }
    if (i + 1 >= args.size()) {
      std::fprintf(stderr, "link_node: %s needs a value\n", arg.c_str());
      return false;
    }
    const std::string value = args[++i];
    char* end = nullptr;
    const unsigned long long n = std::strtoull(value.c_str(), &end, 10);
    const bool domain = arg == "--domain-b";
    if (value.empty() || *end != '\0' || value[0] == '-' || (domain && n > 232)) {
      std::fprintf(stderr, "link_node: %s: expected %s, found '%s'\n", arg.c_str(),
                   domain ? "a DDS domain id in [0, 232]" : "a non-negative integer",
                   value.c_str());
      return false;
    }
    if (domain) {
      options.domain_b = static_cast<int>(n);
    } else {
      options.seed = n;
    }
  }
  args = rest;
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<char*> args(argv, argv + argc);
  teleop::link_node::Options options;
  if (!TakeLinkOptions(args, options)) return 2;
  args.push_back(nullptr);
  return teleop::dds::RunNodeMain(
      static_cast<int>(args.size()) - 1, args.data(), "link_node",
      "Link emulator: forwards every rt/<ns>/teleop/... topic between domain A (--domain, "
      "dds.domain: the master's side) and domain B (--domain-b N, link.domain: the proxy's and "
      "the slaves'), each direction with the delay, jitter, loss, reordering, duplication and "
      "bandwidth of the `link` section (docs/link.md); `teleop link set` changes them while it "
      "runs. --seed N overrides link.seed. Publishes rt/<ns>/teleop/link/state in both domains.",
      [&options](const teleop::dds::NodeContext& context) {
        teleop::link_node::LinkNode node(context, options);
        return node.Run();
      });
}
