#include <teleop/dds/guarded_type.hpp>
#include <teleop/dds/topics.hpp>
#include <teleop/rt/clock.hpp>

#include <random>
#include <stdexcept>

namespace teleop::dds {

namespace fdds = eprosima::fastdds::dds;

namespace {
std::atomic<std::uint64_t> g_malformed_samples{0};
}
std::uint64_t MalformedSamples() noexcept {
  return g_malformed_samples.load(std::memory_order_relaxed);
}
void CountMalformedSample() noexcept {
  g_malformed_samples.fetch_add(1, std::memory_order_relaxed);
}

std::uint32_t NewSourceId() {
  std::random_device device;
  std::uint32_t id = 0;
  while (id == 0) id = device();
  return id;
}

const char* TopicSuffix(TopicId id) {
  switch (id) {
    case TopicId::kMasterState:
      return "master/state";
    case TopicId::kForceCommand:
      return "master/force_command";
    case TopicId::kProxyState:
      return "proxy/state";
    case TopicId::kSlaveState:
      return "slave/state";
    case TopicId::kFixtureCommand:
      return "fixture/command";
    case TopicId::kTrajectory:
      return "trajectory";
    case TopicId::kSlaveCommand:
      return "slave/command";
    case TopicId::kLinkState:
      return "link/state";
    case TopicId::kLinkCommand:
      return "link/command";
    case TopicId::kOperatorInput:
      return "master/operator_input";
  }
  return "?";
}

const char* TopicKey(TopicId id) {
  switch (id) {
    case TopicId::kMasterState:
      return "master_state";
    case TopicId::kForceCommand:
      return "force_command";
    case TopicId::kProxyState:
      return "proxy_state";
    case TopicId::kSlaveState:
      return "slave_state";
    case TopicId::kFixtureCommand:
      return "fixture_command";
    case TopicId::kTrajectory:
      return "trajectory";
    case TopicId::kSlaveCommand:
      return "slave_command";
    case TopicId::kLinkState:
      return "link_state";
    case TopicId::kLinkCommand:
      return "link_command";
    case TopicId::kOperatorInput:
      return "operator_input";
  }
  return "?";
}

bool ParseTopic(const std::string& text, TopicId& id) {
  for (TopicId candidate :
       {TopicId::kMasterState, TopicId::kForceCommand, TopicId::kProxyState, TopicId::kSlaveState,
        TopicId::kFixtureCommand, TopicId::kTrajectory, TopicId::kSlaveCommand, TopicId::kLinkState,
        TopicId::kLinkCommand, TopicId::kOperatorInput}) {
    if (text == TopicKey(candidate) || text == TopicSuffix(candidate) ||
        text == std::string("teleop/") + TopicSuffix(candidate)) {
      id = candidate;
      return true;
    }
  }
  return false;
}

std::string TopicName(const std::string& name_space, TopicId id) {
  std::string name = "rt/";
  if (!name_space.empty()) name += name_space + "/";
  return name + "teleop/" + TopicSuffix(id);
}

namespace {
bool IsStream(TopicId id) {
  return id == TopicId::kMasterState || id == TopicId::kForceCommand ||
         id == TopicId::kProxyState || id == TopicId::kSlaveState || id == TopicId::kOperatorInput;
}
// Depth of the 1 kHz readers: the consumer drains every sample each cycle; a few cycles of slack.
constexpr int kStreamReaderDepth = 16;
// Slave commands are addressed by slave id on one unkeyed topic: keep the newest 16 (one per slave
// of a full table) so that a late-joining slave still finds its own.
constexpr int kSlaveCommandDepth = 16;
}  // namespace

fdds::DataWriterQos DefaultWriterQos(TopicId id) {
  fdds::DataWriterQos qos = fdds::DATAWRITER_QOS_DEFAULT;
  // Data sharing lost samples at KEEP_LAST 1 even when reliable (notes): off everywhere.
  qos.data_sharing().off();
  if (IsStream(id)) {
    qos.reliability().kind = fdds::BEST_EFFORT_RELIABILITY_QOS;
    qos.durability().kind = fdds::VOLATILE_DURABILITY_QOS;
    qos.history().kind = fdds::KEEP_LAST_HISTORY_QOS;
    qos.history().depth = 1;
    qos.endpoint().history_memory_policy = eprosima::fastrtps::rtps::PREALLOCATED_MEMORY_MODE;
    qos.publish_mode().kind = fdds::SYNCHRONOUS_PUBLISH_MODE;
  } else {
    qos.reliability().kind = fdds::RELIABLE_RELIABILITY_QOS;
    qos.durability().kind = fdds::TRANSIENT_LOCAL_DURABILITY_QOS;
    qos.history().kind = fdds::KEEP_LAST_HISTORY_QOS;
    qos.history().depth = 1;
    qos.endpoint().history_memory_policy = eprosima::fastrtps::rtps::DYNAMIC_REUSABLE_MEMORY_MODE;
    if (id == TopicId::kSlaveCommand) qos.history().depth = kSlaveCommandDepth;
    // A trajectory may exceed one datagram: fragments are sent from a separate thread.
    if (id == TopicId::kTrajectory) qos.publish_mode().kind = fdds::ASYNCHRONOUS_PUBLISH_MODE;
  }
  return qos;
}

fdds::DataReaderQos DefaultReaderQos(TopicId id) {
  fdds::DataReaderQos qos = fdds::DATAREADER_QOS_DEFAULT;
  qos.data_sharing().off();
  if (IsStream(id)) {
    qos.reliability().kind = fdds::BEST_EFFORT_RELIABILITY_QOS;
    qos.durability().kind = fdds::VOLATILE_DURABILITY_QOS;
    qos.history().kind = fdds::KEEP_LAST_HISTORY_QOS;
    qos.history().depth = kStreamReaderDepth;
    qos.endpoint().history_memory_policy = eprosima::fastrtps::rtps::PREALLOCATED_MEMORY_MODE;
  } else {
    qos.reliability().kind = fdds::RELIABLE_RELIABILITY_QOS;
    qos.durability().kind = fdds::TRANSIENT_LOCAL_DURABILITY_QOS;
    qos.history().kind = fdds::KEEP_LAST_HISTORY_QOS;
    qos.history().depth = id == TopicId::kSlaveCommand ? kSlaveCommandDepth : 1;
    qos.endpoint().history_memory_policy = eprosima::fastrtps::rtps::DYNAMIC_REUSABLE_MEMORY_MODE;
  }
  return qos;
}

void CheckRealtimeTypes() {
  teleop_msgs::msg::MasterStatePubSubType master;
  teleop_msgs::msg::ForceCommandPubSubType command;
  teleop_msgs::msg::ProxyStatePubSubType proxy;
  teleop_msgs::msg::SlaveStatePubSubType slave;
  for (const fdds::TopicDataType* type : {static_cast<const fdds::TopicDataType*>(&master),
                                          static_cast<const fdds::TopicDataType*>(&command),
                                          static_cast<const fdds::TopicDataType*>(&proxy),
                                          static_cast<const fdds::TopicDataType*>(&slave)}) {
    if (!type->is_plain() || !type->is_bounded()) {
      throw std::runtime_error(std::string("message type ") + type->getName() +
                               " must be plain and bounded (fixed-size fields only) for the "
                               "1 kHz loops; regenerate idl/ without sequences or strings");
    }
  }
}

const char* ToString(MasterStatus s) {
  switch (s) {
    case MasterStatus::kWaitingForCommand:
      return "waiting_for_command";
    case MasterStatus::kCommanded:
      return "commanded";
    case MasterStatus::kWatchdogFading:
      return "watchdog_fading";
    case MasterStatus::kWatchdogZero:
      return "watchdog_zero";
  }
  return "unknown";
}
const char* ToString(ProxyStatus s) {
  switch (s) {
    case ProxyStatus::kWaitingForMaster:
      return "waiting_for_master";
    case ProxyStatus::kTracking:
      return "tracking";
    case ProxyStatus::kMasterLost:
      return "master_lost";
  }
  return "unknown";
}
const char* ToString(SlaveStatus s) {
  switch (s) {
    case SlaveStatus::kWaitingForProxy:
      return "waiting_for_proxy";
    case SlaveStatus::kFollowing:
      return "following";
    case SlaveStatus::kProxyLost:
      return "proxy_lost";
    case SlaveStatus::kClutched:
      return "clutched";
  }
  return "unknown";
}

std::uint8_t FixtureCode(core::FixtureKind kind) {
  switch (kind) {
    case core::FixtureKind::kFreehand:
      return 0;
    case core::FixtureKind::kDirectActive:
      return 1;
    case core::FixtureKind::kActive:
      return 2;
    case core::FixtureKind::kPassive:
      return 3;
  }
  return 255;
}

bool FixtureFromCode(std::uint8_t code, core::FixtureKind& kind) {
  switch (code) {
    case 0:
      kind = core::FixtureKind::kFreehand;
      return true;
    case 1:
      kind = core::FixtureKind::kDirectActive;
      return true;
    case 2:
      kind = core::FixtureKind::kActive;
      return true;
    case 3:
      kind = core::FixtureKind::kPassive;
      return true;
    default:
      return false;
  }
}

}  // namespace teleop::dds
