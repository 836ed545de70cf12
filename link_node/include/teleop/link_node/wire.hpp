#pragma once
// The link emulator's messages (idl/LinkState.idl, idl/LinkCommand.idl) <-> its model's
// parameters (link/impairment.hpp): the one place they are converted, used by link_node and by
// `teleop link set|status`.

#include <teleop/link/impairment.hpp>

#include <LinkCommand.h>
#include <LinkState.h>

#include <cstdint>
#include <string>

namespace teleop::link_node {

/// LinkCommand.fields: which parameters a command changes.
namespace LinkField {
constexpr std::uint32_t kDelay = 1u << 0;
constexpr std::uint32_t kJitter = 1u << 1;
constexpr std::uint32_t kJitterKind = 1u << 2;
constexpr std::uint32_t kLoss = 1u << 3;
constexpr std::uint32_t kLossModel = 1u << 4;
constexpr std::uint32_t kBurstLength = 1u << 5;
constexpr std::uint32_t kReorder = 1u << 6;
constexpr std::uint32_t kDuplicate = 1u << 7;
constexpr std::uint32_t kBandwidth = 1u << 8;
constexpr std::uint32_t kQueueBytes = 1u << 9;
constexpr std::uint32_t kAll = (1u << 10) - 1;
}  // namespace LinkField

/// LinkCommand.directions bits; index 0 of LinkState.direction is A -> B.
constexpr std::uint8_t kAToB = 1u << 0;
constexpr std::uint8_t kBToA = 1u << 1;

/// Bytes counted per forwarded copy on top of its CDR payload (IPv4 20 + UDP 8 + RTPS header
/// 20 + INFO_TS 12 + DATA submessage header 24, rounded up): what the bandwidth cap charges.
constexpr std::size_t kHeaderBytes = 88;

/// `base` with every field of `command` whose bit is set. Validate the result.
link::ImpairmentParams ApplyCommand(const teleop_msgs::msg::LinkCommand& command,
                                    link::ImpairmentParams base);
/// The command that sets every field to `params` (fields = kAll).
void FillCommand(const link::ImpairmentParams& params, teleop_msgs::msg::LinkCommand& command);
/// The parameters part of a direction's state.
void FillParams(const link::ImpairmentParams& params, teleop_msgs::msg::LinkDirectionState& state);
link::ImpairmentParams ParamsOf(const teleop_msgs::msg::LinkDirectionState& state);

/// "delay 20 ms, jitter 1 ms uniform, loss 0 independent, ..." (one line).
std::string Describe(const link::ImpairmentParams& params);
/// One line per direction: parameters, counters, mean / max delay and lateness.
std::string Describe(const teleop_msgs::msg::LinkState& state);
std::string Describe(const teleop_msgs::msg::LinkCommand& command);

}  // namespace teleop::link_node
