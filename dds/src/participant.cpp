#include <teleop/dds/participant.hpp>

#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastdds/rtps/transport/shared_mem/SharedMemTransportDescriptor.h>
#include <fastrtps/utils/IPLocator.h>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>

#include <spdlog/spdlog.h>

#include <arpa/inet.h>

#include <algorithm>
#include <cstdlib>
#include <stdexcept>
#include <vector>

namespace teleop::dds {

namespace fdds = eprosima::fastdds::dds;
using eprosima::fastrtps::types::ReturnCode_t;

namespace {
constexpr const char* kParticipantProfile = "teleop_participant";
constexpr const char* kDiscoveryServerVariable = "ROS_DISCOVERY_SERVER";
constexpr const char* kInterfaceVariable = "TELEOP_DDS_INTERFACE";
constexpr const char* kStaticPeersVariable = "ROS_STATIC_PEERS";
/// Participants of one host reached by unicast discovery on loopback (participant ids 0..N-1):
/// a launch with 16 slaves, its monitors and command-line tools stay well below.
constexpr std::uint32_t kLoopbackPeers = 48;

/// DDS stays on this machine: UDP bound to loopback only (as ROS 2's LOCALHOST discovery range),
/// discovery by unicast to the loopback peers (it works where lo has no multicast flag) and by
/// multicast on lo where it has.
void StayOnLoopback(fdds::DomainParticipantQos& qos, bool shared_memory) {
  auto udp = std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>();
  udp->interfaceWhiteList = {"127.0.0.1"};
  udp->maxInitialPeersRange = kLoopbackPeers;
  qos.transport().use_builtin_transports = false;
  qos.transport().user_transports.clear();
  if (shared_memory) {
    qos.transport().user_transports.push_back(
        std::make_shared<eprosima::fastdds::rtps::SharedMemTransportDescriptor>());
  }
  qos.transport().user_transports.push_back(udp);
  eprosima::fastrtps::rtps::Locator_t peer;
  eprosima::fastrtps::rtps::IPLocator::setIPv4(peer, 127, 0, 0, 1);
  auto& builtin = qos.wire_protocol().builtin;
  builtin.initialPeersList.clear();
  builtin.initialPeersList.push_back(peer);
  eprosima::fastrtps::rtps::Locator_t multicast;
  eprosima::fastrtps::rtps::IPLocator::setIPv4(multicast, 239, 255, 0, 1);
  builtin.initialPeersList.push_back(multicast);
}

}  // namespace

std::vector<std::string> ParseStaticPeers(const std::string& text) {
  std::vector<std::string> peers;
  std::size_t begin = 0;
  while (begin <= text.size()) {
    const std::size_t end = std::min(text.find(';', begin), text.size());
    const std::string peer = text.substr(begin, end - begin);
    in_addr parsed{};
    if (!peer.empty() && inet_pton(AF_INET, peer.c_str(), &parsed) != 1) {
      throw std::invalid_argument(std::string(kStaticPeersVariable) +
                                  ": expected IPv4 addresses separated by ';', found '" + peer +
                                  "' in '" + text + "'");
    }
    if (!peer.empty()) peers.push_back(peer);
    begin = end + 1;
  }
  if (peers.empty()) {
    throw std::invalid_argument(std::string(kStaticPeersVariable) +
                                ": expected at least one IPv4 address, found '" + text + "'");
  }
  return peers;
}

namespace {

/// Across hosts without a server (docs/deployment.md, "Static peers"): with ROS_STATIC_PEERS
/// set, the SIMPLE discovery of DDS by unicast to the participant ids 0..N-1 of each listed
/// address, no multicast sent; UDPv4 on TELEOP_DDS_INTERFACE when given. Unlike the Discovery
/// Server of Fast DDS 2.9, this works with DDS Security.
void WithStaticPeers(fdds::DomainParticipantQos& qos, const std::vector<std::string>& peers) {
  auto udp = std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>();
  if (const char* address = std::getenv(kInterfaceVariable); address != nullptr && *address) {
    udp->interfaceWhiteList = {address};
  }
  udp->maxInitialPeersRange = kLoopbackPeers;
  qos.transport().use_builtin_transports = false;
  qos.transport().user_transports.clear();
  qos.transport().user_transports.push_back(udp);
  auto& builtin = qos.wire_protocol().builtin;
  builtin.initialPeersList.clear();
  for (const std::string& address : peers) {
    eprosima::fastrtps::rtps::Locator_t peer;
    eprosima::fastrtps::rtps::IPLocator::setIPv4(peer, address);
    builtin.initialPeersList.push_back(peer);
  }
}

/// Across hosts (docs/deployment.md, "The network"): with ROS_DISCOVERY_SERVER set, Fast DDS
/// makes the participant a client of those Discovery Servers (it reads the variable itself).
/// UDPv4 only, on the one interface TELEOP_DDS_INTERFACE (an IPv4 address) when given, else on
/// every interface; no loopback peers. The single interface matters on Fast DDS 2.9: a peer on
/// the same host would otherwise be reached at 127.0.0.1 instead of its announced address, and
/// the library's statistics module asserts on that substitution.
void AcrossHosts(fdds::DomainParticipantQos& qos) {
  auto udp = std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>();
  if (const char* address = std::getenv(kInterfaceVariable); address != nullptr && *address) {
    udp->interfaceWhiteList = {address};
  }
  qos.transport().use_builtin_transports = false;
  qos.transport().user_transports.clear();
  qos.transport().user_transports.push_back(udp);
  qos.wire_protocol().builtin.initialPeersList.clear();
}
}  // namespace

Participant::Participant(const DdsConfig& config, const std::string& node_name) : config_(config) {
  if (!config.security_dir.empty()) {
    SecurityRole role;
    if (!RoleForParticipant(node_name, role)) {
      throw SecurityError("participant '" + node_name + "' has no security role (known: " +
                          "teleop_master, teleop_proxy, teleop_slave_<id>, teleop_cli, " +
                          "teleop_launch, teleop_echo, teleop_status, teleop_record); run it "
                          "without a keystore or give it a role");
    }
    role_ = role;
  }
  Create(node_name);
}

Participant::Participant(const DdsConfig& config, const std::string& node_name,
                         const SecurityRole& role)
    : config_(config) {
  if (!config.security_dir.empty()) role_ = role;
  Create(node_name);
}

void Participant::Create(const std::string& node_name) {
  const DdsConfig& config = config_;
  core::ProblemList problems;  // The rule LoadConfig applies (dds/settings.hpp).
  problems.Append("dds", Validate(config));
  problems.ThrowIfAny();
  auto* factory = fdds::DomainParticipantFactory::get_instance();
  // Reads FASTRTPS_DEFAULT_PROFILES_FILE (or ./DEFAULT_FASTRTPS_PROFILES.xml) if present.
  factory->load_profiles();

  fdds::DomainParticipantQos qos = factory->get_default_participant_qos();
  if (factory->get_participant_qos_from_profile(kParticipantProfile, qos) !=
      ReturnCode_t::RETCODE_OK) {
    // Explicit defaults: a dead peer is forgotten after 3.5 s instead of 20 s. The lease is no
    // multiple of the 1 s announcement period on purpose: with 3 s, an outage that lost two
    // announcements had the third arrive as the Discovery Server's lease expired, and Fast DDS
    // 2.9's server then dropped the client for good (docs/deployment.md, "Outages").
    qos.wire_protocol().builtin.discovery_config.leaseDuration =
        eprosima::fastrtps::Duration_t(3, 500'000'000);
    qos.wire_protocol().builtin.discovery_config.leaseDuration_announcementperiod =
        eprosima::fastrtps::Duration_t(1, 0);
  }
  qos.name(node_name);
  // UDPv4 on loopback only, plus shared memory unless udp_only (data sharing is off on every
  // endpoint anyway).
  const char* servers = std::getenv(kDiscoveryServerVariable);
  const char* static_peers = std::getenv(kStaticPeersVariable);
  if (servers != nullptr && *servers && static_peers != nullptr && *static_peers) {
    throw std::invalid_argument(std::string(kStaticPeersVariable) +
                                ": expected unset with ROS_DISCOVERY_SERVER (one discovery: "
                                "the server's or the static peers'), found '" +
                                static_peers + "'");
  }
  if (servers != nullptr && *servers) {
    AcrossHosts(qos);
  } else if (static_peers != nullptr && *static_peers) {
    WithStaticPeers(qos, ParseStaticPeers(static_peers));
  } else {
    StayOnLoopback(qos, !config.udp_only);
  }
  if (role_) {
    // Checked here because Fast DDS refuses a bad keystore without saying which file is wrong.
    CheckKeystore(config.security_dir, *role_, config.domain);
    for (const auto& [name, value] : SecurityProperties(config.security_dir, *role_)) {
      qos.properties().properties().emplace_back(name, value);
    }
  }
  participant_ = factory->create_participant(config.domain, qos);
  if (participant_ == nullptr) {
    throw std::runtime_error(
        "cannot create the DDS participant '" + node_name + "' on domain " +
        std::to_string(config.domain) +
        (role_ ? " (secure, role " + role_->Name() + ", keystore " + config.security_dir + ")"
               : std::string()));
  }
  publisher_ = participant_->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
  subscriber_ = participant_->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
  if (publisher_ == nullptr || subscriber_ == nullptr) {
    participant_->delete_contained_entities();
    factory->delete_participant(participant_);
    throw std::runtime_error("cannot create the publisher/subscriber of '" + node_name + "'");
  }
}

Participant::~Participant() {
  if (const std::uint64_t malformed = MalformedSamples(); malformed > 0) {
    spdlog::warn("{} malformed DDS sample(s) dropped (undecodable bytes on a topic)", malformed);
  }
  // Writers and readers belong to their owners and must be gone already; anything left over is
  // deleted here.
  participant_->delete_contained_entities();
  fdds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
}

fdds::Topic* Participant::GetTopic(TopicId id, fdds::TopicDataType* type) {
  fdds::TypeSupport support(type);  // Owns `type` from here on.
  auto found = topics_.find(id);
  if (found != topics_.end()) return found->second;
  if (support.register_type(participant_) != ReturnCode_t::RETCODE_OK) {
    throw std::runtime_error(std::string("cannot register type ") + support.get_type_name());
  }
  const std::string name = TopicName(config_.name_space, id);
  fdds::Topic* topic =
      participant_->create_topic(name, support.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
  if (topic == nullptr) throw std::runtime_error("cannot create topic " + name);
  topics_[id] = topic;
  return topic;
}

fdds::DataWriterQos Participant::WriterQos(TopicId id) const {
  fdds::DataWriterQos qos = DefaultWriterQos(id);
  publisher_->get_datawriter_qos_from_profile(std::string(TopicKey(id)) + "_writer", qos);
  return qos;
}

fdds::DataReaderQos Participant::ReaderQos(TopicId id) const {
  fdds::DataReaderQos qos = DefaultReaderQos(id);
  subscriber_->get_datareader_qos_from_profile(std::string(TopicKey(id)) + "_reader", qos);
  return qos;
}

}  // namespace teleop::dds
