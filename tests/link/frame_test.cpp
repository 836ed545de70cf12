// The datagram relay's checksum completion (link/frame.hpp): RFC 1071's worked example, a
// reference implementation (word by word, folded at each step) on random frames of every small
// length, the receiver's own check (the sum over pseudo-header and segment is 0xFFFF), and the
// frames it must leave alone.
#include <teleop/link/frame.hpp>

#include <gtest/gtest.h>

#include <cstdint>
#include <random>
#include <vector>

namespace teleop::link {
namespace {

/// An Ethernet II + IPv4 frame of `protocol` with a segment of `segment_length` bytes (UDP: its
/// header's length field set), the checksum field garbage, the payload random.
std::vector<std::uint8_t> Frame(std::uint8_t protocol, std::size_t segment_length,
                                std::mt19937& random) {
  std::vector<std::uint8_t> f(kEthernetHeaderBytes + 20 + segment_length);
  for (auto& b : f) b = static_cast<std::uint8_t>(random());
  f[12] = 0x08;
  f[13] = 0x00;
  std::uint8_t* ip = f.data() + kEthernetHeaderBytes;
  ip[0] = 0x45;
  const std::size_t total = 20 + segment_length;
  ip[2] = static_cast<std::uint8_t>(total >> 8);
  ip[3] = static_cast<std::uint8_t>(total & 0xFF);
  ip[6] = 0x40;  // Don't fragment, offset 0.
  ip[7] = 0x00;
  ip[9] = protocol;
  if (protocol == 17) {
    ip[20 + 4] = static_cast<std::uint8_t>(segment_length >> 8);
    ip[20 + 5] = static_cast<std::uint8_t>(segment_length & 0xFF);
  }
  return f;
}

/// Reference: 16-bit words summed with the carry folded in at every step, the pseudo-header
/// built as its own byte string.
std::uint16_t Reference(const std::vector<std::uint8_t>& frame, std::size_t checksum_at) {
  const std::uint8_t* ip = frame.data() + kEthernetHeaderBytes;
  const std::size_t segment_length = frame.size() - kEthernetHeaderBytes - 20;
  std::vector<std::uint8_t> bytes(ip + 12, ip + 20);
  bytes.push_back(0);
  bytes.push_back(ip[9]);
  bytes.push_back(static_cast<std::uint8_t>(segment_length >> 8));
  bytes.push_back(static_cast<std::uint8_t>(segment_length & 0xFF));
  bytes.insert(bytes.end(), ip + 20, ip + 20 + segment_length);
  bytes[12 + checksum_at] = 0;
  bytes[12 + checksum_at + 1] = 0;
  if (bytes.size() % 2) bytes.push_back(0);
  std::uint32_t sum = 0;
  for (std::size_t i = 0; i < bytes.size(); i += 2) {
    sum += static_cast<std::uint32_t>(bytes[i] << 8 | bytes[i + 1]);
    sum = (sum & 0xFFFF) + (sum >> 16);
  }
  const std::uint16_t c = static_cast<std::uint16_t>(~sum & 0xFFFF);
  return ip[9] == 17 && c == 0 ? 0xFFFF : c;
}

/// The receiver's check: pseudo-header plus segment, checksum included, sums to 0xFFFF.
std::uint32_t ReceiverSum(const std::vector<std::uint8_t>& frame) {
  const std::uint8_t* ip = frame.data() + kEthernetHeaderBytes;
  const std::size_t segment_length = frame.size() - kEthernetHeaderBytes - 20;
  std::uint32_t sum = OnesComplementAdd(ip + 12, 8, 0) + ip[9] + segment_length;
  sum = OnesComplementAdd(ip + 20, segment_length, sum);
  while (sum >> 16) sum = (sum & 0xFFFF) + (sum >> 16);
  return sum;
}

std::uint16_t At(const std::vector<std::uint8_t>& f, std::size_t offset) {
  return static_cast<std::uint16_t>(f[offset] << 8 | f[offset + 1]);
}

TEST(FrameChecksum, Rfc1071Example) {
  // RFC 1071 section 3: 00 01 f2 03 f4 f5 f6 f7 sums to ddf2 (folded).
  const std::uint8_t data[] = {0x00, 0x01, 0xf2, 0x03, 0xf4, 0xf5, 0xf6, 0xf7};
  EXPECT_EQ(FoldChecksum(OnesComplementAdd(data, sizeof data, 0)), 0xFFFF - 0xddf2);
  // An odd length pads the last byte with zero.
  const std::uint8_t odd[] = {0x12, 0x34, 0x56};
  EXPECT_EQ(OnesComplementAdd(odd, 3, 0), 0x1234u + 0x5600u);
}

TEST(FrameChecksum, UdpAndTcpMatchTheReferenceAndPassTheReceiversCheck) {
  std::mt19937 random(7);
  int checked = 0;
  for (std::uint8_t protocol : {std::uint8_t{17}, std::uint8_t{6}}) {
    const std::size_t at = protocol == 17 ? 6 : 16;
    const std::size_t first = protocol == 17 ? 8 : 20;
    for (std::size_t n = first; n < first + 200; ++n) {
      for (int repeat = 0; repeat < 3; ++repeat) {
        std::vector<std::uint8_t> f = Frame(protocol, n, random);
        const std::uint16_t expected = Reference(f, at);
        ASSERT_EQ(CompleteTransportChecksum(f.data(), f.size()), ChecksumResult::kDone);
        ASSERT_EQ(At(f, kEthernetHeaderBytes + 20 + at), expected) << "length " << n;
        ASSERT_EQ(ReceiverSum(f), 0xFFFFu) << "length " << n;
        ++checked;
      }
    }
  }
  EXPECT_EQ(checked, 1200);
}

TEST(FrameChecksum, ABigDatagramAndTrailingEthernetPadding) {
  std::mt19937 random(11);
  std::vector<std::uint8_t> f = Frame(17, 1472, random);  // A full 1500-byte MTU.
  ASSERT_EQ(CompleteTransportChecksum(f.data(), f.size()), ChecksumResult::kDone);
  EXPECT_EQ(ReceiverSum(f), 0xFFFFu);
  // A short frame padded to Ethernet's 60 bytes: the padding is not summed.
  std::vector<std::uint8_t> small = Frame(17, 9, random);
  std::vector<std::uint8_t> padded = small;
  padded.resize(60, 0xAB);
  ASSERT_EQ(CompleteTransportChecksum(small.data(), small.size()), ChecksumResult::kDone);
  ASSERT_EQ(CompleteTransportChecksum(padded.data(), padded.size()), ChecksumResult::kDone);
  EXPECT_EQ(At(padded, kEthernetHeaderBytes + 26), At(small, kEthernetHeaderBytes + 26));
}

TEST(FrameChecksum, AUdpSumOfZeroIsSentAsAllOnes) {
  std::mt19937 random(3);
  std::vector<std::uint8_t> f = Frame(17, 20, random);
  const std::size_t last = f.size() - 2;
  f[last] = f[last + 1] = 0;
  ASSERT_EQ(CompleteTransportChecksum(f.data(), f.size()), ChecksumResult::kDone);
  // Putting the checksum in the last word makes the sum 0xFFFF, so the checksum computes to 0.
  const std::uint16_t c = At(f, kEthernetHeaderBytes + 26);
  f[last] = static_cast<std::uint8_t>(c >> 8);
  f[last + 1] = static_cast<std::uint8_t>(c & 0xFF);
  ASSERT_EQ(CompleteTransportChecksum(f.data(), f.size()), ChecksumResult::kDone);
  EXPECT_EQ(At(f, kEthernetHeaderBytes + 26), 0xFFFF);
  EXPECT_EQ(ReceiverSum(f), 0xFFFFu);  // 0xFFFF and 0 are the same number in one's complement.
}

TEST(FrameChecksum, FramesItMustLeaveAlone) {
  std::mt19937 random(5);
  auto unchanged = [](std::vector<std::uint8_t> f, ChecksumResult expected) {
    const std::vector<std::uint8_t> before = f;
    EXPECT_EQ(CompleteTransportChecksum(f.data(), f.size()), expected);
    EXPECT_EQ(f, before);
  };
  std::vector<std::uint8_t> f = Frame(17, 100, random);
  std::vector<std::uint8_t> arp = f;
  arp[13] = 0x06;  // EtherType 0x0806.
  unchanged(arp, ChecksumResult::kNotApplicable);
  std::vector<std::uint8_t> more = f;
  more[kEthernetHeaderBytes + 6] = 0x20;  // More fragments: the checksum covers the whole datagram.
  unchanged(more, ChecksumResult::kNotApplicable);
  std::vector<std::uint8_t> later = f;
  later[kEthernetHeaderBytes + 7] = 0x10;  // A fragment offset.
  unchanged(later, ChecksumResult::kNotApplicable);
  std::vector<std::uint8_t> icmp = f;
  icmp[kEthernetHeaderBytes + 9] = 1;
  unchanged(icmp, ChecksumResult::kNotApplicable);
  std::vector<std::uint8_t> ipv6 = f;
  ipv6[kEthernetHeaderBytes] = 0x60;
  unchanged(ipv6, ChecksumResult::kNotApplicable);
  std::vector<std::uint8_t> truncated(f.begin(), f.end() - 1);  // IP length past the frame.
  unchanged(truncated, ChecksumResult::kMalformed);
  std::vector<std::uint8_t> udp_length = f;
  udp_length[kEthernetHeaderBytes + 25] ^= 1;  // UDP length against the IP length.
  unchanged(udp_length, ChecksumResult::kMalformed);
  unchanged(std::vector<std::uint8_t>(20, 0), ChecksumResult::kNotApplicable);  // Too short.
}

}  // namespace
}  // namespace teleop::link
