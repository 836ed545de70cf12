#pragma once
// One DDS participant per node: domain, namespace and transport from DdsConfig; typed writers and
// readers with the QoS of topics.hpp (or of an XML profile). Entities are created in a fixed
// order, each checked, and deleted in reverse order by the destructors. Set-up throws
// std::runtime_error with a message saying what failed; Write/Take never throw.

#include <teleop/dds/guarded_type.hpp>
#include <teleop/dds/security.hpp>
#include <teleop/dds/settings.hpp>
#include <teleop/dds/topics.hpp>

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>

#include <atomic>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>

namespace teleop::dds {

class Participant;

/// Typed writer. Write() is safe in the 1 kHz loop for the plain types (preallocated history).
template <typename Msg>
class Writer {
 public:
  Writer(eprosima::fastdds::dds::Publisher* publisher, eprosima::fastdds::dds::DataWriter* writer)
      : publisher_(publisher), writer_(writer) {}
  ~Writer() { publisher_->delete_datawriter(writer_); }
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;

  bool Write(const Msg& msg) noexcept { return writer_->write(const_cast<Msg*>(&msg)); }
  int MatchedReaders() const {
    eprosima::fastdds::dds::PublicationMatchedStatus status;
    writer_->get_publication_matched_status(status);
    return status.current_count;
  }
  /// Reliable topics: waits until every matched reader acknowledged, at most `timeout_s`.
  bool WaitForAcknowledgments(double timeout_s) {
    return writer_->wait_for_acknowledgments(eprosima::fastrtps::Duration_t(timeout_s)) ==
           eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK;
  }
  eprosima::fastdds::dds::DataWriter* raw() { return writer_; }

 private:
  eprosima::fastdds::dds::Publisher* publisher_;
  eprosima::fastdds::dds::DataWriter* writer_;
};

/// Typed reader. With a callback, every valid sample is taken in the DDS listener thread and
/// handed to the callback (which must only copy it into a slot). Without, the owner polls with
/// WaitTake().
template <typename Msg>
class Reader : private eprosima::fastdds::dds::DataReaderListener {
 public:
  using Callback = std::function<void(const Msg&)>;
  Reader(eprosima::fastdds::dds::Subscriber* subscriber, Callback callback)
      : subscriber_(subscriber), callback_(std::move(callback)) {}
  ~Reader() {
    if (reader_ != nullptr) {
      reader_->set_listener(nullptr);
      subscriber_->delete_datareader(reader_);
    }
  }
  Reader(const Reader&) = delete;
  Reader& operator=(const Reader&) = delete;

  /// Takes the next unread sample into `out`, waiting at most `timeout_s`. Polling mode only.
  bool WaitTake(Msg& out, double timeout_s) {
    if (TakeOne(out)) return true;
    if (!reader_->wait_for_unread_message(eprosima::fastrtps::Duration_t(timeout_s))) return false;
    return TakeOne(out);
  }
  bool TakeOne(Msg& out) {
    eprosima::fastdds::dds::SampleInfo info;
    while (reader_->take_next_sample(&out, &info) ==
           eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
      if (info.valid_data) return true;
    }
    return false;
  }
  int MatchedWriters() const {
    eprosima::fastdds::dds::SubscriptionMatchedStatus status;
    reader_->get_subscription_matched_status(status);
    return status.current_count;
  }
  std::uint64_t received() const { return received_.load(std::memory_order_relaxed); }

 private:
  friend class Participant;
  eprosima::fastdds::dds::DataReaderListener* listener() { return callback_ ? this : nullptr; }
  void on_data_available(eprosima::fastdds::dds::DataReader* reader) override {
    std::lock_guard<std::mutex> lock(mutex_);  // Listener calls may come from several threads.
    eprosima::fastdds::dds::SampleInfo info;
    while (reader->take_next_sample(&sample_, &info) ==
           eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      received_.fetch_add(1, std::memory_order_relaxed);
      callback_(sample_);
    }
  }

  eprosima::fastdds::dds::Subscriber* subscriber_;
  eprosima::fastdds::dds::DataReader* reader_ = nullptr;
  Callback callback_;
  std::mutex mutex_;
  Msg sample_;
  std::atomic<std::uint64_t> received_{0};
};

/// The IPv4 addresses of ROS_STATIC_PEERS ("A;B;C", as ROS 2 writes it; empty entries skipped);
/// throws std::invalid_argument naming the variable, what was expected and what was found.
std::vector<std::string> ParseStaticPeers(const std::string& text);

class Participant {
 public:
  /// Validates `config` (domain 0..232, namespace), creates the participant named `node_name`.
  /// With `config.security_dir` set, the participant is secure (docs/security.md) with the role
  /// RoleForParticipant(node_name); a name without a role, or a keystore CheckKeystore refuses,
  /// throws SecurityError.
  Participant(const DdsConfig& config, const std::string& node_name);
  /// The same with an explicit security role (used when `config.security_dir` is set).
  Participant(const DdsConfig& config, const std::string& node_name, const SecurityRole& role);
  ~Participant();
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;

  template <typename Msg>
  std::unique_ptr<Writer<Msg>> MakeWriter() {
    using Traits = MessageTraits<Msg>;
    auto* topic = GetTopic(Traits::kTopic, new GuardedType<typename Traits::PubSubType>());
    auto* writer = publisher_->create_datawriter(topic, WriterQos(Traits::kTopic));
    if (writer == nullptr)
      throw std::runtime_error("cannot create the writer of " + topic->get_name());
    return std::make_unique<Writer<Msg>>(publisher_, writer);
  }
  /// `callback` empty: polling mode (Reader::WaitTake).
  template <typename Msg>
  std::unique_ptr<Reader<Msg>> MakeReader(typename Reader<Msg>::Callback callback = {}) {
    using Traits = MessageTraits<Msg>;
    auto* topic = GetTopic(Traits::kTopic, new GuardedType<typename Traits::PubSubType>());
    auto reader = std::make_unique<Reader<Msg>>(subscriber_, std::move(callback));
    reader->reader_ =
        subscriber_->create_datareader(topic, ReaderQos(Traits::kTopic), reader->listener());
    if (reader->reader_ == nullptr)
      throw std::runtime_error("cannot create the reader of " + topic->get_name());
    return reader;
  }

  const DdsConfig& config() const { return config_; }
  /// The role this participant authenticated as; empty when it is not secure.
  const std::optional<SecurityRole>& security_role() const { return role_; }
  eprosima::fastdds::dds::DomainParticipant* raw() { return participant_; }

 private:
  eprosima::fastdds::dds::Topic* GetTopic(TopicId id, eprosima::fastdds::dds::TopicDataType* type);
  eprosima::fastdds::dds::DataWriterQos WriterQos(TopicId id) const;
  eprosima::fastdds::dds::DataReaderQos ReaderQos(TopicId id) const;

  void Create(const std::string& node_name);

  DdsConfig config_;
  std::optional<SecurityRole> role_;
  eprosima::fastdds::dds::DomainParticipant* participant_ = nullptr;
  eprosima::fastdds::dds::Publisher* publisher_ = nullptr;
  eprosima::fastdds::dds::Subscriber* subscriber_ = nullptr;
  std::map<TopicId, eprosima::fastdds::dds::Topic*> topics_;
};

}  // namespace teleop::dds
