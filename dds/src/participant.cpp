#include <teleop/dds/participant.hpp>

#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>

namespace teleop::dds {

namespace fdds = eprosima::fastdds::dds;
using eprosima::fastrtps::types::ReturnCode_t;

namespace {
constexpr const char* kParticipantProfile = "teleop_participant";
}

Participant::Participant(const config::DdsConfig& config, const std::string& node_name)
    : config_(config) {
  core::ProblemList problems;  // The rule LoadConfig applies (dds/settings.hpp).
  problems.Append("dds", Validate(config));
  problems.ThrowIfAny();
  auto* factory = fdds::DomainParticipantFactory::get_instance();
  // Reads FASTRTPS_DEFAULT_PROFILES_FILE (or ./DEFAULT_FASTRTPS_PROFILES.xml) if present.
  factory->load_profiles();

  fdds::DomainParticipantQos qos = factory->get_default_participant_qos();
  if (factory->get_participant_qos_from_profile(kParticipantProfile, qos) != ReturnCode_t::RETCODE_OK) {
    // Explicit defaults: a dead peer is forgotten after 3 s instead of 20 s.
    qos.wire_protocol().builtin.discovery_config.leaseDuration = eprosima::fastrtps::Duration_t(3, 0);
    qos.wire_protocol().builtin.discovery_config.leaseDuration_announcementperiod =
        eprosima::fastrtps::Duration_t(1, 0);
  }
  qos.name(node_name);
  if (config.udp_only) {
    // UDPv4 only: no shared-memory transport (data sharing is off on every endpoint anyway).
    qos.transport().use_builtin_transports = false;
    qos.transport().user_transports.clear();
    qos.transport().user_transports.push_back(
        std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>());
  }
  participant_ = factory->create_participant(config.domain, qos);
  if (participant_ == nullptr) {
    throw std::runtime_error("cannot create the DDS participant '" + node_name + "' on domain " +
                             std::to_string(config.domain));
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
