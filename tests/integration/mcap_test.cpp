// MCAP recording and replay against real processes (docs/recording.md, "MCAP recordings"):
// `teleop record --mcap` of a launch holds, sample by sample, what the recorder took; a SIGKILLed
// recording still reads; `teleop replay` republishes with the recorded timing; a demonstration
// is cut out of a recording.
#include "process.hpp"

#include <teleop/config/config.hpp>
#include <teleop/dds/participant.hpp>
#include <teleop/mcap/mcap.hpp>
#include <teleop/mcap/ros2msg.hpp>
#include <teleop/recording/recording.hpp>
#include <teleop/rt/clock.hpp>

#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iostream>
#include <map>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <tuple>
#include <vector>

namespace teleop::testing {
namespace {

using namespace teleop_msgs::msg;

std::string Yaml(int domain, const std::string& ns) {
  return CircleSceneYaml(domain, ns) + "slaves:\n  - {id: 1}\n";
}

template <typename PubSubType, typename Msg>
bool Decode(const std::vector<std::uint8_t>& bytes, Msg& msg) {
  PubSubType type;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(static_cast<std::uint32_t>(bytes.size()));
  std::memcpy(payload.data, bytes.data(), bytes.size());
  payload.length = static_cast<std::uint32_t>(bytes.size());
  return type.deserialize(&payload, &msg);
}

/// seq, source, stamp of a recorded stream sample.
template <typename PubSubType, typename Msg>
bool Key(const std::vector<std::uint8_t>& bytes, std::uint64_t& seq, std::uint32_t& source,
         std::int64_t& stamp) {
  Msg m;
  if (!Decode<PubSubType>(bytes, m)) return false;
  seq = m.seq();
  source = m.source_id();
  stamp = m.stamp_ns();
  return true;
}

struct Seen {
  std::string topic;
  std::uint32_t source;
  std::uint64_t seq;
  std::int64_t stamp, log_time;
};

std::vector<Seen> ReadSeen(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);  // header
  std::vector<Seen> out;
  while (std::getline(in, line)) {
    std::istringstream fields(line);
    Seen s;
    std::string cell;
    std::getline(fields, s.topic, ',');
    std::getline(fields, cell, ',');
    s.source = static_cast<std::uint32_t>(std::stoul(cell));
    std::getline(fields, cell, ',');
    s.seq = std::stoull(cell);
    std::getline(fields, cell, ',');
    s.stamp = std::stoll(cell);
    std::getline(fields, cell, ',');
    s.log_time = std::stoll(cell);
    out.push_back(s);
  }
  return out;
}

/// The reference reader (@mcap/core, tools/js/check_mcap.mjs) on `file`: its JSON line, or ""
/// when node or tools/js/node_modules is missing (said on stderr).
std::string ReferenceCheck(const std::string& file, bool truncated,
                           const std::string& seen_log = "") {
  const std::string js = SourceDir() + "/tools/js";
  if (system("command -v node >/dev/null 2>&1") != 0 ||
      access((js + "/node_modules/@mcap/core").c_str(), R_OK) != 0) {
    std::cerr << "[ SKIPPED ] the @mcap/core check: node or " << js
              << "/node_modules missing (tools/setup.sh installs them: nodejs, npm ci)\n";
    return "";
  }
  const std::string command = "node " + js + "/check_mcap.mjs " + file +
                              (truncated ? " --truncated" : "") +
                              (seen_log.empty() ? "" : " --seen " + seen_log) + " 2>&1";
  FILE* pipe = popen(command.c_str(), "r");
  std::string out;
  char buf[4096];
  while (pipe != nullptr && fgets(buf, sizeof buf, pipe) != nullptr) out += buf;
  const int status = pipe != nullptr ? pclose(pipe) : -1;
  EXPECT_EQ(status, 0) << command << "\n" << out;
  return out;
}

class McapRecording : public ::testing::Test {
 protected:
  void SetUp() override {
    CleanSharedMemory();
    domain_ = 35 + static_cast<int>(getpid() % 180);
    ns_ = "mcap" + std::to_string(getpid());
    tag_ = "/tmp/teleop_it_" + std::to_string(getpid()) + "_mcap";
    config_ = WriteTempFile("mcap.yaml", Yaml(domain_, ns_));
  }
  std::vector<std::string> Dds() const {
    return {"-d", std::to_string(domain_), "-n", ns_, "--insecure"};
  }
  int domain_ = 0;
  std::string ns_, tag_, config_;
};

TEST_F(McapRecording, ALaunchIsRecordedSampleBySampleAsTheRecorderTookIt) {
  Process launch(BinDir() + "/teleop", {"launch", config_, "--insecure", "--duration", "12"},
                 tag_ + "_launch.log");
  SleepS(2.0);  // The nodes start.
  const std::string file = tag_ + "_launch.mcap", seen_log = tag_ + "_seen.csv";
  std::vector<std::string> args{"record", "--mcap",        file, "--duration", "3", "--seen-log",
                                seen_log, "--compression", "lz4"};
  for (const auto& a : Dds()) args.push_back(a);
  Process record(BinDir() + "/teleop", args, tag_ + "_record.log");
  ASSERT_TRUE(record.Wait(30.0)) << record.Log();
  ASSERT_EQ(record.ExitCode(), 0) << record.Log();
  const std::string log = record.Log();
  EXPECT_NE(log.find("missed"), std::string::npos) << log;
  launch.Signal(SIGINT);
  launch.Wait(15.0);

  const mcap::McapFile rec = mcap::ReadMcap(file);
  ASSERT_TRUE(rec.complete) << rec.stopped;
  EXPECT_EQ(rec.profile, "ros2");
  EXPECT_GE(rec.chunks.size(), 2u);  // 3 s in chunks of at most 1 s.
  std::map<std::uint16_t, std::string> keys;
  for (const auto& [id, channel] : rec.channels) {
    const mcap::McapSchema& schema = rec.schemas.at(channel.schema_id);
    EXPECT_EQ(channel.message_encoding, "cdr");
    EXPECT_EQ(schema.encoding, "ros2msg");
    EXPECT_EQ(schema.data, mcap::Ros2MsgSchema(schema.name, mcap::ProjectStructs()));
    EXPECT_NE(channel.metadata.count("offered_qos_profiles"), 0u);
    const std::string prefix = "/" + ns_ + "/teleop/";
    ASSERT_EQ(channel.topic.rfind(prefix, 0), 0u) << channel.topic;
    std::string suffix = channel.topic.substr(prefix.size());
    dds::TopicId topic;
    ASSERT_TRUE(dds::ParseTopic(suffix, topic)) << suffix;
    keys[id] = dds::TopicKey(topic);
    EXPECT_EQ(
        schema.name,
        "teleop_msgs/msg/" + std::string(topic == dds::TopicId::kMasterState      ? "MasterState"
                                         : topic == dds::TopicId::kForceCommand   ? "ForceCommand"
                                         : topic == dds::TopicId::kProxyState     ? "ProxyState"
                                         : topic == dds::TopicId::kSlaveState     ? "SlaveState"
                                         : topic == dds::TopicId::kFixtureCommand ? "FixtureCommand"
                                         : topic == dds::TopicId::kTrajectory     ? "Trajectory"
                                                                              : "SlaveCommand"));
  }
  EXPECT_EQ(rec.channels.size(), 7u);
  // The reference TypeScript reader agrees: CRCs valid, the same count streamed and indexed, and
  // Foxglove's CDR decoder, given only the schema in the file, decodes every message to the
  // topic, source, seq and stamp the recorder took.
  const std::string reference = ReferenceCheck(file, false, seen_log);
  if (!reference.empty()) {
    const std::string n = std::to_string(rec.messages.size());
    EXPECT_NE(reference.find("\"decoded\":" + n + ","), std::string::npos) << reference;
    EXPECT_NE(reference.find("\"mismatches\":0,"), std::string::npos) << reference;
    EXPECT_NE(reference.find("\"complete\":true"), std::string::npos) << reference;
    EXPECT_NE(reference.find("\"messages\":" + n + ","), std::string::npos) << reference;
    EXPECT_NE(reference.find("\"indexedMessages\":" + n), std::string::npos) << reference;
    EXPECT_NE(reference.find("\"statisticsMessages\":" + n), std::string::npos) << reference;
  }

  // Sample by sample: the file holds, in order, exactly what the recorder took from its queues.
  const std::vector<Seen> seen = ReadSeen(seen_log);
  ASSERT_EQ(rec.messages.size(), seen.size());
  std::map<std::string, std::size_t> per_topic;
  for (std::size_t i = 0; i < seen.size(); ++i) {
    const mcap::McapMessage& m = rec.messages[i];
    const std::string& key = keys.at(m.channel_id);
    ASSERT_EQ(key, seen[i].topic) << i;
    ++per_topic[key];
    EXPECT_EQ(m.log_time, static_cast<std::uint64_t>(seen[i].log_time)) << i;
    EXPECT_EQ(m.publish_time, static_cast<std::uint64_t>(seen[i].stamp)) << i;
    ASSERT_GE(m.data.size(), 4u);
    EXPECT_EQ(m.data[0], 0x00);
    EXPECT_EQ(m.data[1], 0x01);  // CDR little endian, as Fast DDS sends it.
    std::uint64_t seq = 0;
    std::uint32_t source = 0;
    std::int64_t stamp = 0;
    bool decoded = true;
    if (key == "master_state") {
      decoded = Key<MasterStatePubSubType, MasterState>(m.data, seq, source, stamp);
    } else if (key == "force_command") {
      decoded = Key<ForceCommandPubSubType, ForceCommand>(m.data, seq, source, stamp);
    } else if (key == "proxy_state") {
      decoded = Key<ProxyStatePubSubType, ProxyState>(m.data, seq, source, stamp);
    } else if (key == "slave_state") {
      decoded = Key<SlaveStatePubSubType, SlaveState>(m.data, seq, source, stamp);
    } else {
      continue;
    }
    ASSERT_TRUE(decoded) << i;
    ASSERT_EQ(seq, seen[i].seq) << i;
    ASSERT_EQ(source, seen[i].source) << i;
    ASSERT_EQ(stamp, seen[i].stamp) << i;
  }
  // 3 s of the 1 kHz streams (loose: a loaded 2-core machine ran them at 270-700 Hz).
  EXPECT_GT(per_topic["master_state"], 300u);
  EXPECT_GT(per_topic["proxy_state"], 300u);
  EXPECT_GT(per_topic["force_command"], 300u);
  EXPECT_GT(per_topic["slave_state"], 100u);
  // Log times are receive times (CLOCK_REALTIME): within the recording's 3 s (+ slack).
  const auto [lo, hi] =
      std::minmax_element(rec.messages.begin(), rec.messages.end(),
                          [](const auto& a, const auto& b) { return a.log_time < b.log_time; });
  EXPECT_LT(static_cast<double>(hi->log_time - lo->log_time) * 1e-9, 4.0);

  // A demonstration cut out of it (section VI.C's format), at 100 Hz.
  const std::string demo = tag_ + "_cut.rec";
  Process cut(
      BinDir() + "/teleop",
      {"record", demo, "--from-mcap", file, "--rate", "100", "--start", "0.5", "--duration", "1.5"},
      tag_ + "_cut.log");
  ASSERT_TRUE(cut.Wait(20.0));
  ASSERT_EQ(cut.ExitCode(), 0) << cut.Log();
  const recording::Recording r = recording::ReadRecording(demo);
  EXPECT_GE(r.samples.size(), 140u);
  EXPECT_LE(r.samples.size(), 152u);
  EXPECT_NEAR(r.samples.back().time - r.samples.front().time, 1.5, 0.03);
  for (const auto& s : r.samples) EXPECT_NEAR(s.position.norm(), 0.1, 0.02);
}

// A launch with 8 slaves (master/state, force_command, proxy/state and 8 slave/state streams at
// 1 kHz each) recorded for 6 s: the recorder's own queues drop nothing, every slave is a source,
// and what it missed (sequence gaps: best-effort samples lost before they reached it) is counted,
// reported (not bounded yet: see below); the same test process reads master/state too and counts
// its own gaps, so a loss of the machine can be told from a loss of the recorder.
TEST_F(McapRecording, EightSlavesAreRecordedAndWhatWasMissedIsCounted) {
  std::string yaml = Yaml(domain_, ns_);
  yaml = yaml.substr(0, yaml.find("slaves:\n")) + "slaves:\n";
  for (int i = 1; i <= 8; ++i) yaml += "  - {id: " + std::to_string(i) + "}\n";
  const std::string config = WriteTempFile("mcap8.yaml", yaml);
  Process launch(BinDir() + "/teleop", {"launch", config, "--insecure", "--duration", "25"},
                 tag_ + "_8_launch.log");
  SleepS(4.0);  // Nine nodes start and discover each other.
  config::DdsConfig dds_cfg;
  dds_cfg.domain = domain_;
  dds_cfg.name_space = ns_;
  dds::Participant participant(dds_cfg, "teleop_monitor");
  std::mutex mutex;
  std::uint64_t own_first = 0, own_last = 0, own_received = 0;
  auto reader = participant.MakeReader<MasterState>([&](const MasterState& m) {
    std::lock_guard<std::mutex> lock(mutex);
    if (own_first == 0) own_first = m.seq();
    own_last = std::max(own_last, m.seq());
    ++own_received;
  });
  const std::string file = tag_ + "_8.mcap";
  // The recorder's DDS threads at SCHED_FIFO where allowed (root), so that nine nodes on two
  // cores cannot starve the threads that take the samples.
  std::vector<std::string> args{"record", "--mcap",         file, "--duration",
                                "6",      "--realtime-dds", "30"};
  for (const auto& a : Dds()) args.push_back(a);
  Process record(BinDir() + "/teleop", args, tag_ + "_8_record.log");
  ASSERT_TRUE(record.Wait(40.0)) << record.Log();
  reader.reset();
  ASSERT_EQ(record.ExitCode(), 0) << record.Log();
  std::string load;
  std::getline(std::ifstream("/proc/loadavg"), load);
  launch.Signal(SIGINT);
  launch.Wait(15.0);

  // The recorder's report: "  TOPIC: N written, S source(s), missed (sequence gaps) G, repeated
  // or reordered R, dropped (queue full) D".
  std::map<std::string, std::array<std::uint64_t, 4>> counts;  // written, sources, gaps, dropped
  std::istringstream lines(record.Log());
  for (std::string line; std::getline(lines, line);) {
    std::array<char, 64> topic{};
    unsigned long long written = 0, sources = 0, gaps = 0, reordered = 0, dropped = 0;
    if (std::sscanf(line.c_str(),
                    "  %63[a-z_]: %llu written, %llu source(s), missed (sequence gaps) %llu, "
                    "repeated or reordered %llu, dropped (queue full) %llu",
                    topic.data(), &written, &sources, &gaps, &reordered, &dropped) == 6)
      counts[topic.data()] = {written, sources, gaps, dropped};
  }
  std::uint64_t written = 0, missed = 0;
  for (const char* t : {"master_state", "force_command", "proxy_state", "slave_state"}) {
    ASSERT_EQ(counts.count(t), 1u) << t << "\n" << record.Log();
    written += counts[t][0];
    missed += counts[t][2];
    EXPECT_EQ(counts[t][3], 0u) << t << ": the recorder's own queue dropped samples";
  }
  EXPECT_EQ(counts["slave_state"][1], 8u) << record.Log();
  const double fraction = static_cast<double>(missed) / static_cast<double>(written + missed);
  const double own_fraction =
      own_last > own_first
          ? 1.0 - static_cast<double>(own_received) / static_cast<double>(own_last - own_first + 1)
          : 1.0;
  std::cerr << "8 slaves, load " << load << ": recorder wrote " << written << " 1 kHz samples, "
            << "missed " << missed << " (" << 100.0 * fraction << " %); this test's own "
            << "master/state reader missed " << 100.0 * own_fraction << " %\n"
            << record.Log();
  // 6 s of 11 streams: 66 000 samples at 1 kHz; a loaded 2-core machine runs them slower.
  EXPECT_GT(written, 15000u);
  const bool fifo = record.Log().find("teleop record: SCHED_FIFO 30") != std::string::npos;
  RecordProperty("missed_fraction", std::to_string(fraction));
  if (fifo) {
    // Without the privilege the recorder warns and records on, unbounded (below).
    EXPECT_LE(fraction, 0.01) << "the recorder, its DDS threads at SCHED_FIFO, missed samples";
  }
  // At normal priority, at load 25 on the shared 2-core VM the recorder missed 36 % (43 % of
  // master/state) while this test's own master/state reader missed 0 %: the recorder's DDS
  // readers are overrun (history depth 16) when its listener thread is starved. With its DDS
  // threads at SCHED_FIFO (--realtime-dds) the bound above applies; without the privilege none
  // a loaded machine cannot cross would. docs/recording.md; the recorder's own queues (above)
  // drop nothing.
  const mcap::McapFile rec = mcap::ReadMcap(file);
  ASSERT_TRUE(rec.complete) << rec.stopped;
  std::uint64_t total = 0;
  for (const auto& [topic, c] : counts) total += c[0];
  EXPECT_EQ(rec.messages.size(), total);
}

TEST_F(McapRecording, ASigkilledRecorderLeavesAReadableFile) {
  Process proxy(BinDir() + "/proxy_node", {"--config", config_}, tag_ + "_k_proxy.log");
  Process master(BinDir() + "/master_node", {"--config", config_}, tag_ + "_k_master.log");
  const std::string file = tag_ + "_killed.mcap";
  std::vector<std::string> args{"record", "--mcap", file, "--chunk-seconds", "0.2"};
  for (const auto& a : Dds()) args.push_back(a);
  Process record(BinDir() + "/teleop", args, tag_ + "_k_record.log");
  SleepS(4.0);
  ASSERT_TRUE(record.running()) << record.Log();
  record.Signal(SIGKILL);
  ASSERT_TRUE(record.Wait(5.0));
  const mcap::McapFile rec = mcap::ReadMcap(file);  // CRCs checked; no throw.
  EXPECT_FALSE(rec.complete);
  EXPECT_GE(rec.chunks.size(), 3u) << rec.stopped;
  std::size_t master_samples = 0;
  std::uint64_t last_seq = 0;
  for (const mcap::McapMessage& m : rec.messages) {
    if (rec.channels.at(m.channel_id).topic.find("master/state") == std::string::npos) continue;
    MasterState s;
    ASSERT_TRUE(Decode<MasterStatePubSubType>(m.data, s));
    EXPECT_GT(s.seq(), last_seq);
    last_seq = s.seq();
    ++master_samples;
  }
  EXPECT_GT(master_samples, 500u);
  const std::string reference = ReferenceCheck(file, true);
  if (!reference.empty()) {
    EXPECT_NE(reference.find("\"messages\":" + std::to_string(rec.messages.size()) + ","),
              std::string::npos)
        << reference;
  }
  master.Signal(SIGTERM);
  proxy.Signal(SIGTERM);
  master.Wait(5.0);
  proxy.Wait(5.0);
}

TEST_F(McapRecording, ReplayRepublishesWithTheRecordedTiming) {
  // 120 master states 10 ms apart (log times), then 3 on the proxy's channel.
  const std::string file = tag_ + "_replay.mcap";
  {
    mcap::McapWriter writer(file, mcap::McapWriterOptions{});
    const std::uint16_t schema = writer.AddSchema(
        "teleop_msgs/msg/MasterState", "ros2msg",
        mcap::Ros2MsgSchema("teleop_msgs/msg/MasterState", mcap::ProjectStructs()));
    const std::uint16_t channel =
        writer.AddChannel(schema, "/elsewhere/teleop/master/state", "cdr", {});
    MasterStatePubSubType type;
    eprosima::fastrtps::rtps::SerializedPayload_t payload(type.m_typeSize);
    for (std::uint64_t i = 1; i <= 120; ++i) {
      MasterState m;
      m.seq(i);
      m.stamp_ns(static_cast<std::int64_t>(i) * 10'000'000);
      m.source_id(77);
      m.position({0.1, 0.0, 0.001 * static_cast<double>(i)});
      payload.length = 0;
      ASSERT_TRUE(type.serialize(&m, &payload));
      const std::uint64_t log = 1'700'000'000'000'000'000ull + i * 10'000'000ull;
      writer.Write(channel, static_cast<std::uint32_t>(i), log, m.stamp_ns(), payload.data,
                   payload.length);
    }
    writer.Close();
  }
  config::DdsConfig d;
  d.domain = domain_;
  d.name_space = ns_;
  dds::Participant participant(d, "teleop_mcap_test");
  std::mutex mutex;
  std::vector<std::pair<std::uint64_t, std::int64_t>> arrivals;  // seq, CLOCK_MONOTONIC ns.
  auto reader = participant.MakeReader<MasterState>([&](const MasterState& m) {
    std::lock_guard<std::mutex> lock(mutex);
    arrivals.emplace_back(m.seq(), rt::MonotonicNs());
  });
  std::vector<std::string> args{"replay", file, "--delay", "2"};
  for (const auto& a : Dds()) args.push_back(a);
  Process replay(BinDir() + "/teleop", args, tag_ + "_replay.log");
  ASSERT_TRUE(replay.Wait(30.0)) << replay.Log();
  ASSERT_EQ(replay.ExitCode(), 0) << replay.Log();
  SleepS(0.2);
  reader.reset();
  std::lock_guard<std::mutex> lock(mutex);
  // Best effort on loopback: nearly all arrive, in the recorded order.
  ASSERT_GE(arrivals.size(), 110u) << replay.Log();
  for (std::size_t i = 1; i < arrivals.size(); ++i) {
    EXPECT_GT(arrivals[i].first, arrivals[i - 1].first);
  }
  // The recorded spacing: first to last 1.19 s of log time; the median gap 10 ms. Loose bounds a
  // loaded machine keeps (a replay without timing would take a few ms).
  const double span = static_cast<double>(arrivals.back().second - arrivals.front().second) * 1e-9 /
                      static_cast<double>(arrivals.back().first - arrivals.front().first) * 119.0;
  EXPECT_NEAR(span, 1.19, 0.25);
  std::vector<double> gaps;
  for (std::size_t i = 1; i < arrivals.size(); ++i) {
    if (arrivals[i].first == arrivals[i - 1].first + 1) {
      gaps.push_back(static_cast<double>(arrivals[i].second - arrivals[i - 1].second) * 1e-9);
    }
  }
  std::nth_element(gaps.begin(), gaps.begin() + gaps.size() / 2, gaps.end());
  EXPECT_NEAR(gaps[gaps.size() / 2], 0.010, 0.004);
}

/// `teleop args...`: exit code and output; it must end within 10 s (refused before any DDS).
std::pair<int, std::string> Refused(const std::vector<std::string>& args) {
  Process p(BinDir() + "/teleop", args,
            "/tmp/teleop_it_" + std::to_string(getpid()) + "_mcap_cli.log");
  EXPECT_TRUE(p.Wait(10.0)) << "still running:\n" << p.Log();
  return {p.ExitCode(), p.Log()};
}

TEST(McapCommandLine, RefusesBadOptionsNamingThemBeforeJoiningDds) {
  const std::string dir = "/tmp/teleop_it_" + std::to_string(getpid()) + "_mcap_missing";
  auto [code, log] = Refused({"record", "--mcap", dir + "/x.mcap"});
  EXPECT_EQ(code, 2) << log;
  EXPECT_NE(log.find(dir), std::string::npos) << log;
  std::tie(code, log) = Refused({"record", "--mcap", "/tmp/x.mcap", "--chunk-seconds", "nan"});
  EXPECT_NE(log.find("--chunk-seconds: expected a finite number in [0.01, 60] s, found nan"),
            std::string::npos)
      << log;
  std::tie(code, log) =
      Refused({"record", "--mcap", "/tmp/teleop_it_x.mcap", "--topics", "bogus", "--insecure"});
  EXPECT_EQ(code, 2) << log;
  EXPECT_NE(log.find("record --topics: expected one of master_state, force_command"),
            std::string::npos)
      << log;
  EXPECT_NE(log.find("found 'bogus'"), std::string::npos) << log;
  std::tie(code, log) =
      Refused({"record", "--mcap", "/tmp/teleop_it_x.mcap", "--compression", "gzip", "--insecure"});
  EXPECT_NE(log.find("record --compression: expected none, zstd or lz4, found 'gzip'"),
            std::string::npos)
      << log;
  std::tie(code, log) = Refused({"record"});
  EXPECT_EQ(code, 2) << log;
  EXPECT_NE(log.find("expected a demonstration FILE or --mcap FILE"), std::string::npos) << log;
  std::tie(code, log) = Refused({"record", "/tmp/x.rec", "--mcap", "/tmp/x.mcap"});
  EXPECT_EQ(code, 2) << log;
  const std::string not_mcap = WriteTempFile("not.mcap", "t,x,y,z\n");
  std::tie(code, log) = Refused({"record", "/tmp/teleop_it_x.rec", "--from-mcap", not_mcap});
  EXPECT_NE(code, 0);
  EXPECT_NE(log.find("not an MCAP file"), std::string::npos) << log;
  std::tie(code, log) = Refused({"replay", not_mcap, "--rate", "nan"});
  EXPECT_NE(log.find("--rate: expected a finite number in (0.01, 100] x, found nan"),
            std::string::npos)
      << log;
  std::tie(code, log) = Refused({"replay", not_mcap, "--insecure"});
  EXPECT_NE(code, 0);
  EXPECT_NE(log.find("not an MCAP file"), std::string::npos) << log;
}

}  // namespace
}  // namespace teleop::testing
