#pragma once
// Ethernet frames of the datagram relay (docs/link.md, "Datagrams"): what the relay must know of
// a frame it forwards unread. Pure: no I/O, no allocation.
//
// A frame read from a veth by a packet socket may carry a transport checksum the kernel has not
// finished (checksum offload: TP_STATUS_CSUMNOTREADY); the receiver on the far side would drop
// it. CompleteTransportChecksum() computes it in full, RFC 768 / RFC 793 over the IPv4
// pseudo-header.

#include <cstddef>
#include <cstdint>

namespace teleop::link {

/// Ethernet header without a VLAN tag, bytes.
constexpr std::size_t kEthernetHeaderBytes = 14;

/// The one's-complement sum of `length` bytes (big-endian 16-bit words, an odd last byte padded
/// with zero) added to `sum`, not folded.
std::uint32_t OnesComplementAdd(const std::uint8_t* data, std::size_t length,
                                std::uint32_t sum) noexcept;

/// `sum` folded to 16 bits and complemented: the checksum field's value.
std::uint16_t FoldChecksum(std::uint32_t sum) noexcept;

/// What CompleteTransportChecksum did.
enum class ChecksumResult : std::uint8_t {
  kDone = 0,       ///< An IPv4 UDP or TCP checksum was computed and written.
  kNotApplicable,  ///< Not IPv4 UDP/TCP, or a fragment after the first: left as it is.
  kMalformed,      ///< Lengths that do not fit the frame: left as it is.
};

/// Writes the full UDP or TCP checksum of the IPv4 `frame` (Ethernet II, `length` bytes). A UDP
/// checksum that computes to 0 is written as 0xFFFF (RFC 768). noexcept, no allocation.
ChecksumResult CompleteTransportChecksum(std::uint8_t* frame, std::size_t length) noexcept;

}  // namespace teleop::link
