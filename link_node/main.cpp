// build/bin/link_node: the link emulator between two DDS domains (docs/link.md).
#include "link_node.hpp"

#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

namespace {

/// Takes --domain-b N, --seed N, --datagrams PORT_A,PORT_B and --dds-netns NAME (not part of the
/// common node command line) out of argv. Returns false with a message on stderr for a missing
/// or malformed value.
bool TakeLinkOptions(std::vector<char*>& args, teleop::link_node::Options& options) {
  std::vector<char*> rest;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string arg = args[i];
    if (arg != "--domain-b" && arg != "--seed" && arg != "--datagrams" && arg != "--dds-netns") {
      rest.push_back(args[i]);
      continue;
    }
    if (i + 1 >= args.size()) {
      std::fprintf(stderr, "link_node: %s needs a value\n", arg.c_str());
      return false;
    }
    const std::string value = args[++i];
    if (arg == "--datagrams") {
      const std::size_t comma = value.find(',');
      if (comma == std::string::npos || comma == 0 || comma + 1 == value.size() ||
          value.find(',', comma + 1) != std::string::npos) {
        std::fprintf(stderr,
                     "link_node: --datagrams: expected two interface names PORT_A,PORT_B, "
                     "found '%s'\n",
                     value.c_str());
        return false;
      }
      options.datagram_port_a = value.substr(0, comma);
      options.datagram_port_b = value.substr(comma + 1);
      continue;
    }
    if (arg == "--dds-netns") {
      if (value.empty() || value.find('/') != std::string::npos) {
        std::fprintf(stderr, "link_node: --dds-netns: expected a name of /run/netns, found '%s'\n",
                     value.c_str());
        return false;
      }
      options.dds_netns = value;
      continue;
    }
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
      "runs. --seed N overrides link.seed. Publishes rt/<ns>/teleop/link/state in both domains. "
      "--datagrams PORT_A,PORT_B (emulated hosts, link.relay: datagrams; started by teleop "
      "launch): relays the Ethernet frames between the two interfaces instead, in one domain, "
      "its participant in the namespace --dds-netns NAME.",
      [&options](const teleop::dds::NodeContext& context) {
        teleop::link_node::LinkNode node(context, options);
        return node.Run();
      });
}
