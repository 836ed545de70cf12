#pragma once
// The datagram relay of link_node (link.relay: datagrams; docs/link.md, "Datagrams"): on emulated
// hosts, the master's host is not on the bridge; its veth port and a port into the bridge are
// joined by this relay instead, which forwards every Ethernet frame between the two through the
// direction's impairment model, unread (no DDS, no deserialisation). So the delay, jitter, loss
// (of datagrams, as a network loses them: Fast DDS's reliable topics retransmit), duplication
// and bandwidth act on the wire, discovery included.
//
// Threads: one receiver per direction (poll + recvmsg on a packet socket bound to the incoming
// port) runs the model; a frame due now with nothing queued before it is sent at once by the
// receiver (no hand-off: the added latency at delay 0 is two packet-socket copies), any other is
// copied into a preallocated slot of its direction and sent by the direction's release thread
// (direction.hpp) at its deadline. Nothing allocates per frame.

#include "link_node.hpp"

#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <thread>
#include <vector>

namespace teleop::link_node {

/// Frames in flight per direction (4 s of 4 kHz of frames), and the largest frame kept, bytes
/// (an MTU of 1500 plus the Ethernet header fits; larger ones are counted as dropped_overflow).
constexpr int kFrameSlots = 16384;
constexpr std::size_t kFrameBytes = 2048;

class DatagramRelay {
 public:
  /// Opens a packet socket on `port_a` (the master's host's side: A) and `port_b` (the bridge's:
  /// B), in the calling thread's network namespace. Throws std::runtime_error naming the port and
  /// the error (e.g. not root, no such interface).
  DatagramRelay(const std::string& port_a, const std::string& port_b, LinkNode::Direction& a_to_b,
                LinkNode::Direction& b_to_a);
  ~DatagramRelay();
  DatagramRelay(const DatagramRelay&) = delete;
  DatagramRelay& operator=(const DatagramRelay&) = delete;

  /// Starts the receivers and the release threads.
  void Start();
  /// True when the receivers run SCHED_FIFO (after Start, once they set it).
  bool ReceiversRealtime() const { return realtime_receivers_.load() == 2; }
  /// Frames whose transport checksum the relay completed (checksum offload on the veth).
  std::uint64_t ChecksumsCompleted() const { return checksums_.load(); }

 private:
  struct Side;
  void Receive(int index);

  std::vector<std::unique_ptr<Side>> sides_;  // [0]: A -> B (reads port A), [1]: B -> A.
  std::atomic<bool> stop_{false};
  std::atomic<int> realtime_receivers_{0};
  std::atomic<std::uint64_t> checksums_{0};
  std::vector<std::thread> receivers_;
};

}  // namespace teleop::link_node
