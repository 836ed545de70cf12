// `teleop record FILE`: records the master's motion from DDS (section VI.C: an expert demonstrates
// with no guidance) into a demonstration file (docs/recording.md); `teleop record FILE
// --from-mcap REC.mcap` cuts it out of an MCAP recording instead; `teleop record --mcap REC.mcap`
// records every topic into an MCAP file (mcap_commands.cpp).
#include "cli_checks.hpp"
#include "commands.hpp"
#include "dds_options.hpp"
#include "mcap_commands.hpp"

#include <teleop/dds/convert.hpp>
#include <teleop/dds/participant.hpp>
#include <teleop/mcap/mcap.hpp>
#include <teleop/recording/recording.hpp>
#include <teleop/rt/clock.hpp>
#include <teleop/rt/signals.hpp>

#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

namespace teleop::tools {
namespace {

using namespace teleop_msgs::msg;

struct RecordOptions {
  std::string path;
  double rate_hz = 100.0;
  double duration = 0.0;  // s; 0: until Ctrl-C.
  double wait = 10.0;     // s to wait for the first master sample.
  std::string source = "teleop record";
  DdsOptions dds;
  std::string from_mcap;   // Cut the demonstration out of this MCAP file instead of DDS.
  double start = 0.0;      // s after the first master sample of the MCAP file.
  McapRecordOptions mcap;  // --mcap: every topic into an MCAP file.
};

/// Decimates the master stream to `rate_hz` by its stamps: a sample is kept when its stamp has
/// reached the next slot, so the recorded rate follows the master's clock, not the arrival times.
class MasterRecorder {
 public:
  explicit MasterRecorder(double rate_hz) : period_ns_(static_cast<std::int64_t>(1e9 / rate_hz)) {}
  void OnSample(const MasterState& m) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (source_ == 0) source_ = m.source_id();
    if (m.source_id() != source_) {
      ++foreign_;
      return;
    }
    if (m.seq() <= last_seq_) return;  // Duplicate or reordered.
    last_seq_ = m.seq();
    if (first_stamp_ == 0) {
      first_stamp_ = m.stamp_ns();
      next_stamp_ = first_stamp_;
    }
    if (m.stamp_ns() < next_stamp_) return;
    // Slots on a grid from the first stamp: the mean rate is rate_hz whatever the jitter.
    while (next_stamp_ <= m.stamp_ns()) next_stamp_ += period_ns_;
    core::DemonstrationSample sample;
    sample.time = static_cast<double>(m.stamp_ns() - first_stamp_) * 1e-9;
    sample.position = dds::ToVec3(m.position());
    pending_.push_back(sample);
  }
  std::vector<core::DemonstrationSample> Take() {
    std::lock_guard<std::mutex> lock(mutex_);
    std::vector<core::DemonstrationSample> out;
    out.swap(pending_);
    return out;
  }
  std::uint32_t source() {
    std::lock_guard<std::mutex> lock(mutex_);
    return source_;
  }
  std::uint64_t foreign() {
    std::lock_guard<std::mutex> lock(mutex_);
    return foreign_;
  }

 private:
  std::mutex mutex_;
  std::int64_t period_ns_;
  std::uint32_t source_ = 0;
  std::uint64_t last_seq_ = 0, foreign_ = 0;
  std::int64_t first_stamp_ = 0, next_stamp_ = 0;
  std::vector<core::DemonstrationSample> pending_;
};

/// Refuses, before anything starts, an output whose folder is missing or not writable.
void CheckOutputFolder(const std::string& path) {
  namespace fs = std::filesystem;
  const fs::path folder = fs::absolute(fs::path(path)).parent_path();
  std::error_code ec;
  if (!fs::is_directory(folder, ec)) {
    throw config::ConfigError("record: the folder of " + path + " (" + folder.string() +
                              ") does not exist: expected an existing folder (mkdir -p it first)");
  }
  if (access(folder.c_str(), W_OK) != 0) {
    throw config::ConfigError("record: the folder " + folder.string() + " of " + path +
                              " is not writable");
  }
}

int Record(const RecordOptions& options) {
  CheckOutputFolder(options.path);
  const config::DdsConfig dds_cfg = options.dds.Resolve();
  rt::InstallStopHandlers();
  dds::Participant participant(dds_cfg, "teleop_record");
  MasterRecorder recorder(options.rate_hz);
  std::atomic<int> guided{-1};  // Fixture code seen on the proxy state (-1: none seen).
  auto master = participant.MakeReader<MasterState>(
      [&recorder](const MasterState& m) { recorder.OnSample(m); });
  auto proxy = participant.MakeReader<ProxyState>(
      [&guided](const ProxyState& p) { guided.store(p.fixture()); });

  std::cerr << "teleop record: waiting for rt/.../teleop/master/state on " << Describe(dds_cfg)
            << "\n";
  const std::int64_t start = rt::MonotonicNs();
  while (recorder.source() == 0) {
    if (rt::StopRequested() ||
        static_cast<double>(rt::MonotonicNs() - start) * 1e-9 > options.wait) {
      std::cerr << "teleop record: no master state within " << options.wait << " s on "
                << Describe(dds_cfg) << "; nothing recorded\n";
      return 1;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  char source_text[128];
  std::snprintf(source_text, sizeof source_text, "%s; master source %08x", options.source.c_str(),
                recorder.source());
  recording::RecordingMetadata metadata;
  metadata.rate_hz = options.rate_hz;
  metadata.source = source_text;
  recording::RecordingWriter writer(options.path, metadata);
  std::cerr << "teleop record: recording master " << std::hex << recorder.source() << std::dec
            << " at " << options.rate_hz << " Hz into " << writer.partial_path()
            << (options.duration > 0 ? "" : " until Ctrl-C") << "\n";
  bool warned = false;
  std::size_t count = 0;
  const std::int64_t recording_start = rt::MonotonicNs();
  for (;;) {
    for (const auto& sample : recorder.Take()) {
      writer.Append(sample);
      ++count;
    }
    const int fixture = guided.load();
    core::FixtureKind kind;
    if (!warned && fixture >= 0 && dds::FixtureFromCode(static_cast<std::uint8_t>(fixture), kind) &&
        kind != core::FixtureKind::kFreehand) {
      std::cerr << "teleop record: warning: the proxy guides with the " << core::ToString(kind)
                << " fixture; a demonstration is recorded freehand (teleop fixture freehand)\n";
      warned = true;
    }
    const double elapsed = static_cast<double>(rt::MonotonicNs() - recording_start) * 1e-9;
    if (rt::StopRequested() || (options.duration > 0 && elapsed >= options.duration)) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  for (const auto& sample : recorder.Take()) {
    writer.Append(sample);
    ++count;
  }
  master.reset();
  proxy.reset();
  writer.Finalise();
  std::cerr << "teleop record: " << count << " samples written to " << options.path;
  if (recorder.foreign() > 0) {
    std::cerr << " (" << recorder.foreign() << " samples of another master ignored)";
  }
  std::cerr << "\n";
  return 0;
}

/// `teleop record FILE --from-mcap REC.mcap`: the master's motion of a recording, decimated and
/// written exactly as a live `teleop record` would (the same MasterRecorder, the samples' own
/// stamps), from `start` s after its first master sample, for `duration` s (0: to the end).
int CutDemonstration(const RecordOptions& options) {
  CheckOutputFolder(options.path);
  const mcap::McapFile file = mcap::ReadMcap(options.from_mcap);
  if (!file.complete) {
    std::cerr << "teleop record: " << options.from_mcap << " was not finished (" << file.stopped
              << "): using its complete chunks\n";
  }
  std::vector<std::uint16_t> channels;
  for (const auto& [id, channel] : file.channels) {
    dds::TopicId topic;
    if (TopicOfChannel(channel.topic, topic) && topic == dds::TopicId::kMasterState) {
      channels.push_back(id);
    }
  }
  MasterRecorder recorder(options.rate_hz);
  dds::GuardedType<MasterStatePubSubType> type;
  MasterState m;
  std::int64_t first = 0;
  std::size_t undecodable = 0;
  for (const mcap::McapMessage& message : file.messages) {
    if (std::find(channels.begin(), channels.end(), message.channel_id) == channels.end()) continue;
    eprosima::fastrtps::rtps::SerializedPayload_t payload(
        static_cast<std::uint32_t>(message.data.size()));
    std::copy(message.data.begin(), message.data.end(), payload.data);
    payload.length = static_cast<std::uint32_t>(message.data.size());
    if (!type.deserialize(&payload, &m)) {
      ++undecodable;
      continue;
    }
    if (first == 0) first = m.stamp_ns();
    const double t = static_cast<double>(m.stamp_ns() - first) * 1e-9;
    if (t < options.start) continue;
    if (options.duration > 0 && t > options.start + options.duration) continue;
    recorder.OnSample(m);
  }
  const std::vector<core::DemonstrationSample> samples = recorder.Take();
  if (samples.size() < 2) {
    std::cerr << "teleop record: " << options.from_mcap << " holds " << samples.size()
              << " master sample(s) in the chosen window (channel .../teleop/master/state): "
                 "expected at least 2; nothing written\n";
    return 1;
  }
  char source_text[256];
  std::snprintf(source_text, sizeof source_text, "%s; cut from %s at %.3f s; master source %08x",
                options.source.c_str(), options.from_mcap.c_str(), options.start,
                recorder.source());
  recording::RecordingMetadata metadata;
  metadata.rate_hz = options.rate_hz;
  metadata.source = source_text;
  recording::RecordingWriter writer(options.path, metadata);
  for (const auto& sample : samples) writer.Append(sample);
  writer.Finalise();
  std::cerr << "teleop record: " << samples.size() << " samples cut from " << options.from_mcap
            << " into " << options.path;
  if (recorder.foreign() > 0)
    std::cerr << " (" << recorder.foreign() << " of another master ignored)";
  if (undecodable > 0) std::cerr << " (" << undecodable << " undecodable skipped)";
  std::cerr << "\n";
  return 0;
}

}  // namespace

void RegisterRecordCommand(CLI::App& app, int& exit_code) {
  auto options = std::make_shared<RecordOptions>();
  CLI::App* cmd = app.add_subcommand(
      "record",
      "Record the master's motion from DDS into a demonstration file (section VI.C), cut one out "
      "of an MCAP recording (--from-mcap), or record every topic into an MCAP file (--mcap)");
  cmd->add_option("file", options->path,
                  "Demonstration file (written as FILE.partial, renamed when done)");
  cmd->add_option("--rate", options->rate_hz, "Sampling rate, Hz (the paper: ~100)")
      ->check(Finite(1.0, 1000.0, "Hz"));
  cmd->add_option("--duration", options->duration, "Stop after this many seconds (default: Ctrl-C)")
      ->check(Duration());
  cmd->add_option("--wait", options->wait, "Give up if no master state arrives within, s")
      ->check(Duration(true));
  cmd->add_option("--source", options->source, "Who demonstrates (stored in the file)");
  auto* mcap_option = cmd->add_option(
      "--mcap", options->mcap.path,
      "Record the topics as they arrive into this MCAP file instead (docs/recording.md)");
  cmd->add_option("--topics", options->mcap.topics,
                  "With --mcap: only these topics (master_state, force_command, proxy_state, "
                  "slave_state, fixture_command, trajectory, slave_command; default: all)")
      ->needs(mcap_option);
  cmd->add_option("--compression", options->mcap.compression,
                  "With --mcap: chunk compression none | zstd | lz4")
      ->needs(mcap_option);
  cmd->add_option("--chunk-seconds", options->mcap.chunk_s,
                  "With --mcap: write a chunk at least this often, s (what a kill may lose)")
      ->check(Finite(0.01, 60.0, "s"))
      ->needs(mcap_option);
  cmd->add_option("--seen-log", options->mcap.seen_log,
                  "With --mcap: also write a CSV of every sample recorded (for tests)")
      ->needs(mcap_option);
  cmd->add_option("--realtime-dds", options->mcap.dds_priority,
                  "With --mcap: SCHED_FIFO priority of the DDS threads that take the samples "
                  "(the file writer stays normal); refused without the privilege, said so, and "
                  "the recording goes on (docs/recording.md)")
      ->check(CLI::Range(1, 99))
      ->needs(mcap_option);
  auto* from_option =
      cmd->add_option(
             "--from-mcap", options->from_mcap,
             "Cut the demonstration out of this MCAP recording's master/state instead of DDS")
          ->check(CLI::ExistingFile)
          ->excludes(mcap_option);
  cmd->add_option("--start", options->start,
                  "With --from-mcap: from this many s after the first master sample")
      ->check(Duration())
      ->needs(from_option);
  options->dds.Add(cmd, true);
  cmd->callback([options, &exit_code] {
    if (!options->mcap.path.empty()) {
      if (!options->path.empty()) {
        throw config::ConfigError("record --mcap " + options->mcap.path +
                                  ": expected no demonstration FILE as well, found '" +
                                  options->path + "'");
      }
      CheckOutputFolder(options->mcap.path);
      options->mcap.duration = options->duration;
      exit_code = RecordMcap(options->mcap, options->dds);
      return;
    }
    if (options->path.empty()) {
      throw config::ConfigError(
          "record: expected a demonstration FILE or --mcap FILE, found "
          "neither");
    }
    exit_code = options->from_mcap.empty() ? Record(*options) : CutDemonstration(*options);
  });
}

}  // namespace teleop::tools
