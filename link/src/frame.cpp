#include <teleop/link/frame.hpp>

namespace teleop::link {
namespace {
constexpr std::uint16_t kEtherTypeIpv4 = 0x0800;
constexpr std::uint8_t kProtocolTcp = 6;
constexpr std::uint8_t kProtocolUdp = 17;
constexpr std::size_t kUdpChecksumOffset = 6;
constexpr std::size_t kTcpChecksumOffset = 16;

std::uint16_t Read16(const std::uint8_t* p) noexcept {
  return static_cast<std::uint16_t>((p[0] << 8) | p[1]);
}
void Write16(std::uint8_t* p, std::uint16_t v) noexcept {
  p[0] = static_cast<std::uint8_t>(v >> 8);
  p[1] = static_cast<std::uint8_t>(v & 0xFF);
}
}  // namespace

std::uint32_t OnesComplementAdd(const std::uint8_t* data, std::size_t length,
                                std::uint32_t sum) noexcept {
  std::uint64_t total = sum;
  std::size_t i = 0;
  for (; i + 1 < length; i += 2) total += Read16(data + i);
  if (i < length) total += static_cast<std::uint32_t>(data[i]) << 8;
  while (total >> 32) total = (total & 0xFFFFFFFFu) + (total >> 32);
  return static_cast<std::uint32_t>(total);
}

std::uint16_t FoldChecksum(std::uint32_t sum) noexcept {
  while (sum >> 16) sum = (sum & 0xFFFFu) + (sum >> 16);
  return static_cast<std::uint16_t>(~sum & 0xFFFFu);
}

ChecksumResult CompleteTransportChecksum(std::uint8_t* frame, std::size_t length) noexcept {
  if (length < kEthernetHeaderBytes + 20) return ChecksumResult::kNotApplicable;
  if (Read16(frame + 12) != kEtherTypeIpv4) return ChecksumResult::kNotApplicable;
  std::uint8_t* ip = frame + kEthernetHeaderBytes;
  if ((ip[0] >> 4) != 4) return ChecksumResult::kNotApplicable;
  const std::size_t header = static_cast<std::size_t>(ip[0] & 0x0F) * 4;
  const std::size_t total = Read16(ip + 2);
  if (header < 20 || total < header || kEthernetHeaderBytes + total > length) {
    return ChecksumResult::kMalformed;
  }
  const std::uint16_t fragment = Read16(ip + 6);
  const bool more_fragments = (fragment & 0x2000) != 0;
  const std::uint16_t offset = fragment & 0x1FFF;
  if (offset != 0 || more_fragments) return ChecksumResult::kNotApplicable;  // Whole datagrams.
  const std::uint8_t protocol = ip[9];
  std::size_t checksum_at = 0;
  if (protocol == kProtocolUdp) {
    checksum_at = kUdpChecksumOffset;
  } else if (protocol == kProtocolTcp) {
    checksum_at = kTcpChecksumOffset;
  } else {
    return ChecksumResult::kNotApplicable;
  }
  std::uint8_t* segment = ip + header;
  const std::size_t segment_length = total - header;
  if (segment_length < checksum_at + 2) return ChecksumResult::kMalformed;
  if (protocol == kProtocolUdp && Read16(segment + 4) != segment_length) {
    return ChecksumResult::kMalformed;
  }
  Write16(segment + checksum_at, 0);
  // Pseudo-header: source, destination, zero and protocol, segment length.
  std::uint32_t sum = OnesComplementAdd(ip + 12, 8, 0);
  sum += protocol;
  sum += static_cast<std::uint32_t>(segment_length);
  sum = OnesComplementAdd(segment, segment_length, sum);
  std::uint16_t checksum = FoldChecksum(sum);
  if (protocol == kProtocolUdp && checksum == 0) checksum = 0xFFFF;
  Write16(segment + checksum_at, checksum);
  return ChecksumResult::kDone;
}

}  // namespace teleop::link
