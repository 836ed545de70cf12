// `teleop record --mcap FILE`: every chosen topic as it arrives, into an MCAP file (profile ros2,
// cdr channels, ros2msg schemas from idl/), and `teleop replay FILE`: a recording republished on
// its topics with its original timing. docs/recording.md, "MCAP recordings".
// Over 500 lines: the recorder and the replayer share the topic table, the schemas and the
// type-support plumbing of every message type; apart, each would repeat them.
//
// Threads of the recorder: the DDS listener threads only copy each sample into a preallocated
// ring of its topic (no allocation for the 1 kHz types, no lock, no I/O; a full ring drops the
// sample and counts it); one writer thread drains the rings, serialises each sample with its
// fastddsgen type support (the bytes Fast DDS sends, encapsulation header included), counts
// sequence gaps per source, and writes the MCAP file.
// Over 500 lines on purpose: record and replay share the topic tables, the schemas and the
// timing code; apart they would repeat them.
#include "mcap_commands.hpp"

#include "cli_checks.hpp"

#include <teleop/dds/participant.hpp>
#include <teleop/mcap/mcap.hpp>
#include <teleop/mcap/ros2msg.hpp>
#include <teleop/rt/clock.hpp>
#include <teleop/rt/realtime.hpp>
#include <teleop/rt/signals.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <sstream>
#include <thread>
#include <type_traits>
#include <vector>

namespace teleop::tools {

using dds::TopicId;

namespace {

constexpr TopicId kAllTopics[] = {
    TopicId::kMasterState,    TopicId::kForceCommand, TopicId::kProxyState,  TopicId::kSlaveState,
    TopicId::kFixtureCommand, TopicId::kTrajectory,   TopicId::kSlaveCommand};

std::int64_t RealtimeNs() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000LL + ts.tv_nsec;
}

/// rosbag2's offered_qos_profiles (the YAML list of rmw QoS profiles, rmw enum values: history
/// 1 keep_last, reliability 1 reliable / 2 best_effort, durability 1 transient_local / 2
/// volatile, liveliness 1 automatic), from the QoS our writers offer (dds/topics.cpp).
std::string OfferedQosProfiles(TopicId id) {
  namespace fdds = eprosima::fastdds::dds;
  const fdds::DataWriterQos qos = dds::DefaultWriterQos(id);
  const char* infinite = "\n    sec: 2147483647\n    nsec: 4294967295";
  std::ostringstream out;
  out << "- history: " << (qos.history().kind == fdds::KEEP_LAST_HISTORY_QOS ? 1 : 2)
      << "\n  depth: " << qos.history().depth
      << "\n  reliability: " << (qos.reliability().kind == fdds::RELIABLE_RELIABILITY_QOS ? 1 : 2)
      << "\n  durability: "
      << (qos.durability().kind == fdds::TRANSIENT_LOCAL_DURABILITY_QOS ? 1 : 2)
      << "\n  deadline:" << infinite << "\n  lifespan:" << infinite
      << "\n  liveliness: 1\n  liveliness_lease_duration:" << infinite
      << "\n  avoid_ros_namespace_conventions: false";
  return out.str();
}

/// Ring of one topic. Producer: the reader's listener (Reader serialises its calls); consumer:
/// the writer thread.
template <typename Msg>
class TopicTap {
 public:
  struct Slot {
    Msg msg;
    std::int64_t log_ns = 0;
  };
  explicit TopicTap(std::size_t capacity) : slots_(capacity) {}

  void Push(const Msg& m) {
    const std::size_t head = head_.load(std::memory_order_relaxed);
    if (head - tail_.load(std::memory_order_acquire) >= slots_.size()) {
      dropped_.fetch_add(1, std::memory_order_relaxed);
      return;
    }
    Slot& slot = slots_[head % slots_.size()];
    slot.msg = m;
    slot.log_ns = RealtimeNs();
    head_.store(head + 1, std::memory_order_release);
  }
  template <typename F>
  std::size_t Drain(F&& f) {
    std::size_t tail = tail_.load(std::memory_order_relaxed), n = 0;
    const std::size_t head = head_.load(std::memory_order_acquire);
    for (; tail != head; ++tail, ++n) {
      f(slots_[tail % slots_.size()]);
      tail_.store(tail + 1, std::memory_order_release);
    }
    return n;
  }
  std::uint64_t dropped() const { return dropped_.load(std::memory_order_relaxed); }

 private:
  std::vector<Slot> slots_;
  std::atomic<std::size_t> head_{0}, tail_{0};
  std::atomic<std::uint64_t> dropped_{0};
};

struct TopicCounts {
  std::uint64_t written = 0, gaps = 0, reordered = 0, sources = 0;
};

class ChannelRecorder {
 public:
  virtual ~ChannelRecorder() = default;
  /// Writes what the queue holds; returns the number of samples.
  virtual std::size_t Drain(mcap::McapWriter& writer, std::ostream* seen) = 0;
  virtual std::uint64_t dropped() const = 0;
  virtual void Stop() = 0;
  TopicId id{};
  TopicCounts counts;
};

template <typename Msg>
class TypedChannelRecorder final : public ChannelRecorder {
 public:
  TypedChannelRecorder(dds::Participant& participant, TopicId topic, std::uint16_t channel,
                       std::size_t capacity)
      : tap_(capacity), channel_(channel), payload_(Initial()) {
    id = topic;
    reader_ = participant.MakeReader<Msg>([this](const Msg& m) { tap_.Push(m); });
  }
  void Stop() override { reader_.reset(); }
  std::uint64_t dropped() const override { return tap_.dropped(); }

  std::size_t Drain(mcap::McapWriter& writer, std::ostream* seen) override {
    return tap_.Drain([&](const typename TopicTap<Msg>::Slot& slot) {
      const Msg& m = slot.msg;
      const std::uint32_t size = type_.getSerializedSizeProvider(const_cast<Msg*>(&m))();
      if (payload_.max_size < size) payload_.reserve(size);
      payload_.length = 0;
      payload_.pos = 0;
      if (!type_.serialize(const_cast<Msg*>(&m), &payload_)) return;
      ++sequence_;
      writer.Write(channel_, sequence_, static_cast<std::uint64_t>(slot.log_ns),
                   static_cast<std::uint64_t>(m.stamp_ns()), payload_.data, payload_.length);
      ++counts.written;
      std::uint64_t seq = 0;
      std::uint32_t source = 0;
      // Streams (and the view's pointer samples) carry seq and source_id; commands a revision.
      if constexpr (dds::MessageTraits<Msg>::kRealtime ||
                    std::is_same_v<Msg, teleop_msgs::msg::OperatorInput> ||
                    std::is_same_v<Msg, teleop_msgs::msg::LinkState>) {
        seq = m.seq();
        source = m.source_id();
        auto [it, fresh] = last_seq_.emplace(source, seq);
        if (fresh) {
          ++counts.sources;
        } else if (seq > it->second) {
          counts.gaps += seq - it->second - 1;
          it->second = seq;
        } else {
          ++counts.reordered;
        }
      } else {
        seq = m.revision();
      }
      if (seen != nullptr) {
        *seen << dds::TopicKey(id) << ',' << source << ',' << seq << ',' << m.stamp_ns() << ','
              << slot.log_ns << '\n';
      }
    });
  }

 private:
  static std::uint32_t Initial() {
    typename dds::MessageTraits<Msg>::PubSubType type;
    return std::max<std::uint32_t>(type.m_typeSize, 1024);
  }
  TopicTap<Msg> tap_;
  std::uint16_t channel_;
  typename dds::MessageTraits<Msg>::PubSubType type_;
  eprosima::fastrtps::rtps::SerializedPayload_t payload_;
  std::uint32_t sequence_ = 0;
  std::map<std::uint32_t, std::uint64_t> last_seq_;
  std::unique_ptr<dds::Reader<Msg>> reader_;
};

std::unique_ptr<ChannelRecorder> MakeRecorder(dds::Participant& p, TopicId id,
                                              std::uint16_t channel) {
  using namespace teleop_msgs::msg;
  // Rings: ~2 s of a 1 kHz stream (the writer thread drains every few ms); slave/state carries
  // every slave (8 at 1 kHz in a full launch).
  switch (id) {
    case TopicId::kMasterState:
      return std::make_unique<TypedChannelRecorder<MasterState>>(p, id, channel, 2048);
    case TopicId::kForceCommand:
      return std::make_unique<TypedChannelRecorder<ForceCommand>>(p, id, channel, 2048);
    case TopicId::kProxyState:
      return std::make_unique<TypedChannelRecorder<ProxyState>>(p, id, channel, 2048);
    case TopicId::kSlaveState:
      return std::make_unique<TypedChannelRecorder<SlaveState>>(p, id, channel, 16384);
    case TopicId::kFixtureCommand:
      return std::make_unique<TypedChannelRecorder<FixtureCommand>>(p, id, channel, 64);
    case TopicId::kTrajectory:
      return std::make_unique<TypedChannelRecorder<Trajectory>>(p, id, channel, 16);
    case TopicId::kSlaveCommand:
      return std::make_unique<TypedChannelRecorder<SlaveCommand>>(p, id, channel, 64);
    case TopicId::kLinkState:
      return std::make_unique<TypedChannelRecorder<LinkState>>(p, id, channel, 64);
    case TopicId::kLinkCommand:
      return std::make_unique<TypedChannelRecorder<LinkCommand>>(p, id, channel, 64);
    case TopicId::kOperatorInput:
      return std::make_unique<TypedChannelRecorder<OperatorInput>>(p, id, channel, 256);
  }
  throw std::logic_error("unknown topic");
}

}  // namespace

const char* TopicTypeName(TopicId id) {
  switch (id) {
    case TopicId::kMasterState:
      return "MasterState";
    case TopicId::kForceCommand:
      return "ForceCommand";
    case TopicId::kProxyState:
      return "ProxyState";
    case TopicId::kSlaveState:
      return "SlaveState";
    case TopicId::kFixtureCommand:
      return "FixtureCommand";
    case TopicId::kTrajectory:
      return "Trajectory";
    case TopicId::kSlaveCommand:
      return "SlaveCommand";
    case TopicId::kLinkState:
      return "LinkState";
    case TopicId::kLinkCommand:
      return "LinkCommand";
    case TopicId::kOperatorInput:
      return "OperatorInput";
  }
  return "?";
}

std::string RosTopicName(const std::string& name_space, TopicId id) {
  return "/" + (name_space.empty() ? std::string() : name_space + "/") + "teleop/" +
         dds::TopicSuffix(id);
}

bool TopicOfChannel(const std::string& topic, TopicId& id) {
  for (TopicId candidate : kAllTopics) {
    const std::string tail = std::string("teleop/") + dds::TopicSuffix(candidate);
    if (topic.size() >= tail.size() &&
        topic.compare(topic.size() - tail.size(), tail.size(), tail) == 0 &&
        (topic.size() == tail.size() || topic[topic.size() - tail.size() - 1] == '/')) {
      id = candidate;
      return true;
    }
  }
  return false;
}

int RecordMcap(const McapRecordOptions& options, const DdsOptions& dds_options) {
  std::vector<TopicId> topics;
  for (const std::string& text : options.topics) {
    TopicId id;
    if (!dds::ParseTopic(text, id)) {
      std::string known;
      for (TopicId t : kAllTopics)
        known += std::string(known.empty() ? "" : ", ") + dds::TopicKey(t);
      throw config::ConfigError("record --topics: expected one of " + known + ", found '" + text +
                                "'");
    }
    if (std::find(topics.begin(), topics.end(), id) == topics.end()) topics.push_back(id);
  }
  if (topics.empty()) topics.assign(std::begin(kAllTopics), std::end(kAllTopics));

  const config::DdsConfig dds_cfg = dds_options.Resolve();
  mcap::McapWriterOptions writer_options;
  writer_options.compression = mcap::ParseCompression(options.compression, "record --compression");
  writer_options.chunk_duration_ns = static_cast<std::int64_t>(options.chunk_s * 1e9);
  rt::InstallStopHandlers();
  mcap::McapWriter writer(options.path, writer_options);
  writer.AddMetadata(
      "teleop", {{"publish_time_clock", "CLOCK_MONOTONIC (the samples' stamp_ns)"},
                 {"log_time_clock", "CLOCK_REALTIME at receipt"},
                 {"realtime_minus_monotonic_ns", std::to_string(RealtimeNs() - rt::MonotonicNs())},
                 {"domain", std::to_string(dds_cfg.domain)},
                 {"namespace", dds_cfg.name_space}});
  if (options.dds_priority > 0) {
    // The participant's threads inherit this thread's policy (rt/realtime.hpp).
    rt::RealtimeRequest request;
    request.enabled = true;
    request.dds_priority = options.dds_priority;
    const rt::RealtimeOutcome outcome = rt::ApplyProcessRealtime(request, rt::ReadRealtimeLimits());
    for (const std::string& line : outcome.applied) std::cerr << "teleop record: " << line << "\n";
    for (const std::string& line : outcome.refused) std::cerr << "teleop record: " << line << "\n";
  }
  dds::Participant participant(dds_cfg, "teleop_record");
  if (options.dds_priority > 0) {
    const std::string error = rt::MakeThisThreadNormal();  // The main thread and the writer.
    if (!error.empty()) std::cerr << "teleop record: " << error << "\n";
  }
  std::vector<std::unique_ptr<ChannelRecorder>> recorders;
  for (TopicId id : topics) {
    const std::string type = std::string("teleop_msgs/msg/") + TopicTypeName(id);
    const std::uint16_t schema =
        writer.AddSchema(type, "ros2msg", mcap::Ros2MsgSchema(type, mcap::ProjectStructs()));
    const std::uint16_t channel =
        writer.AddChannel(schema, RosTopicName(dds_cfg.name_space, id), "cdr",
                          {{"offered_qos_profiles", OfferedQosProfiles(id)}});
    recorders.push_back(MakeRecorder(participant, id, channel));
  }
  std::unique_ptr<std::ofstream> seen;
  if (!options.seen_log.empty()) {
    seen = std::make_unique<std::ofstream>(options.seen_log);
    if (!*seen) throw config::ConfigError("record --seen-log: cannot write " + options.seen_log);
    *seen << "topic,source_id,seq,stamp_ns,log_time_ns\n";
  }
  std::cerr << "teleop record: recording " << topics.size() << " topic(s) on " << Describe(dds_cfg)
            << " into " << options.path << " (MCAP, "
            << (options.compression.empty() ? "none" : options.compression) << ")"
            << (options.duration > 0 ? "" : " until Ctrl-C") << "\n";

  std::atomic<bool> stop{false};
  std::exception_ptr failure;
  std::thread io([&] {
    try {
      for (;;) {
        const bool last = stop.load();
        std::size_t n = 0;
        for (auto& r : recorders) n += r->Drain(writer, seen.get());
        writer.Poll();
        if (last) break;
        if (n == 0) std::this_thread::sleep_for(std::chrono::milliseconds(2));
      }
    } catch (...) {
      failure = std::current_exception();
    }
  });
  const std::int64_t start = rt::MonotonicNs();
  while (!rt::StopRequested() && failure == nullptr) {
    const double elapsed = static_cast<double>(rt::MonotonicNs() - start) * 1e-9;
    if (options.duration > 0 && elapsed >= options.duration) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  for (auto& r : recorders) r->Stop();  // No more callbacks; then the last drain.
  stop.store(true);
  io.join();
  if (seen) seen->flush();
  if (failure) std::rethrow_exception(failure);
  writer.Close();
  const double elapsed = static_cast<double>(rt::MonotonicNs() - start) * 1e-9;
  std::cerr << "teleop record: " << writer.messages_written() << " messages in "
            << writer.chunks_written() << " chunks over " << elapsed << " s to " << options.path
            << "\n";
  std::uint64_t missed = 0;
  for (const auto& r : recorders) {
    const TopicCounts& c = r->counts;
    std::cerr << "  " << dds::TopicKey(r->id) << ": " << c.written << " written";
    if (dds::TopicId::kFixtureCommand != r->id && dds::TopicId::kTrajectory != r->id &&
        dds::TopicId::kSlaveCommand != r->id) {
      std::cerr << ", " << c.sources << " source(s), missed (sequence gaps) " << c.gaps
                << ", repeated or reordered " << c.reordered;
    }
    std::cerr << ", dropped (queue full) " << r->dropped() << "\n";
    missed += c.gaps + r->dropped();
  }
  std::cerr << "teleop record: missed " << missed << " sample(s) in total\n";
  return 0;
}

// --- Replay ---

namespace {

class ChannelPublisher {
 public:
  virtual ~ChannelPublisher() = default;
  /// False when the bytes do not decode as the channel's type.
  virtual bool Publish(const std::vector<std::uint8_t>& bytes) = 0;
};

template <typename Msg>
class TypedChannelPublisher final : public ChannelPublisher {
 public:
  explicit TypedChannelPublisher(dds::Participant& p) : writer_(p.MakeWriter<Msg>()) {}
  bool Publish(const std::vector<std::uint8_t>& bytes) override {
    eprosima::fastrtps::rtps::SerializedPayload_t payload(static_cast<std::uint32_t>(bytes.size()));
    std::copy(bytes.begin(), bytes.end(), payload.data);
    payload.length = static_cast<std::uint32_t>(bytes.size());
    if (!type_.deserialize(&payload, &msg_)) return false;
    return writer_->Write(msg_);
  }

 private:
  dds::GuardedType<typename dds::MessageTraits<Msg>::PubSubType> type_;
  Msg msg_;
  std::unique_ptr<dds::Writer<Msg>> writer_;
};

std::unique_ptr<ChannelPublisher> MakePublisher(dds::Participant& p, TopicId id) {
  using namespace teleop_msgs::msg;
  switch (id) {
    case TopicId::kMasterState:
      return std::make_unique<TypedChannelPublisher<MasterState>>(p);
    case TopicId::kForceCommand:
      return std::make_unique<TypedChannelPublisher<ForceCommand>>(p);
    case TopicId::kProxyState:
      return std::make_unique<TypedChannelPublisher<ProxyState>>(p);
    case TopicId::kSlaveState:
      return std::make_unique<TypedChannelPublisher<SlaveState>>(p);
    case TopicId::kFixtureCommand:
      return std::make_unique<TypedChannelPublisher<FixtureCommand>>(p);
    case TopicId::kTrajectory:
      return std::make_unique<TypedChannelPublisher<Trajectory>>(p);
    case TopicId::kSlaveCommand:
      return std::make_unique<TypedChannelPublisher<SlaveCommand>>(p);
    case TopicId::kLinkState:
      return std::make_unique<TypedChannelPublisher<LinkState>>(p);
    case TopicId::kLinkCommand:
      return std::make_unique<TypedChannelPublisher<LinkCommand>>(p);
    case TopicId::kOperatorInput:
      return std::make_unique<TypedChannelPublisher<OperatorInput>>(p);
  }
  throw std::logic_error("unknown topic");
}

struct ReplayOptions {
  std::string path;
  double rate = 1.0;
  bool loop = false;
  double delay = 1.0;  // s between creating the writers and the first sample (discovery).
  std::vector<std::string> topics;
  DdsOptions dds;
};

int Replay(const ReplayOptions& options) {
  const mcap::McapFile file = mcap::ReadMcap(options.path);
  if (!file.complete) {
    std::cerr << "teleop replay: " << options.path << " was not finished (" << file.stopped
              << "): replaying its " << file.messages.size() << " complete messages\n";
  }
  std::vector<TopicId> only;
  for (const std::string& text : options.topics) {
    TopicId id;
    if (!dds::ParseTopic(text, id)) {
      throw config::ConfigError(
          "replay --topics: expected a topic key such as master_state, "
          "found '" +
          text + "'");
    }
    only.push_back(id);
  }
  const config::DdsConfig dds_cfg = options.dds.Resolve();
  if (!dds_cfg.security_dir.empty()) {
    throw config::ConfigError(
        "replay: it publishes every recorded topic, which no security role may (docs/security.md):"
        " expected an insecure system (--insecure), found keystore " +
        dds_cfg.security_dir);
  }
  rt::InstallStopHandlers();
  dds::Participant participant(dds_cfg, "teleop_replay");
  std::map<std::uint16_t, ChannelPublisher*> by_channel;
  std::map<TopicId, std::unique_ptr<ChannelPublisher>> publishers;
  for (const auto& [cid, channel] : file.channels) {
    TopicId id;
    if (channel.message_encoding != "cdr" || !TopicOfChannel(channel.topic, id)) {
      std::cerr << "teleop replay: skipping channel " << channel.topic << " (not a teleop topic)\n";
      continue;
    }
    if (!only.empty() && std::find(only.begin(), only.end(), id) == only.end()) continue;
    auto& pub = publishers[id];
    if (!pub) pub = MakePublisher(participant, id);
    by_channel[cid] = pub.get();
  }
  // In log-time order (a file's chunks are in arrival order per topic, not across topics).
  std::vector<const mcap::McapMessage*> order;
  for (const mcap::McapMessage& m : file.messages) {
    if (by_channel.count(m.channel_id)) order.push_back(&m);
  }
  std::stable_sort(order.begin(), order.end(),
                   [](const auto* a, const auto* b) { return a->log_time < b->log_time; });
  if (order.empty()) {
    std::cerr << "teleop replay: no message of a teleop topic in " << options.path << "\n";
    return 1;
  }
  std::cerr << "teleop replay: " << order.size() << " messages over "
            << static_cast<double>(order.back()->log_time - order.front()->log_time) * 1e-9
            << " s at rate " << options.rate << " on " << Describe(dds_cfg)
            << (options.loop ? ", looping until Ctrl-C" : "") << "\n";
  rt::SleepUntilNs(rt::MonotonicNs() + static_cast<std::int64_t>(options.delay * 1e9));
  std::uint64_t published = 0, undecodable = 0;
  do {
    const std::int64_t start = rt::MonotonicNs();
    const std::uint64_t t0 = order.front()->log_time;
    for (const mcap::McapMessage* m : order) {
      if (rt::StopRequested()) break;
      const std::int64_t due =
          start + static_cast<std::int64_t>(static_cast<double>(m->log_time - t0) / options.rate);
      if (due > rt::MonotonicNs()) rt::SleepUntilNs(due);
      if (by_channel[m->channel_id]->Publish(m->data)) {
        ++published;
      } else {
        ++undecodable;
      }
    }
  } while (options.loop && !rt::StopRequested());
  std::cerr << "teleop replay: " << published << " messages published";
  if (undecodable > 0) std::cerr << ", " << undecodable << " did not decode (skipped)";
  std::cerr << "\n";
  return 0;
}

}  // namespace

void RegisterReplayCommand(CLI::App& app, int& exit_code) {
  auto options = std::make_shared<ReplayOptions>();
  CLI::App* cmd = app.add_subcommand(
      "replay",
      "Republish an MCAP recording (teleop record --mcap) on its topics with its "
      "original timing (docs/recording.md)");
  cmd->add_option("file", options->path, "MCAP file")->required()->check(CLI::ExistingFile);
  cmd->add_option("--rate", options->rate, "Speed factor (2: twice as fast)")
      ->check(Finite(0.01, 100.0, "x", true));
  cmd->add_flag("--loop", options->loop, "Start again at the end, until Ctrl-C");
  cmd->add_option("--delay", options->delay,
                  "Wait this long after joining before the first sample (discovery), s")
      ->check(Duration());
  cmd->add_option("--topics", options->topics,
                  "Only these topics (master_state, proxy_state, ...; default: all recorded)");
  options->dds.Add(cmd, true);
  cmd->callback([options, &exit_code] { exit_code = Replay(*options); });
}

}  // namespace teleop::tools
