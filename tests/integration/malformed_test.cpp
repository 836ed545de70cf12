// No bytes from the wire can crash a node (issue "Safe on a shared network", item 1): a raw
// writer publishes, under each topic's real name and type name, payloads that do not decode (a
// wrong encapsulation header, 0xFF fill, truncation, seeded random bytes) and the corpus
// made from a valid sample of each type (tests/fuzz: header `00 07 00 00` over a valid body,
// every boolean 0x02 and 0xFF); master_node, proxy_node and slave_node must go on running, and
// their streams must go on flowing. The same corpus is checked in process by wire_corpus_test.
#include "../fuzz/wire_harness.hpp"
#include "process.hpp"

#include <teleop/config/config.hpp>
#include <teleop/dds/participant.hpp>
#include <teleop/rt/clock.hpp>

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/topic/TopicDataType.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>

#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstring>
#include <memory>
#include <random>
#include <thread>
#include <vector>

namespace teleop::testing {
namespace {

namespace fdds = eprosima::fastdds::dds;
using Bytes = std::vector<unsigned char>;

/// A type support that writes whatever bytes it is given, under another type's name.
class RawBytesType : public fdds::TopicDataType {
 public:
  explicit RawBytesType(const std::string& type_name) {
    setName(type_name.c_str());
    m_typeSize = 8192;
    m_isGetKeyDefined = false;
  }
  bool serialize(void* data, eprosima::fastrtps::rtps::SerializedPayload_t* payload) override {
    const Bytes& bytes = *static_cast<const Bytes*>(data);
    if (bytes.size() > payload->max_size) return false;
    std::memcpy(payload->data, bytes.data(), bytes.size());
    payload->length = static_cast<std::uint32_t>(bytes.size());
    return true;
  }
  bool deserialize(eprosima::fastrtps::rtps::SerializedPayload_t*, void*) override { return false; }
  std::function<std::uint32_t()> getSerializedSizeProvider(void* data) override {
    return [data] { return static_cast<std::uint32_t>(static_cast<Bytes*>(data)->size()); };
  }
  void* createData() override { return new Bytes(); }
  void deleteData(void* data) override { delete static_cast<Bytes*>(data); }
  bool getKey(void*, eprosima::fastrtps::rtps::InstanceHandle_t*, bool) override { return false; }
};

/// The payloads that used to abort a node, and seeded random ones.
std::vector<Bytes> BadPayloads(std::size_t size, unsigned seed) {
  std::vector<Bytes> out;
  Bytes wrong_header(size + 4, 0x00);
  wrong_header[1] = 0x07;  // 00 07 00 00: no such encapsulation.
  out.push_back(wrong_header);
  out.push_back(Bytes(size + 4, 0xFF));  // Header and body 0xFF.
  Bytes ff_body(size + 4, 0xFF);         // A valid header, booleans 0xFF.
  ff_body[0] = 0x00;
  ff_body[1] = 0x01;
  ff_body[2] = ff_body[3] = 0x00;
  out.push_back(ff_body);
  out.push_back(Bytes{0x00, 0x01, 0x00, 0x00, 0x01, 0x02, 0x03});  // Truncated.
  Bytes huge_count(64, 0x00);  // A sequence or string length of 2^32-16 in the first field.
  huge_count[1] = 0x01;
  huge_count[4] = huge_count[5] = huge_count[6] = 0xFF;
  huge_count[7] = 0xF0;
  out.push_back(huge_count);
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> byte(0, 255);
  for (int i = 0; i < 20; ++i) {
    Bytes random(4 + static_cast<std::size_t>(rng() % (2 * size + 1)));
    for (auto& b : random) b = static_cast<unsigned char>(byte(rng));
    if (i % 2 == 0) {  // Half with a valid header, so the body is what is parsed.
      random[0] = 0x00;
      random[1] = 0x01;
      random[2] = random[3] = 0x00;
    }
    out.push_back(random);
  }
  return out;
}

/// Publishes raw bytes on one of the project's topics.
class RawWriter {
 public:
  RawWriter(dds::Participant& participant, dds::TopicId id, const std::string& type_name,
            const std::string& name_space)
      : participant_(participant.raw()) {
    fdds::TypeSupport support(new RawBytesType(type_name));
    support.register_type(participant_);
    topic_ = participant_->create_topic(dds::TopicName(name_space, id), type_name,
                                        fdds::TOPIC_QOS_DEFAULT);
    publisher_ = participant_->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
    fdds::DataWriterQos qos = dds::DefaultWriterQos(id);
    qos.history().kind = fdds::KEEP_ALL_HISTORY_QOS;
    qos.endpoint().history_memory_policy = eprosima::fastrtps::rtps::DYNAMIC_REUSABLE_MEMORY_MODE;
    writer_ = publisher_->create_datawriter(topic_, qos);
  }
  ~RawWriter() {
    if (writer_ != nullptr) publisher_->delete_datawriter(writer_);
    if (publisher_ != nullptr) participant_->delete_publisher(publisher_);
    if (topic_ != nullptr) participant_->delete_topic(topic_);
  }
  bool ok() const { return writer_ != nullptr; }
  int matched() const {
    fdds::PublicationMatchedStatus status;
    writer_->get_publication_matched_status(status);
    return status.current_count;
  }
  void Write(Bytes bytes) { writer_->write(&bytes); }

 private:
  fdds::DomainParticipant* participant_;
  fdds::Topic* topic_ = nullptr;
  fdds::Publisher* publisher_ = nullptr;
  fdds::DataWriter* writer_ = nullptr;
};

template <typename PubSubType>
std::string TypeName() {
  PubSubType type;
  return type.getName();
}

TEST(MalformedSamples, NoPayloadCrashesANodeAndTheStreamsGoOn) {
  config::DdsConfig d;
  d.domain = 20 + static_cast<int>(getpid() % 200);
  d.name_space = "bad" + std::to_string(getpid());
  const std::string path = WriteTempFile(
      "malformed.yaml",
      "trajectory:\n"
      "  curve: {type: line, start: [-10.0, 0.0, 0.0], end: [10.0, 0.0, 0.0]}\n"
      "  speed: {type: constant, speed: 0.05}\n"
      "operator: {type: tracking, hand_stiffness: 50.0, hand_damping: 2.0, lead_time: 0.05}\n"
      "dds: {domain: " +
          std::to_string(d.domain) + ", namespace: " + d.name_space +
          "}\n"
          "slaves:\n  - {id: 1}\n");
  const std::string log = "/tmp/teleop_it_" + std::to_string(getpid()) + "_bad_";
  auto slave = std::make_unique<Process>(
      BinDir() + "/slave_node", std::vector<std::string>{"--config", path, "--slave-id", "1"},
      log + "slave.log");
  auto proxy = std::make_unique<Process>(
      BinDir() + "/proxy_node", std::vector<std::string>{"--config", path}, log + "proxy.log");
  auto master = std::make_unique<Process>(
      BinDir() + "/master_node", std::vector<std::string>{"--config", path}, log + "master.log");

  dds::Participant participant(d, "teleop_test_reader");
  // A participant of its own: a topic name exists once per participant, with one type.
  dds::Participant attacker(d, "teleop_test_attacker");
  std::atomic<std::uint64_t> proxy_states{0}, master_states{0}, slave_states{0};
  auto proxy_reader = participant.MakeReader<teleop_msgs::msg::ProxyState>(
      [&](const teleop_msgs::msg::ProxyState&) { ++proxy_states; });
  auto master_reader = participant.MakeReader<teleop_msgs::msg::MasterState>(
      [&](const teleop_msgs::msg::MasterState&) { ++master_states; });
  auto slave_reader = participant.MakeReader<teleop_msgs::msg::SlaveState>(
      [&](const teleop_msgs::msg::SlaveState&) { ++slave_states; });
  const std::int64_t until = rt::MonotonicNs() + 15'000'000'000LL;
  while ((proxy_states < 500 || master_states < 500 || slave_states < 500) &&
         rt::MonotonicNs() < until) {
    SleepS(0.02);
  }
  ASSERT_GE(master_states.load(), 500u) << master->Log();
  ASSERT_GE(proxy_states.load(), 500u) << proxy->Log();
  ASSERT_GE(slave_states.load(), 500u) << slave->Log();

  using namespace teleop_msgs::msg;
  struct Target {
    dds::TopicId id;
    std::string type_name;
    std::string wire_type;  // fuzz::WireTarget::name()
  };
  const std::vector<Target> targets = {
      {dds::TopicId::kMasterState, TypeName<MasterStatePubSubType>(), "MasterState"},
      {dds::TopicId::kForceCommand, TypeName<ForceCommandPubSubType>(), "ForceCommand"},
      {dds::TopicId::kProxyState, TypeName<ProxyStatePubSubType>(), "ProxyState"},
      {dds::TopicId::kSlaveState, TypeName<SlaveStatePubSubType>(), "SlaveState"},
      {dds::TopicId::kFixtureCommand, TypeName<FixtureCommandPubSubType>(), "FixtureCommand"},
      {dds::TopicId::kTrajectory, TypeName<TrajectoryPubSubType>(), "Trajectory"},
      {dds::TopicId::kSlaveCommand, TypeName<SlaveCommandPubSubType>(), "SlaveCommand"},
  };
  const auto wire_targets = fuzz::MakeTargets();
  unsigned seed = 1;
  for (const Target& target : targets) {
    RawWriter writer(attacker, target.id, target.type_name, d.name_space);
    ASSERT_TRUE(writer.ok()) << target.type_name;
    const std::int64_t match_until = rt::MonotonicNs() + 5'000'000'000LL;
    while (writer.matched() == 0 && rt::MonotonicNs() < match_until) SleepS(0.01);
    ASSERT_GT(writer.matched(), 0) << "nobody reads " << target.type_name;
    std::vector<Bytes> payloads = BadPayloads(256, seed++);
    std::size_t corpus = 0;
    for (const auto& wire : wire_targets) {
      if (wire->name() != target.wire_type) continue;
      for (const fuzz::Bytes& b : fuzz::KnownBadPayloads(*wire)) {
        if (!b.empty()) payloads.push_back(b);  // An empty sample is not sent by Fast DDS.
        corpus += !b.empty();
      }
    }
    ASSERT_GE(corpus, 4u) << target.wire_type;
    // Paced (1 ms apart): a burst of ~90 best-effort samples could be lost whole to a stalled
    // reader on a loaded machine, and a node that received none of them cannot show it drops them.
    for (const Bytes& payload : payloads) {
      for (int repeat = 0; repeat < 3; ++repeat) {
        writer.Write(payload);
        SleepS(0.001);
      }
    }
    SleepS(0.3);
    ASSERT_TRUE(master->running()) << target.type_name << "\n" << master->Log();
    ASSERT_TRUE(proxy->running()) << target.type_name << "\n" << proxy->Log();
    ASSERT_TRUE(slave->running()) << target.type_name << "\n" << slave->Log();
  }

  // The streams still flow: a second's worth after the attack (bounds a loaded machine keeps).
  const std::uint64_t proxy_before = proxy_states, master_before = master_states,
                      slave_before = slave_states;
  SleepS(1.0);
  EXPECT_GT(master_states - master_before, 300u);
  EXPECT_GT(proxy_states - proxy_before, 300u);
  EXPECT_GT(slave_states - slave_before, 300u);

  for (auto* p : {master.get(), proxy.get(), slave.get()}) p->Signal(SIGTERM);
  for (auto* p : {master.get(), proxy.get(), slave.get()}) {
    ASSERT_TRUE(p->Wait(5.0));
    EXPECT_EQ(p->ExitCode(), 0) << p->Log();
    // The attack reached the node and was dropped there (not filtered somewhere before).
    EXPECT_NE(p->Log().find("malformed DDS sample(s) dropped"), std::string::npos) << p->Log();
  }
  CleanSharedMemory();
}

}  // namespace
}  // namespace teleop::testing
