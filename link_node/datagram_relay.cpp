#include "datagram_relay.hpp"

#include "direction.hpp"

#include <teleop/link/frame.hpp>

#include <arpa/inet.h>
#include <linux/if_ether.h>
#include <linux/if_packet.h>
#include <net/if.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>

namespace teleop::link_node {

namespace {

[[noreturn]] void Fail(const std::string& port, const std::string& what) {
  throw std::runtime_error("link_node: datagram relay, port " + port + ": " + what + ": " +
                           std::strerror(errno));
}

/// A packet socket that sees only `port`'s frames (bound before it receives anything: opened with
/// protocol 0, then bound with ETH_P_ALL), incoming ones only, with the checksum status.
int OpenPort(const std::string& port) {
  const unsigned index = if_nametoindex(port.c_str());
  if (index == 0) Fail(port, "no such interface");
  const int fd = socket(AF_PACKET, SOCK_RAW | SOCK_CLOEXEC, 0);
  if (fd < 0) Fail(port, "socket(AF_PACKET) (needs CAP_NET_RAW: root)");
  sockaddr_ll address{};
  address.sll_family = AF_PACKET;
  address.sll_protocol = htons(ETH_P_ALL);
  address.sll_ifindex = static_cast<int>(index);
  const int one = 1;
  packet_mreq promiscuous{};
  promiscuous.mr_ifindex = static_cast<int>(index);
  promiscuous.mr_type = PACKET_MR_PROMISC;
  const int buffer = 8 << 20;
  if (bind(fd, reinterpret_cast<const sockaddr*>(&address), sizeof address) != 0 ||
      setsockopt(fd, SOL_PACKET, PACKET_ADD_MEMBERSHIP, &promiscuous, sizeof promiscuous) != 0 ||
      setsockopt(fd, SOL_PACKET, PACKET_AUXDATA, &one, sizeof one) != 0 ||
      setsockopt(fd, SOL_PACKET, PACKET_IGNORE_OUTGOING, &one, sizeof one) != 0 ||
      setsockopt(fd, SOL_PACKET, PACKET_QDISC_BYPASS, &one, sizeof one) != 0) {
    const int error = errno;
    close(fd);
    errno = error;
    Fail(port, "bind or packet options");
  }
  // Room for bursts (root may exceed rmem_max); a refusal keeps the default.
  if (setsockopt(fd, SOL_SOCKET, SO_RCVBUFFORCE, &buffer, sizeof buffer) != 0) {
    setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &buffer, sizeof buffer);
  }
  return fd;
}

}  // namespace

struct DatagramRelay::Side {
  Side(LinkNode::Direction& d, int in, int out)
      : direction(d),
        in_fd(in),
        out_fd(out),
        frames(new unsigned char[static_cast<std::size_t>(kFrameSlots) * kFrameBytes]),
        lengths(static_cast<std::size_t>(kFrameSlots), 0) {
    free_slots.reserve(static_cast<std::size_t>(kFrameSlots));
    for (int i = kFrameSlots - 1; i >= 0; --i) free_slots.push_back(i);
  }
  unsigned char* Frame(int slot) {
    return frames.get() + static_cast<std::size_t>(slot) * kFrameBytes;
  }
  bool Send(const unsigned char* frame, std::size_t length) {
    return send(out_fd, frame, length, MSG_DONTWAIT) == static_cast<ssize_t>(length);
  }
  LinkNode::Direction& direction;
  const int in_fd, out_fd;
  std::unique_ptr<unsigned char[]> frames;  // Uninitialised: pages are touched as slots are used.
  std::vector<std::size_t> lengths;
  std::vector<int> free_slots;  // Under the direction's mutex.
};

DatagramRelay::DatagramRelay(const std::string& port_a, const std::string& port_b,
                             LinkNode::Direction& a_to_b, LinkNode::Direction& b_to_a) {
  const int a = OpenPort(port_a);
  int b = -1;
  try {
    b = OpenPort(port_b);
  } catch (...) {
    close(a);
    throw;
  }
  sides_.push_back(std::make_unique<Side>(a_to_b, a, b));
  sides_.push_back(std::make_unique<Side>(b_to_a, b, a));
  for (auto& side : sides_) side->direction.heap.reserve(static_cast<std::size_t>(kFrameSlots) * 2);
}

DatagramRelay::~DatagramRelay() {
  stop_ = true;
  for (auto& thread : receivers_) thread.join();
  for (auto& side : sides_) {
    LinkNode::Direction& d = side->direction;
    {
      std::lock_guard<std::mutex> lock(d.mutex);
      d.stop = true;
    }
    d.wake.notify_all();
    if (d.thread.joinable()) d.thread.join();
  }
  if (sides_.size() == 2) {
    close(sides_[0]->in_fd);
    close(sides_[1]->in_fd);
  }
}

void DatagramRelay::Start() {
  for (auto& side_ptr : sides_) {
    Side& side = *side_ptr;
    side.direction.thread = std::thread([&side] {
      ReleaseLoop(
          side.direction,
          [&side](const Pending& p) {
            return side.Send(side.Frame(p.slot), side.lengths[static_cast<std::size_t>(p.slot)]);
          },
          [&side](const Pending& p) { side.free_slots.push_back(p.slot); });
    });
  }
  for (int i = 0; i < 2; ++i) receivers_.emplace_back([this, i] { Receive(i); });
}

void DatagramRelay::Receive(int index) {
  if (MakeThreadPrompt()) ++realtime_receivers_;
  Side& side = *sides_[static_cast<std::size_t>(index)];
  LinkNode::Direction& d = side.direction;
  alignas(16) unsigned char scratch[kFrameBytes];
  alignas(cmsghdr) unsigned char control[CMSG_SPACE(sizeof(tpacket_auxdata))];
  pollfd wait{side.in_fd, POLLIN, 0};
  while (!stop_.load(std::memory_order_relaxed)) {
    if (poll(&wait, 1, 100) <= 0) continue;  // 100 ms: the stop flag is looked at.
    iovec io{scratch, sizeof scratch};
    msghdr message{};
    message.msg_iov = &io;
    message.msg_iovlen = 1;
    message.msg_control = control;
    message.msg_controllen = sizeof control;
    const ssize_t received = recvmsg(side.in_fd, &message, MSG_TRUNC | MSG_DONTWAIT);
    if (received <= 0) continue;
    const std::size_t length = static_cast<std::size_t>(received);
    const bool fits = length <= sizeof scratch;
    if (fits) {
      for (cmsghdr* c = CMSG_FIRSTHDR(&message); c != nullptr; c = CMSG_NXTHDR(&message, c)) {
        if (c->cmsg_level != SOL_PACKET || c->cmsg_type != PACKET_AUXDATA) continue;
        tpacket_auxdata aux;
        std::memcpy(&aux, CMSG_DATA(c), sizeof aux);
        // Checksum offload: the far side would drop the frame with its partial checksum.
        if ((aux.tp_status & TP_STATUS_CSUMNOTREADY) != 0 &&
            link::CompleteTransportChecksum(scratch, length) == link::ChecksumResult::kDone) {
          checksums_.fetch_add(1, std::memory_order_relaxed);
        }
      }
    }
    bool send_now = false, queued = false;
    Pending now_pending;
    {
      std::lock_guard<std::mutex> lock(d.mutex);
      const std::int64_t arrival = std::max(rt::MonotonicNs(), d.last_arrival_ns);
      d.last_arrival_ns = arrival;
      ++d.stats.received;
      if (!fits) {
        ++d.stats.dropped_overflow;
        continue;
      }
      const link::Decision decision = link::Impair(d.params, d.state, arrival, length);
      if (decision.copies == 0) {
        ++(decision.drop == link::Drop::kQueueFull ? d.stats.dropped_queue : d.stats.dropped_loss);
        continue;
      }
      if (decision.copies > 1) ++d.stats.duplicated;
      for (int c = 0; c < decision.copies; ++c) {
        const std::int64_t release = decision.release_ns[static_cast<std::size_t>(c)];
        // Due now with nothing before it (queued or being written): sent by this thread.
        if (c == 0 && d.heap.empty() && d.writing == 0 && release <= rt::MonotonicNs()) {
          send_now = true;
          now_pending = {release, d.order++, arrival, static_cast<std::int64_t>(length), 0, -1};
          continue;
        }
        if (side.free_slots.empty() || d.heap.size() == d.heap.capacity()) {
          ++d.stats.dropped_overflow;
          continue;
        }
        const int slot = side.free_slots.back();
        side.free_slots.pop_back();
        std::memcpy(side.Frame(slot), scratch, length);
        side.lengths[static_cast<std::size_t>(slot)] = length;
        d.heap.push_back({release, d.order++, arrival, static_cast<std::int64_t>(length), 0, slot});
        std::push_heap(d.heap.begin(), d.heap.end(), Later{});
        queued = true;
      }
      if (send_now) ++d.writing;
    }
    if (queued) d.wake.notify_one();
    if (!send_now) continue;
    const std::int64_t written_ns = rt::MonotonicNs();
    const bool sent = side.Send(scratch, length);
    std::lock_guard<std::mutex> lock(d.mutex);
    --d.writing;
    if (sent) {
      CountForwarded(d.stats, now_pending, written_ns);
    } else {
      ++d.stats.dropped_overflow;
    }
  }
}

}  // namespace teleop::link_node
