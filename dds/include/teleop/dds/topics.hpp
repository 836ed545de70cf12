#pragma once
// Topic names, message types and QoS of the teleoperation system (docs/dds.md has the table).
// DDS names follow the ROS 2 conventions: "rt/" + optional namespace + "teleop/...", types mangled
// as teleop_msgs::msg::dds_::X_ (fastddsgen -typeros2).

#include <teleop/core/fixtures.hpp>
#include <teleop/dds/settings.hpp>  // CheckNamespace

#include <FixtureCommandPubSubTypes.h>
#include <ForceCommandPubSubTypes.h>
#include <LinkCommandPubSubTypes.h>
#include <LinkStatePubSubTypes.h>
#include <MasterStatePubSubTypes.h>
#include <OperatorInputPubSubTypes.h>
#include <ProxyStatePubSubTypes.h>
#include <SlaveCommandPubSubTypes.h>
#include <SlaveStatePubSubTypes.h>
#include <TrajectoryPubSubTypes.h>

#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>

#include <cstdint>
#include <string>

namespace teleop::dds {

/// A random, non-zero id for this process: messages carry it so a restarted node is a new source.
std::uint32_t NewSourceId();

enum class TopicId {
  kMasterState,     ///< master -> proxy, 1 kHz, best effort.
  kForceCommand,    ///< proxy -> master, 1 kHz, best effort.
  kProxyState,      ///< proxy -> slaves and monitors, 1 kHz, best effort.
  kSlaveState,      ///< slave -> proxy and monitors, best effort.
  kFixtureCommand,  ///< reliable, transient-local.
  kTrajectory,      ///< reliable, transient-local.
  kSlaveCommand,    ///< CLI -> slaves: run-time motion scale; reliable, transient-local (16 kept).
  kLinkState,       ///< link_node -> monitors, 10 Hz; reliable, transient-local (docs/link.md).
  kLinkCommand,     ///< CLI -> link_node (`teleop link set`); reliable, transient-local.
  kOperatorInput,   ///< view -> simulated master: the pointer as the hand, ~60 Hz, best effort.
};

/// "master/state", "master/force_command", ...: the part after "teleop/".
const char* TopicSuffix(TopicId id);
/// "master_state", ...: used in XML profile names and on the command line (`teleop echo`).
const char* TopicKey(TopicId id);
/// Parses a TopicKey or TopicSuffix; false when unknown.
bool ParseTopic(const std::string& text, TopicId& id);
/// "rt/" + name_space + "/teleop/" + suffix ("rt/teleop/..." for an empty namespace).
std::string TopicName(const std::string& name_space, TopicId id);

/// The QoS chosen in code for each topic (docs/dds.md). An XML profile named
/// "<TopicKey>_writer" / "<TopicKey>_reader" replaces them (Participant applies it).
eprosima::fastdds::dds::DataWriterQos DefaultWriterQos(TopicId id);
eprosima::fastdds::dds::DataReaderQos DefaultReaderQos(TopicId id);

/// Message type <-> topic.
template <typename Msg>
struct MessageTraits;
template <>
struct MessageTraits<teleop_msgs::msg::MasterState> {
  using PubSubType = teleop_msgs::msg::MasterStatePubSubType;
  static constexpr TopicId kTopic = TopicId::kMasterState;
  static constexpr bool kRealtime = true;
};
template <>
struct MessageTraits<teleop_msgs::msg::ForceCommand> {
  using PubSubType = teleop_msgs::msg::ForceCommandPubSubType;
  static constexpr TopicId kTopic = TopicId::kForceCommand;
  static constexpr bool kRealtime = true;
};
template <>
struct MessageTraits<teleop_msgs::msg::ProxyState> {
  using PubSubType = teleop_msgs::msg::ProxyStatePubSubType;
  static constexpr TopicId kTopic = TopicId::kProxyState;
  static constexpr bool kRealtime = true;
};
template <>
struct MessageTraits<teleop_msgs::msg::SlaveState> {
  using PubSubType = teleop_msgs::msg::SlaveStatePubSubType;
  static constexpr TopicId kTopic = TopicId::kSlaveState;
  static constexpr bool kRealtime = true;
};
template <>
struct MessageTraits<teleop_msgs::msg::FixtureCommand> {
  using PubSubType = teleop_msgs::msg::FixtureCommandPubSubType;
  static constexpr TopicId kTopic = TopicId::kFixtureCommand;
  static constexpr bool kRealtime = false;
};
template <>
struct MessageTraits<teleop_msgs::msg::Trajectory> {
  using PubSubType = teleop_msgs::msg::TrajectoryPubSubType;
  static constexpr TopicId kTopic = TopicId::kTrajectory;
  static constexpr bool kRealtime = false;
};

template <>
struct MessageTraits<teleop_msgs::msg::SlaveCommand> {
  using PubSubType = teleop_msgs::msg::SlaveCommandPubSubType;
  static constexpr TopicId kTopic = TopicId::kSlaveCommand;
  static constexpr bool kRealtime = false;
};
template <>
struct MessageTraits<teleop_msgs::msg::OperatorInput> {
  using PubSubType = teleop_msgs::msg::OperatorInputPubSubType;
  static constexpr TopicId kTopic = TopicId::kOperatorInput;
  static constexpr bool kRealtime = false;
};

template <>
struct MessageTraits<teleop_msgs::msg::LinkState> {
  using PubSubType = teleop_msgs::msg::LinkStatePubSubType;
  static constexpr TopicId kTopic = TopicId::kLinkState;
  static constexpr bool kRealtime = false;
};
template <>
struct MessageTraits<teleop_msgs::msg::LinkCommand> {
  using PubSubType = teleop_msgs::msg::LinkCommandPubSubType;
  static constexpr TopicId kTopic = TopicId::kLinkCommand;
  static constexpr bool kRealtime = false;
};

/// Throws std::runtime_error unless every 1 kHz type is plain and bounded (fixed size, no
/// sequences or strings): called at node start-up.
void CheckRealtimeTypes();

/// MasterState.status.
enum class MasterStatus : std::uint8_t {
  kWaitingForCommand = 0,  ///< No valid command yet: zero force.
  kCommanded = 1,          ///< Rendering the latest valid command.
  kWatchdogFading = 2,     ///< No valid command for watchdog_ms: force fading to zero.
  kWatchdogZero = 3,       ///< Fade finished: zero force until a valid command arrives.
};
/// ProxyState.status.
enum class ProxyStatus : std::uint8_t {
  kWaitingForMaster = 0,
  kTracking = 1,    ///< Stepping the engine on every master sample.
  kMasterLost = 2,  ///< No master state for master_timeout_ms: no commands sent.
};
/// SlaveState.status.
enum class SlaveStatus : std::uint8_t {
  kWaitingForProxy = 0,  ///< No tracking proxy state yet: holding the initial position.
  kFollowing = 1,        ///< Following the scaled proxy through the second spring.
  kProxyLost = 2,        ///< No proxy state for slave.proxy_timeout_ms: holding position.
  kClutched = 3,         ///< Clutch held on the master: holding position, no force to the proxy.
};
/// SlaveState.flags bits: what limited the slave in this step (core::SlaveChannelOutput).
namespace SlaveFlags {
constexpr std::uint8_t kHolding = 1u << 0;          ///< Target held (clutch, proxy lost, NaN).
constexpr std::uint8_t kPositionLimited = 1u << 1;  ///< Target clamped into the workspace box.
constexpr std::uint8_t kSpeedLimited = 1u << 2;     ///< Target rate-limited to max_speed.
constexpr std::uint8_t kForceLimited = 1u << 3;     ///< Coupling force norm-limited to max_force.
constexpr std::uint8_t kNonFiniteInput = 1u << 4;   ///< A non-finite proxy sample was ignored.
}  // namespace SlaveFlags
/// MasterState.buttons / ProxyState.master_buttons bits.
constexpr std::uint32_t kClutchButton = 1u << 0;
const char* ToString(MasterStatus s);
const char* ToString(ProxyStatus s);
const char* ToString(SlaveStatus s);

/// FixtureKind on the wire (octet).
std::uint8_t FixtureCode(core::FixtureKind kind);
/// False for an unknown code.
bool FixtureFromCode(std::uint8_t code, core::FixtureKind& kind);

}  // namespace teleop::dds
