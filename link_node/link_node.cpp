#include "link_node.hpp"

#include "datagram_relay.hpp"
#include "direction.hpp"

#include <teleop/config/config.hpp>
#include <teleop/dds/topics.hpp>
#include <teleop/link_node/wire.hpp>
#include <teleop/rt/clock.hpp>
#include <teleop/rt/process.hpp>

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/TopicDescription.hpp>

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <stdexcept>

namespace teleop::link_node {

namespace fdds = eprosima::fastdds::dds;
using namespace teleop_msgs::msg;
using ReturnCode = eprosima::fastrtps::types::ReturnCode_t;

// A reliable DDS writer would have retransmitted what the model drops. Independent loss 0 draws
// nothing from the generator, so the streams' Gilbert-Elliott chain is left as it is.
link::ImpairmentParams ReliableVariant(link::ImpairmentParams p) {
  p.loss = 0.0;
  p.loss_model = link::LossModel::kIndependent;
  p.duplicate = 0.0;
  p.queue_bytes = 1e12;
  return p;
}

class LinkNode::LaneBase {
 public:
  virtual ~LaneBase() = default;
  /// Release thread, without the direction's mutex: writes the sample of `slot`.
  virtual void Write(int slot) noexcept = 0;
  /// Under the direction's mutex: `slot` is free again.
  virtual void Free(int slot) noexcept = 0;
  /// Deletes the reader (no listener call after it returns).
  virtual void Close() = 0;
};

namespace {

/// One topic in one direction: a reader in the source domain, a writer in the other, the slots
/// of its samples in flight.
template <typename Msg>
class Lane final : public LinkNode::LaneBase, private fdds::DataReaderListener {
 public:
  using Traits = dds::MessageTraits<Msg>;
  Lane(LinkNode::Direction& direction, int index, int slots, dds::Participant& to)
      : direction_(direction), index_(index), pool_(static_cast<std::size_t>(slots)) {
    reliable_ = !(Traits::kTopic == dds::TopicId::kMasterState ||
                  Traits::kTopic == dds::TopicId::kForceCommand ||
                  Traits::kTopic == dds::TopicId::kProxyState ||
                  Traits::kTopic == dds::TopicId::kSlaveState);
    free_.reserve(pool_.size());
    for (int i = slots - 1; i >= 0; --i) free_.push_back(i);
    writer_ = to.MakeWriter<Msg>();
  }
  ~Lane() override { Close(); }

  fdds::InstanceHandle_t WriterHandle() const { return writer_->raw()->get_instance_handle(); }

  /// Starts taking samples in `from` (its topic exists: the other direction's writer made it),
  /// skipping those of the emulator's own writer `own` there.
  void Listen(dds::Participant& from, fdds::Subscriber* subscriber, fdds::InstanceHandle_t own) {
    ignore_ = own;
    subscriber_ = subscriber;
    const std::string name = dds::TopicName(from.config().name_space, Traits::kTopic);
    fdds::TopicDescription* topic = from.raw()->lookup_topicdescription(name);
    if (topic == nullptr) throw std::runtime_error("link_node: topic " + name + " not created");
    reader_ = subscriber->create_datareader(topic, dds::DefaultReaderQos(Traits::kTopic), this);
    if (reader_ == nullptr)
      throw std::runtime_error("link_node: cannot create the reader of " + name);
  }

  void Write(int slot) noexcept override { writer_->Write(pool_[static_cast<std::size_t>(slot)]); }
  void Free(int slot) noexcept override { free_.push_back(slot); }
  void Close() override {
    if (reader_ == nullptr) return;
    reader_->set_listener(nullptr);
    subscriber_->delete_datareader(reader_);
    reader_ = nullptr;
  }

 private:
  void on_data_available(fdds::DataReader* reader) override {
    fdds::SampleInfo info;
    while (reader->take_next_sample(&scratch_, &info) == ReturnCode::RETCODE_OK) {
      if (!info.valid_data || info.publication_handle == ignore_) continue;
      Offer();
    }
  }

  std::size_t Bytes() {
    if constexpr (Traits::kRealtime) {
      return type_.m_typeSize + kHeaderBytes;  // Plain: a fixed CDR size.
    } else {
      return type_.getSerializedSizeProvider(&scratch_)() + kHeaderBytes;
    }
  }

  void Offer() {
    const std::size_t bytes = Bytes();
    LinkNode::Direction& d = direction_;
    if (Queue(d, bytes))
      d.wake.notify_one();  // After the unlock: the thread wakes to a free mutex.
  }

  /// Under the direction's mutex: the model's decision, the copies into slots. True when
  /// something was queued.
  bool Queue(LinkNode::Direction& d, std::size_t bytes) {
    std::lock_guard<std::mutex> lock(d.mutex);
    // Arrivals in the order the model sees them (listeners of several topics race for the lock).
    const std::int64_t arrival = std::max(rt::MonotonicNs(), d.last_arrival_ns);
    d.last_arrival_ns = arrival;
    ++d.stats.received;
    const link::Decision decision =
        link::Impair(reliable_ ? d.reliable_params : d.params, d.state, arrival, bytes);
    if (decision.copies == 0) {
      if (decision.drop == link::Drop::kQueueFull) {
        ++d.stats.dropped_queue;
      } else {
        ++d.stats.dropped_loss;
      }
      return false;
    }
    if (decision.copies > 1) ++d.stats.duplicated;
    for (int c = 0; c < decision.copies; ++c) {
      if (free_.empty() || d.heap.size() == d.heap.capacity()) {
        ++d.stats.dropped_overflow;
        continue;
      }
      const int slot = free_.back();
      free_.pop_back();
      pool_[static_cast<std::size_t>(slot)] = scratch_;
      d.heap.push_back({decision.release_ns[static_cast<std::size_t>(c)], d.order++, arrival,
                        static_cast<std::int64_t>(bytes), index_, slot});
      std::push_heap(d.heap.begin(), d.heap.end(), Later{});
    }
    return true;
  }

  LinkNode::Direction& direction_;
  const int index_;
  bool reliable_ = false;
  std::vector<Msg> pool_;
  std::vector<int> free_;  // Under the direction's mutex.
  std::unique_ptr<dds::Writer<Msg>> writer_;
  fdds::Subscriber* subscriber_ = nullptr;
  fdds::DataReader* reader_ = nullptr;
  fdds::InstanceHandle_t ignore_;
  typename Traits::PubSubType type_;
  Msg scratch_;  // Listener calls of one reader are serialised by Fast DDS.
};

}  // namespace

LinkNode::LinkNode(const dds::NodeContext& context, const Options& options) : context_(context) {
  const config::TeleopConfig& cfg = context.config;
  const bool datagrams = !options.datagram_port_a.empty();
  domain_a_ = cfg.dds.domain;
  domain_b_ = datagrams ? domain_a_ : options.domain_b ? *options.domain_b : cfg.link.domain;
  seed_ = options.seed ? *options.seed : static_cast<std::uint64_t>(cfg.link.seed);
  if (!datagrams && std::getenv("ROS_DISCOVERY_SERVER") != nullptr &&
      *std::getenv("ROS_DISCOVERY_SERVER") != '\0') {
    // One Discovery Server does not keep domains A and B apart: the lanes would read their own
    // writes (Fast DDS 2.9 then crashed in its intraprocess delivery).
    throw config::ConfigError(
        "ROS_DISCOVERY_SERVER: expected unset for the topic relay (domains A and B would meet "
        "through the server and the relay forward its own output; across hosts use link.relay: "
        "datagrams, docs/link.md), found '" +
        std::string(std::getenv("ROS_DISCOVERY_SERVER")) + "'");
  }
  if (!datagrams && domain_b_ == domain_a_) {
    throw config::ConfigError("link.domain (--domain-b): expected a domain other than domain A (" +
                              std::to_string(domain_a_) + "), found " + std::to_string(domain_b_));
  }
  const link::ImpairmentParams ab = config::LinkImpairmentFor(cfg.link.a_to_b);
  const link::ImpairmentParams ba = config::LinkImpairmentFor(cfg.link.b_to_a);
  core::ProblemList problems;
  problems.Append("link.a_to_b", ab.Validate());
  problems.Append("link.b_to_a", ba.Validate());
  if (!problems.empty())
    throw config::ConfigError(core::ParameterError(problems.problems()).what());
  source_id_ = dds::NewSourceId();
  directions_[0] = std::make_unique<Direction>(0, ab, seed_);
  directions_[1] = std::make_unique<Direction>(1, ba, seed_ + 1);

  config::DdsConfig dds_a = cfg.dds, dds_b = cfg.dds;
  dds_b.domain = domain_b_;
  if (datagrams) {
    relay_ = std::make_unique<DatagramRelay>(options.datagram_port_a, options.datagram_port_b,
                                             *directions_[0], *directions_[1]);
    // The ports stay in the namespace they were opened in; the participant joins a host's.
    if (!options.dds_netns.empty()) rt::EnterNetworkNamespace(options.dds_netns);
    a_ = std::make_unique<dds::Participant>(dds_a, "teleop_link_a");
  } else {
    a_ = std::make_unique<dds::Participant>(dds_a, "teleop_link_a");
    b_ = std::make_unique<dds::Participant>(dds_b, "teleop_link_b");
    sub_a_ = a_->raw()->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
    sub_b_ = b_->raw()->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
    if (sub_a_ == nullptr || sub_b_ == nullptr)
      throw std::runtime_error("link_node: no subscriber");
    const std::size_t capacity = 4 * kStreamSlots + 3 * kCommandSlots;
    for (auto& d : directions_) d->heap.reserve(capacity);

    AddTopic<MasterState>(kStreamSlots);
    AddTopic<ForceCommand>(kStreamSlots);
    AddTopic<ProxyState>(kStreamSlots);
    AddTopic<SlaveState>(kStreamSlots);
    AddTopic<FixtureCommand>(kCommandSlots);
    AddTopic<Trajectory>(kCommandSlots);
    AddTopic<SlaveCommand>(kCommandSlots);
    for (auto& d : directions_) {
      Direction& direction = *d;
      direction.thread = std::thread([this, &direction] {
        ReleaseLoop(
            direction,
            [this](const Pending& p) {
              lanes_[static_cast<std::size_t>(p.lane)]->Write(p.slot);
              return true;
            },
            [this](const Pending& p) { lanes_[static_cast<std::size_t>(p.lane)]->Free(p.slot); });
      });
    }
  }

  state_a_ = a_->MakeWriter<LinkState>();
  if (b_) state_b_ = b_->MakeWriter<LinkState>();
  const auto on_command = [this](const LinkCommand& c) {
    std::lock_guard<std::mutex> lock(command_mutex_);
    if (commands_.size() < 64) commands_.push_back(c);
  };
  command_a_ = a_->MakeReader<LinkCommand>(on_command);
  if (b_) command_b_ = b_->MakeReader<LinkCommand>(on_command);
  if (datagrams) {
    relay_->Start();
    spdlog::info(
        "link {}: datagram relay between port {} (A: the master's host) and port {} (B: the "
        "bridge), domain {}, namespace '{}', seed {}",
        cfg.link.id, options.datagram_port_a, options.datagram_port_b, domain_a_,
        cfg.dds.name_space, seed_);
  } else {
    spdlog::info("link {}: domain A {} <-> domain B {}, namespace '{}', seed {}", cfg.link.id,
                 domain_a_, domain_b_, cfg.dds.name_space, seed_);
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(20));  // The threads set their policy.
  for (auto& d : directions_) {
    std::lock_guard<std::mutex> lock(d->mutex);
    if (!d->realtime) {
      spdlog::info(
          "release thread {}: SCHED_FIFO refused, normal scheduling (its wake-up "
          "latency is in LinkState's lateness)",
          d->index == 0 ? "A -> B" : "B -> A");
    }
  }
  if (relay_ && !relay_->ReceiversRealtime()) {
    spdlog::info("datagram receivers: SCHED_FIFO refused, normal scheduling");
  }
  spdlog::info("A -> B: {}", Describe(ab));
  spdlog::info("B -> A: {}", Describe(ba));
}

template <typename Msg>
void LinkNode::AddTopic(int slots) {
  const int index = static_cast<int>(lanes_.size());
  auto ab = std::make_unique<Lane<Msg>>(*directions_[0], index, slots, *b_);
  auto ba = std::make_unique<Lane<Msg>>(*directions_[1], index + 1, slots, *a_);
  Lane<Msg>* ab_raw = ab.get();
  Lane<Msg>* ba_raw = ba.get();
  lanes_.push_back(std::move(ab));
  lanes_.push_back(std::move(ba));
  ab_raw->Listen(*a_, sub_a_, ba_raw->WriterHandle());
  ba_raw->Listen(*b_, sub_b_, ab_raw->WriterHandle());
}

LinkNode::~LinkNode() {
  relay_.reset();  // Its receivers and release threads end first.
  command_a_.reset();
  command_b_.reset();
  for (auto& lane : lanes_) lane->Close();
  for (auto& d : directions_) {
    if (!d) continue;
    {
      std::lock_guard<std::mutex> lock(d->mutex);
      d->stop = true;
    }
    d->wake.notify_all();
    if (d->thread.joinable()) d->thread.join();
  }
  lanes_.clear();
  state_a_.reset();
  state_b_.reset();
  if (sub_a_ != nullptr) a_->raw()->delete_subscriber(sub_a_);
  if (sub_b_ != nullptr) b_->raw()->delete_subscriber(sub_b_);
}

void LinkNode::ApplyCommand(const LinkCommand& c) {
  const config::LinkConfig& link = context_.config.link;
  if (c.revision() <= last_revision_) return;  // Seen in the other domain, or older.
  if (c.link_id() != 0 && c.link_id() != static_cast<std::uint32_t>(link.id)) return;
  last_revision_ = c.revision();
  std::array<link::ImpairmentParams, 2> next;
  core::ProblemList problems;
  for (std::size_t i = 0; i < 2; ++i) {
    {
      std::lock_guard<std::mutex> lock(directions_[i]->mutex);
      next[i] = directions_[i]->params;
    }
    if (c.directions() & (1u << i)) {
      next[i] = link_node::ApplyCommand(c, next[i]);
      problems.Append(i == 0 ? "a_to_b" : "b_to_a", next[i].Validate());
    }
  }
  if (!problems.empty() || (c.directions() & (kAToB | kBToA)) == 0) {
    ++rejected_;
    last_ok_ = false;
    std::string text;
    for (const auto& p : problems.problems()) text += "\n  " + p;
    spdlog::warn("link command {} refused (nothing changed):{}", c.revision(),
                 text.empty() ? std::string(" no direction") : text);
    return;
  }
  for (std::size_t i = 0; i < 2; ++i) {
    if (!(c.directions() & (1u << i))) continue;
    std::lock_guard<std::mutex> lock(directions_[i]->mutex);
    directions_[i]->params = next[i];
    directions_[i]->reliable_params = ReliableVariant(next[i]);
    directions_[i]->wake.notify_one();  // A shorter delay may make a sample due sooner.
  }
  ++applied_;
  last_ok_ = true;
  spdlog::info("link command {}: A -> B: {}; B -> A: {}", c.revision(), Describe(next[0]),
               Describe(next[1]));
}

void LinkNode::Publish() {
  LinkState s;
  s.seq(++seq_);
  s.stamp_ns(rt::MonotonicNs());
  s.source_id(source_id_);
  s.link_id(static_cast<std::uint32_t>(context_.config.link.id));
  s.domain_a(static_cast<std::uint32_t>(domain_a_));
  s.domain_b(static_cast<std::uint32_t>(domain_b_));
  s.seed(seed_);
  s.last_command_revision(last_revision_);
  s.last_command_ok(last_ok_);
  s.commands_applied(applied_);
  s.commands_rejected(rejected_);
  for (std::size_t i = 0; i < 2; ++i) {
    LinkDirectionState& out = s.direction()[i];
    std::lock_guard<std::mutex> lock(directions_[i]->mutex);
    const DirectionStats& st = directions_[i]->stats;
    FillParams(directions_[i]->params, out);
    out.received(st.received);
    out.forwarded(st.forwarded);
    out.dropped_loss(st.dropped_loss);
    out.dropped_queue(st.dropped_queue);
    out.dropped_overflow(st.dropped_overflow);
    out.duplicated(st.duplicated);
    out.bytes(st.bytes);
    for (std::size_t b = 0; b < st.histogram.size(); ++b)
      out.delay_histogram()[b] = st.histogram[b];
    const double n = st.forwarded > 0 ? static_cast<double>(st.forwarded) : 1.0;
    out.delay_mean(st.delay_sum / n);
    out.delay_max(st.delay_max);
    out.lateness_mean(st.lateness_sum / n);
    out.lateness_max(st.lateness_max);
    out.late_over_100us(st.late_over_100us);
  }
  state_a_->Write(s);
  if (state_b_) state_b_->Write(s);
  last_state_ = s;
}

int LinkNode::Run() {
  constexpr std::int64_t kPublishNs = 100'000'000;  // LinkState at 10 Hz.
  constexpr std::int64_t kReportNs = 10'000'000'000;
  std::int64_t deadline = rt::MonotonicNs();
  std::int64_t next_report = deadline + kReportNs;
  std::vector<LinkCommand> batch;
  while (!context_.ShouldStop(rt::MonotonicNs())) {
    {
      std::lock_guard<std::mutex> lock(command_mutex_);
      batch.swap(commands_);
    }
    std::sort(batch.begin(), batch.end(), [](const LinkCommand& x, const LinkCommand& y) {
      return x.revision() < y.revision();
    });
    for (const LinkCommand& c : batch) ApplyCommand(c);
    batch.clear();
    Publish();
    if (rt::MonotonicNs() >= next_report) {
      next_report += kReportNs;
      spdlog::info("{}", Describe(last_state_));
    }
    rt::WaitForNextPeriod(deadline, kPublishNs);
  }
  spdlog::info("stopping: {}", Describe(last_state_));
  if (relay_) {
    spdlog::info("datagram relay: transport checksums completed in {} frames (checksum offload)",
                 relay_->ChecksumsCompleted());
  }
  return 0;
}

}  // namespace teleop::link_node
