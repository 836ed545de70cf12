#pragma once
// link_node: the link emulator (docs/link.md). Two DDS participants, one in domain A
// (dds.domain: the master's side) and one in domain B (link.domain: the proxy's and the slaves'),
// forward every project topic both ways; each direction applies its own impairment model
// (link/impairment.hpp) and releases each sample at its absolute deadline from a release thread.
// With --datagrams (link.relay: datagrams, emulated hosts) it relays Ethernet frames instead
// (datagram_relay.hpp), one domain, and its one participant only publishes LinkState and takes
// LinkCommand.
//
// Threads and their contracts:
//   DDS listeners  take a sample, skip the emulator's own writes (by publication handle), run
//                  the model (Impair, ~100 ns) and copy the sample into a preallocated slot of
//                  its direction, under the direction's mutex; they never write (a write from a
//                  listener can deadlock against the other direction's listener: docs/dds.md).
//   release (x2)   one per direction: sleeps to the earliest release time (an absolute
//                  CLOCK_MONOTONIC deadline, timer slack 1 ns) and writes the due samples in
//                  release order; a new earlier deadline wakes it. Nothing allocates per sample
//                  in steady state (trajectories, of unbounded size, excepted).
//   main           applies LinkCommands, publishes LinkState at 10 Hz in both domains, logs.

#include <teleop/dds/node_main.hpp>
#include <teleop/dds/participant.hpp>
#include <teleop/link/impairment.hpp>

#include <fastdds/dds/subscriber/DataReaderListener.hpp>

#include <array>
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

namespace teleop::link_node {

struct Options {
  std::optional<int> domain_b;        ///< --domain-b: overrides link.domain.
  std::optional<std::uint64_t> seed;  ///< --seed: overrides link.seed.
  /// --datagrams PORT_A,PORT_B: relay the Ethernet frames between these two interfaces of the
  /// namespace it starts in (datagram_relay.hpp) instead of the topics between two domains.
  std::string datagram_port_a, datagram_port_b;
  /// --dds-netns NAME: with --datagrams, the network namespace (/run/netns/NAME) its DDS
  /// participant (LinkState, LinkCommand) lives in, entered after the ports are open.
  std::string dds_netns;
};

class DatagramRelay;

/// Preallocated slots per stream topic and direction: 4 s of a 1 kHz stream in flight. A longer
/// delay at that rate overflows them (counted as dropped_overflow, never a block).
constexpr int kStreamSlots = 4096;
/// Slots of a command topic (reliable, rare) per direction.
constexpr int kCommandSlots = 64;

class LinkNode {
 public:
  LinkNode(const dds::NodeContext& context, const Options& options);
  ~LinkNode();
  LinkNode(const LinkNode&) = delete;
  LinkNode& operator=(const LinkNode&) = delete;
  int Run();

  class LaneBase;
  struct Direction;

 private:
  template <typename Msg>
  void AddTopic(int slots);
  void ApplyCommand(const teleop_msgs::msg::LinkCommand& command);
  void Publish();

  const dds::NodeContext& context_;
  int domain_a_ = 0, domain_b_ = 0;
  std::uint64_t seed_ = 1;
  std::uint32_t source_id_ = 0;
  std::unique_ptr<dds::Participant> a_, b_;
  eprosima::fastdds::dds::Subscriber* sub_a_ = nullptr;  // The lanes' readers (link_node.cpp).
  eprosima::fastdds::dds::Subscriber* sub_b_ = nullptr;
  std::array<std::unique_ptr<Direction>, 2> directions_;  // [0] A -> B, [1] B -> A.
  std::unique_ptr<DatagramRelay> relay_;                  // --datagrams: instead of the lanes.
  std::vector<std::unique_ptr<LaneBase>> lanes_;
  std::unique_ptr<dds::Writer<teleop_msgs::msg::LinkState>> state_a_, state_b_;
  std::unique_ptr<dds::Reader<teleop_msgs::msg::LinkCommand>> command_a_, command_b_;
  std::mutex command_mutex_;
  std::vector<teleop_msgs::msg::LinkCommand> commands_;  // Received, not yet applied.
  std::uint64_t last_revision_ = 0;
  bool last_ok_ = false;
  std::uint32_t applied_ = 0, rejected_ = 0;
  std::uint64_t seq_ = 0;
  teleop_msgs::msg::LinkState last_state_;
};

}  // namespace teleop::link_node
