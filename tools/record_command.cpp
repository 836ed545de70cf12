// `teleop record FILE`: records the master's motion from DDS (section VI.C: an expert demonstrates
// with no guidance) into a demonstration file (docs/recording.md).
#include "cli_checks.hpp"
#include "commands.hpp"
#include "dds_options.hpp"

#include <teleop/dds/convert.hpp>
#include <teleop/dds/participant.hpp>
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

}  // namespace

void RegisterRecordCommand(CLI::App& app, int& exit_code) {
  auto options = std::make_shared<RecordOptions>();
  CLI::App* cmd = app.add_subcommand(
      "record", "Record the master's motion from DDS into a demonstration file (section VI.C)");
  cmd->add_option("file", options->path, "Output file (written as FILE.partial, renamed when done)")
      ->required();
  cmd->add_option("--rate", options->rate_hz, "Sampling rate, Hz (the paper: ~100)")
      ->check(Finite(1.0, 1000.0, "Hz"));
  cmd->add_option("--duration", options->duration, "Stop after this many seconds (default: Ctrl-C)")
      ->check(Duration());
  cmd->add_option("--wait", options->wait, "Give up if no master state arrives within, s")
      ->check(Duration(true));
  cmd->add_option("--source", options->source, "Who demonstrates (stored in the file)");
  options->dds.Add(cmd, true);
  cmd->callback([options, &exit_code] { exit_code = Record(*options); });
}

}  // namespace teleop::tools
