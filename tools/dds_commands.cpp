// `teleop launch|fixture|trajectory|echo|status`: run and steer the distributed system over DDS.
#include "cli_checks.hpp"
#include "commands.hpp"
#include "dds_options.hpp"

#include <teleop/config/config.hpp>
#include <teleop/dds/convert.hpp>
#include <teleop/dds/participant.hpp>
#include <teleop/rt/clock.hpp>
#include <teleop/rt/process.hpp>
#include <teleop/rt/signals.hpp>

#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <mutex>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace teleop::tools {

namespace {

namespace fs = std::filesystem;
using namespace teleop_msgs::msg;

std::string Vec(const std::array<double, 3>& a);

// ---------------------------------------------------------------------------------------------
// Monitor: subscribes to every stream, counts rates, latency, speed error. Not real-time.
struct TopicStats {
  std::uint64_t count = 0, window = 0;
  std::uint32_t sources = 0;  // Last source id seen.
};

/// Per slave id (the launch starts one slave_node per `slaves` entry).
struct SlaveStats {
  std::uint64_t count = 0, window = 0;
  SlaveState last;
  double max_contact = 0.0;  // Largest |contact force|, N.
  std::uint64_t limited = 0;  // Samples with a limit flag.
};

/// Samples kept for --record-csv (teleop launch): one row per sample received.
struct CsvRow {
  std::int64_t stamp_ns;
  char node;  // 'm' master, 'p' proxy, 's' slave.
  std::uint32_t id;
  std::array<double, 3> p, f, g;
  int status;
  unsigned flags;
};

class Monitor {
 public:
  explicit Monitor(dds::Participant& p, bool record = false) : record_(record) {
    master_ = p.MakeReader<MasterState>([this](const MasterState& m) {
      std::lock_guard<std::mutex> lock(mutex_);
      Count(master_stats_, m.source_id());
      last_master_ = m;
      have_master_ = true;
      if (m.round_trip_ns() > 0 && m.status() == static_cast<std::uint8_t>(dds::MasterStatus::kCommanded)) {
        const double rt = static_cast<double>(m.round_trip_ns()) * 1e-6;
        latency_sum_ms_ += rt;
        ++latency_n_;
        latency_max_ms_ = std::max(latency_max_ms_, rt);
        window_latency_sum_ += rt;
        ++window_latency_n_;
      }
      max_applied_ = std::max(max_applied_, dds::ToVec3(m.applied_force()).norm());
      if (record_) {
        rows_.push_back({m.stamp_ns(), 'm', 0, m.position(), m.applied_force(), m.velocity(),
                         m.status(), m.buttons()});
      }
    });
    command_ = p.MakeReader<ForceCommand>([this](const ForceCommand& c) {
      std::lock_guard<std::mutex> lock(mutex_);
      Count(command_stats_, c.source_id());
    });
    proxy_ = p.MakeReader<ProxyState>([this](const ProxyState& s) {
      std::lock_guard<std::mutex> lock(mutex_);
      Count(proxy_stats_, s.source_id());
      last_proxy_ = s;
      have_proxy_ = true;
      if (s.status() == static_cast<std::uint8_t>(dds::ProxyStatus::kTracking)) {
        const double error = dds::ToVec3(s.velocity()).norm() - s.v_d();
        speed_error_sum_ += std::abs(error);
        ++speed_error_n_;
        window_speed_error_ = error;
      }
      if (record_) {
        rows_.push_back({s.stamp_ns(), 'p', 0, s.position(), s.force_on_master(), s.slave_force(),
                         s.status(), s.master_buttons()});
      }
    });
    slave_ = p.MakeReader<SlaveState>([this](const SlaveState& s) {
      std::lock_guard<std::mutex> lock(mutex_);
      Count(slave_stats_, s.source_id());
      SlaveStats& stats = slaves_[s.slave_id()];
      ++stats.count;
      ++stats.window;
      stats.last = s;
      stats.max_contact = std::max(stats.max_contact, dds::ToVec3(s.contact_force()).norm());
      const unsigned limits = dds::SlaveFlags::kPositionLimited | dds::SlaveFlags::kSpeedLimited |
                              dds::SlaveFlags::kForceLimited;
      if ((s.flags() & limits) != 0) ++stats.limited;
      if (record_) {
        rows_.push_back({s.stamp_ns(), 's', s.slave_id(), s.position(), s.contact_force(),
                         s.target(), s.status(), s.flags()});
      }
    });
  }
  ~Monitor() {
    slave_.reset();
    proxy_.reset();
    command_.reset();
    master_.reset();
  }

  /// One status line; resets the window counters. `window_s`: time since the previous call.
  std::string StatusLine(double window_s) {
    std::lock_guard<std::mutex> lock(mutex_);
    char line[512];
    const double rate_m = master_stats_.window / window_s, rate_c = command_stats_.window / window_s;
    const double rate_p = proxy_stats_.window / window_s, rate_s = slave_stats_.window / window_s;
    const double rt = window_latency_n_ > 0 ? window_latency_sum_ / window_latency_n_ : NAN;
    core::FixtureKind kind = core::FixtureKind::kPassive;
    const bool known = have_proxy_ && dds::FixtureFromCode(last_proxy_.fixture(), kind);
    std::snprintf(line, sizeof line,
                  "master %4.0f Hz  cmd %4.0f Hz  proxy %4.0f Hz  slave %4.0f Hz | rtt %5.2f ms | "
                  "%s%s | %s | speed err %+6.3f m/s | |f| %.3f N",
                  rate_m, rate_c, rate_p, rate_s, rt,
                  known ? std::string(core::ToString(kind)).c_str() : "-",
                  known ? (last_proxy_.speed_guidance() ? "+speed" : "") : "",
                  have_master_ ? dds::ToString(static_cast<dds::MasterStatus>(last_master_.status())) : "no master",
                  window_speed_error_,
                  have_master_ ? dds::ToVec3(last_master_.applied_force()).norm() : 0.0);
    std::string text = line;
    if (!slaves_.empty()) {
      text += " | slaves";
      for (auto& [id, stats] : slaves_) {
        std::snprintf(line, sizeof line, " %u:%s %.0f Hz |fc| %.2f N", id,
                      dds::ToString(static_cast<dds::SlaveStatus>(stats.last.status())),
                      stats.window / window_s, dds::ToVec3(stats.last.contact_force()).norm());
        text += line;
        stats.window = 0;
      }
    }
    if (have_proxy_ && last_proxy_.slaves_lost() > 0) {
      text += " | " + std::to_string(last_proxy_.slaves_lost()) + " slave(s) LOST";
    }
    master_stats_.window = command_stats_.window = proxy_stats_.window = slave_stats_.window = 0;
    window_latency_sum_ = 0.0;
    window_latency_n_ = 0;
    return text;
  }

  std::string Report(double elapsed_s) {
    std::lock_guard<std::mutex> lock(mutex_);
    std::ostringstream out;
    auto rate = [&](const TopicStats& s) { return elapsed_s > 0 ? s.count / elapsed_s : 0.0; };
    out << "report over " << elapsed_s << " s:\n";
    out << "  samples (mean rate): master/state " << master_stats_.count << " (" << rate(master_stats_)
        << " Hz), master/force_command " << command_stats_.count << " (" << rate(command_stats_)
        << " Hz), proxy/state " << proxy_stats_.count << " (" << rate(proxy_stats_)
        << " Hz), slave/state " << slave_stats_.count << " (" << rate(slave_stats_) << " Hz)\n";
    out << "  round trip master->proxy->master: mean "
        << (latency_n_ ? latency_sum_ms_ / latency_n_ : NAN) << " ms, max " << latency_max_ms_ << " ms\n";
    out << "  mean |speed error| " << (speed_error_n_ ? speed_error_sum_ / speed_error_n_ : NAN)
        << " m/s, max |applied force| " << max_applied_ << " N\n";
    if (have_master_) {
      out << "  master: accepted " << last_master_.commands_accepted() << ", rejected non-finite "
          << last_master_.rejected_non_finite() << " out-of-order " << last_master_.rejected_out_of_order()
          << " stale " << last_master_.rejected_stale() << " foreign " << last_master_.rejected_foreign()
          << ", watchdog trips " << last_master_.watchdog_trips() << "\n";
    }
    if (have_proxy_) {
      out << "  proxy: master resets " << last_proxy_.master_resets() << ", fixture revision "
          << last_proxy_.fixture_revision() << ", trajectory revision " << last_proxy_.trajectory_revision()
          << ", slaves active " << static_cast<int>(last_proxy_.slaves_active()) << " lost "
          << static_cast<int>(last_proxy_.slaves_lost()) << " (losses " << last_proxy_.slave_losses()
          << ", rejected samples " << last_proxy_.slaves_rejected() << "), force of the slaves on the proxy "
          << Vec(last_proxy_.slave_force()) << " N\n";
    }
    for (const auto& [id, stats] : slaves_) {
      const SlaveState& l = stats.last;
      out << "  slave " << id << ": " << stats.count << " samples (" << rate(SlaveAsTopic(stats))
          << " Hz), status " << dds::ToString(static_cast<dds::SlaveStatus>(l.status())) << ", scale "
          << Vec(l.scale()) << ", position " << Vec(l.position()) << " m, contact " << Vec(l.contact_force())
          << " N (max |f| " << stats.max_contact << " N), force on proxy " << Vec(l.force_on_proxy())
          << " N, samples at a limit " << stats.limited << "\n";
    }
    return out.str();
  }

  std::uint64_t MasterCount() {
    std::lock_guard<std::mutex> lock(mutex_);
    return master_stats_.count;
  }
  /// True once every slave in `ids` published a state saying it hears the proxy.
  bool SlavesHearProxy(const std::vector<config::SlaveConfig>& ids) {
    std::lock_guard<std::mutex> lock(mutex_);
    for (const config::SlaveConfig& slave : ids) {
      auto it = slaves_.find(static_cast<std::uint32_t>(slave.id));
      if (it == slaves_.end() || it->second.last.proxy_seq() == 0) return false;
    }
    return true;
  }
  /// Slave ids heard so far.
  std::vector<std::uint32_t> SlaveIds() {
    std::lock_guard<std::mutex> lock(mutex_);
    std::vector<std::uint32_t> ids;
    for (const auto& entry : slaves_) ids.push_back(entry.first);
    return ids;
  }

  /// Writes the recorded samples (--record-csv), times relative to `start_ns`. Columns:
  /// t_s, node (master | proxy | slave), id (slave id, 0 otherwise), then three vectors whose
  /// meaning depends on the node (docs/slave.md): master: position, applied force, velocity;
  /// proxy: x_p, force on the master f_cm, slaves' force on the proxy; slave: position, contact
  /// force, target. Then status and flags (master: buttons; proxy: forwarded buttons).
  std::size_t WriteCsv(const std::string& path, std::int64_t start_ns) {
    std::lock_guard<std::mutex> lock(mutex_);
    std::vector<CsvRow> rows = rows_;
    std::stable_sort(rows.begin(), rows.end(),
                     [](const CsvRow& a, const CsvRow& b) { return a.stamp_ns < b.stamp_ns; });
    std::ofstream file(path);
    if (!file) throw std::runtime_error("--record-csv: cannot write " + path);
    file << "t_s,node,id,px,py,pz,fx,fy,fz,gx,gy,gz,status,flags\n";
    char line[512];
    for (const CsvRow& r : rows) {
      const char* node = r.node == 'm' ? "master" : r.node == 'p' ? "proxy" : "slave";
      std::snprintf(line, sizeof line,
                    "%.6f,%s,%u,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%d,%u\n",
                    static_cast<double>(r.stamp_ns - start_ns) * 1e-9, node, r.id, r.p[0], r.p[1],
                    r.p[2], r.f[0], r.f[1], r.f[2], r.g[0], r.g[1], r.g[2], r.status, r.flags);
      file << line;
    }
    if (!file) throw std::runtime_error("--record-csv: writing " + path + " failed");
    return rows.size();
  }

 private:
  static TopicStats SlaveAsTopic(const SlaveStats& s) {
    TopicStats t;
    t.count = s.count;
    return t;
  }
  static void Count(TopicStats& s, std::uint32_t source) {
    ++s.count;
    ++s.window;
    s.sources = source;
  }
  std::mutex mutex_;
  TopicStats master_stats_, command_stats_, proxy_stats_, slave_stats_;
  MasterState last_master_;
  ProxyState last_proxy_;
  bool have_master_ = false, have_proxy_ = false;
  double latency_sum_ms_ = 0.0, latency_max_ms_ = 0.0, window_latency_sum_ = 0.0;
  std::uint64_t latency_n_ = 0, window_latency_n_ = 0;
  double speed_error_sum_ = 0.0, window_speed_error_ = NAN, max_applied_ = 0.0;
  std::uint64_t speed_error_n_ = 0;
  bool record_ = false;
  std::vector<CsvRow> rows_;
  std::map<std::uint32_t, SlaveStats> slaves_;
  std::unique_ptr<dds::Reader<MasterState>> master_;
  std::unique_ptr<dds::Reader<ForceCommand>> command_;
  std::unique_ptr<dds::Reader<ProxyState>> proxy_;
  std::unique_ptr<dds::Reader<SlaveState>> slave_;
};

/// Keeps the newest fixture command and trajectory alive (transient-local) for late-joining or
/// restarted proxies, after the `teleop fixture|trajectory` process that issued them has exited.
///
/// The listeners never write: Fast DDS delivers a write in-process, synchronously, to the readers
/// of the same participant, this relay's own reader included, so a write from inside a listener
/// re-enters that reader while its listener holds it (it deadlocked: docs/dds.md, "The launcher's
/// relay"). A listener only keeps the newest revision in a one-slot mailbox per topic and wakes
/// the relay's own thread, which writes with no lock held.
class Relay {
 public:
  explicit Relay(dds::Participant& p) {
    fixture_writer_ = p.MakeWriter<FixtureCommand>();
    trajectory_writer_ = p.MakeWriter<Trajectory>();
    thread_ = std::thread([this] { Run(); });
    fixture_reader_ = p.MakeReader<FixtureCommand>([this](const FixtureCommand& m) {
      Offer(fixture_, m);
    });
    trajectory_reader_ = p.MakeReader<Trajectory>([this](const Trajectory& m) {
      Offer(trajectory_, m);
    });
  }
  ~Relay() {
    trajectory_reader_.reset();
    fixture_reader_.reset();
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
    }
    wake_.notify_one();
    thread_.join();
    trajectory_writer_.reset();
    fixture_writer_.reset();
  }
  Relay(const Relay&) = delete;
  Relay& operator=(const Relay&) = delete;

 private:
  /// The newest revision seen of one topic and, until the thread writes it, the sample.
  template <typename Msg>
  struct Mailbox {
    std::uint64_t revision = 0;
    std::optional<Msg> pending;
  };

  /// Listener side: copies a newer revision into the mailbox (the relay's own re-publication
  /// comes back here with the same revision and is dropped).
  template <typename Msg>
  void Offer(Mailbox<Msg>& box, const Msg& m) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (m.revision() <= box.revision) return;
      box.revision = m.revision();
      box.pending = m;
    }
    wake_.notify_one();
  }

  void Run() {
    std::unique_lock<std::mutex> lock(mutex_);
    for (;;) {
      wake_.wait(lock, [this] { return stop_ || fixture_.pending || trajectory_.pending; });
      if (stop_) return;
      std::optional<FixtureCommand> fixture;
      std::optional<Trajectory> trajectory;
      fixture.swap(fixture_.pending);
      trajectory.swap(trajectory_.pending);
      lock.unlock();
      if (fixture) fixture_writer_->Write(*fixture);
      if (trajectory) trajectory_writer_->Write(*trajectory);
      lock.lock();
    }
  }

  std::mutex mutex_;
  std::condition_variable wake_;
  bool stop_ = false;
  Mailbox<FixtureCommand> fixture_;
  Mailbox<Trajectory> trajectory_;
  std::unique_ptr<dds::Writer<FixtureCommand>> fixture_writer_;
  std::unique_ptr<dds::Writer<Trajectory>> trajectory_writer_;
  std::thread thread_;
  std::unique_ptr<dds::Reader<FixtureCommand>> fixture_reader_;
  std::unique_ptr<dds::Reader<Trajectory>> trajectory_reader_;
};

// ---------------------------------------------------------------------------------------------
/// A node started by `teleop launch` (its output is the launcher's).
struct Node {
  std::string name;  // "slave_node 1", "proxy_node", "master_node".
  std::unique_ptr<rt::ChildProcess> process;
};

int Launch(const std::string& config_arg, const DdsOptions& options, double duration,
           const std::string& record_csv) {
  fs::path config_path = config_arg;
  if (config_arg.empty()) {
    config_path = "config/demo.yaml";
    if (!fs::exists(config_path)) config_path = std::string(TELEOP_CONFIG_DIR) + "/demo.yaml";
  }
  if (!fs::exists(config_path)) {
    throw config::ConfigError("configuration file " + config_path.string() + " not found");
  }
  config_path = fs::absolute(config_path);
  const config::TeleopConfig cfg = config::LoadConfigFile(config_path.string());
  const config::DdsConfig dds_cfg = options.Resolve(cfg);

  std::vector<std::string> args = {"--config", config_path.string(), "--domain",
                                   std::to_string(dds_cfg.domain), "--namespace", dds_cfg.name_space};
  args.push_back(dds_cfg.udp_only ? "--udp-only" : "--shared-memory");
  const fs::path bin = rt::ExecutableDir();
  if (cfg.slaves.empty()) {
    throw config::ConfigError(config_path.string() + ": slaves: expected at least one entry, found none");
  }
  for (const char* node : {"master_node", "proxy_node", "slave_node"}) {
    if (!fs::exists(bin / node)) {
      throw std::runtime_error((bin / node).string() + " not found: build all targets first");
    }
  }

  rt::InstallStopHandlers();
  dds::Participant participant(dds_cfg, "teleop_launch");
  auto monitor = std::make_unique<Monitor>(participant, !record_csv.empty());
  auto relay = std::make_unique<Relay>(participant);

  std::cerr << "teleop launch: " << config_path.string() << " (" << Describe(dds_cfg)
            << (dds_cfg.udp_only ? ", UDP only" : ", shared memory + UDP") << ")\n";
  std::vector<Node> children;
  // One slave_node per `slaves` entry, then the proxy, then the master.
  for (const config::SlaveConfig& slave : cfg.slaves) {
    std::vector<std::string> slave_args = args;
    slave_args.push_back("--slave-id");
    slave_args.push_back(std::to_string(slave.id));
    children.push_back({"slave_node " + std::to_string(slave.id),
                        std::make_unique<rt::ChildProcess>((bin / "slave_node").string(), slave_args)});
  }
  std::cerr << "teleop launch: " << cfg.slaves.size() << " slave(s):";
  for (const config::SlaveConfig& slave : cfg.slaves) {
    std::cerr << " id " << slave.id << " scale " << core::FormatVector(slave.channel.scaling.scale)
              << " force scale " << slave.channel.coupling.force_scale
              << (slave.wall.enabled ? " (wall)" : "") << ";";
  }
  std::cerr << "\n";
  auto spawn = [&](const char* node) {
    children.push_back({node, std::make_unique<rt::ChildProcess>((bin / node).string(), args)});
  };
  spawn("proxy_node");
  // The master starts once every slave hears the proxy (at most 5 s), so each slave takes its
  // anchor where the proxy starts: the simulated master holds still until its loop closes.
  const std::int64_t wait_until = rt::MonotonicNs() + 5'000'000'000LL;
  while (!monitor->SlavesHearProxy(cfg.slaves) && rt::MonotonicNs() < wait_until && !rt::StopRequested()) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  if (!monitor->SlavesHearProxy(cfg.slaves)) {
    std::cerr << "teleop launch: not every slave hears the proxy after 5 s; starting the master anyway\n";
  }
  spawn("master_node");

  const bool tty = isatty(STDERR_FILENO) != 0;
  const std::int64_t start = rt::MonotonicNs();
  std::int64_t last_status = start;
  int exit_code = 0;
  bool stopping = false;
  std::string failure;
  while (!stopping) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    for (Node& child : children) {
      if (failure.empty() && !child.process->Running()) {
        failure = child.name + " died unexpectedly (" + child.process->DescribeExit() + ")";
        exit_code = 1;
        stopping = true;
      }
    }
    const std::int64_t now = rt::MonotonicNs();
    if (rt::StopRequested()) stopping = true;
    if (duration > 0 && static_cast<double>(now - start) * 1e-9 >= duration) stopping = true;
    const double since = static_cast<double>(now - last_status) * 1e-9;
    if (since >= (tty ? 0.5 : 1.0)) {
      last_status = now;
      const std::string line = monitor->StatusLine(since);
      if (tty) {
        std::cerr << "\r\033[K" << line << std::flush;
      } else {
        std::cerr << "[" << static_cast<int>(static_cast<double>(now - start) * 1e-9) << " s] " << line << "\n";
      }
    }
  }
  if (tty) std::cerr << "\n";
  if (!failure.empty()) std::cerr << "teleop launch: " << failure << "\n";

  // Stop the children: SIGTERM, then SIGKILL after 3 s.
  std::vector<bool> was_running;
  for (Node& child : children) {
    was_running.push_back(child.process->Running());
    child.process->Signal(SIGTERM);
  }
  const std::int64_t term_sent = rt::MonotonicNs();
  for (std::size_t i = 0; i < children.size(); ++i) {
    Node& child = children[i];
    const double left_s = 3.0 - static_cast<double>(rt::MonotonicNs() - term_sent) * 1e-9;
    if (!child.process->Wait(std::max(left_s, 0.0))) {
      std::cerr << "teleop launch: " << child.name << " ignored SIGTERM for 3 s: SIGKILL\n";
      child.process->Stop(SIGKILL, 1.0);
      exit_code = 1;
    } else if (was_running[i] && child.process->ExitCode() != 0) {
      std::cerr << "teleop launch: " << child.name << " ended badly ("
                << child.process->DescribeExit() << ")\n";
      exit_code = 1;
    }
  }
  const double elapsed = static_cast<double>(rt::MonotonicNs() - start) * 1e-9;
  std::cerr << monitor->Report(elapsed);
  std::cerr << "  children:";
  for (const Node& child : children) {
    std::cerr << " " << child.name << " " << child.process->DescribeExit() << ";";
  }
  std::cerr << "\n";
  if (monitor->MasterCount() == 0) {
    std::cerr << "teleop launch: no master state was received: DDS discovery failed?\n";
    exit_code = 1;
  }
  const std::vector<std::uint32_t> heard = monitor->SlaveIds();
  for (const config::SlaveConfig& slave : cfg.slaves) {
    if (std::find(heard.begin(), heard.end(), static_cast<std::uint32_t>(slave.id)) == heard.end()) {
      std::cerr << "teleop launch: no state of slave " << slave.id << " was received\n";
      exit_code = 1;
    }
  }
  if (!record_csv.empty()) {
    const fs::path csv = record_csv;
    if (csv.has_parent_path()) fs::create_directories(csv.parent_path());
    const std::size_t rows = monitor->WriteCsv(record_csv, start);
    std::cerr << "teleop launch: " << rows << " samples written to " << record_csv << "\n";
  }
  relay.reset();
  monitor.reset();
  return exit_code;
}

// ---------------------------------------------------------------------------------------------
template <typename Msg>
int PublishOnce(const config::DdsConfig& dds_cfg, const Msg& msg, const char* what, double wait_s) {
  dds::Participant participant(dds_cfg, "teleop_cli");
  auto writer = participant.MakeWriter<Msg>();
  const std::int64_t until = rt::MonotonicNs() + static_cast<std::int64_t>(wait_s * 1e9);
  while (writer->MatchedReaders() == 0 && rt::MonotonicNs() < until) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  // Give the other subscribers (the proxy and the launcher's relay) time to match too.
  if (writer->MatchedReaders() > 0) std::this_thread::sleep_for(std::chrono::milliseconds(300));
  const int readers = writer->MatchedReaders();
  if (readers == 0) {
    std::cerr << "teleop: no subscriber of " << what << " on " << Describe(dds_cfg)
              << " within " << wait_s << " s: is the system running (teleop launch)?\n";
    return 1;
  }
  writer->Write(msg);
  const bool acked = writer->WaitForAcknowledgments(3.0);
  std::cerr << "teleop: " << what << " published to " << readers << " subscriber(s) on "
            << Describe(dds_cfg) << (acked ? ", acknowledged" : ", NOT acknowledged within 3 s") << "\n";
  writer.reset();
  return acked ? 0 : 1;
}

std::string Vec(const std::array<double, 3>& a) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "[%.5f, %.5f, %.5f]", a[0], a[1], a[2]);
  return buf;
}

std::string Format(const MasterState& m) {
  std::ostringstream o;
  o << "seq " << m.seq() << " stamp " << m.stamp_ns() << " pos " << Vec(m.position()) << " vel "
    << Vec(m.velocity()) << " force " << Vec(m.applied_force()) << " status "
    << dds::ToString(static_cast<dds::MasterStatus>(m.status())) << " rtt_ms " << m.round_trip_ns() * 1e-6
    << " accepted " << m.commands_accepted() << " rejected nf/ooo/stale/foreign " << m.rejected_non_finite()
    << "/" << m.rejected_out_of_order() << "/" << m.rejected_stale() << "/" << m.rejected_foreign();
  return o.str();
}
std::string Format(const ForceCommand& c) {
  std::ostringstream o;
  o << "seq " << c.seq() << " stamp " << c.stamp_ns() << " master_seq " << c.master_seq() << " force "
    << Vec(c.force());
  return o.str();
}
std::string Format(const ProxyState& s) {
  std::ostringstream o;
  core::FixtureKind kind = core::FixtureKind::kPassive;
  const bool known = dds::FixtureFromCode(s.fixture(), kind);
  o << "seq " << s.seq() << " pos " << Vec(s.position()) << " vel " << Vec(s.velocity()) << " s " << s.s()
    << " delta_d " << Vec(s.delta_d()) << " v_d " << s.v_d() << " k_s " << s.k_s() << " fixture "
    << (known ? std::string(core::ToString(kind)) : "?") << (s.speed_guidance() ? "+speed" : "")
    << " status " << dds::ToString(static_cast<dds::ProxyStatus>(s.status())) << " traj_rev "
    << s.trajectory_revision() << " resets " << s.master_resets() << " buttons " << s.master_buttons()
    << " slave_force " << Vec(s.slave_force()) << " slaves active/lost "
    << static_cast<int>(s.slaves_active()) << "/" << static_cast<int>(s.slaves_lost());
  return o.str();
}
std::string Format(const SlaveState& s) {
  std::ostringstream o;
  o << "slave " << s.slave_id() << " seq " << s.seq() << " pos " << Vec(s.position()) << " vel "
    << Vec(s.velocity()) << " contact " << Vec(s.contact_force()) << " target " << Vec(s.target())
    << " force_on_proxy " << Vec(s.force_on_proxy()) << " scale " << Vec(s.scale()) << " status "
    << dds::ToString(static_cast<dds::SlaveStatus>(s.status())) << " flags " << static_cast<int>(s.flags());
  return o.str();
}
std::string Format(const SlaveCommand& c) {
  std::ostringstream o;
  o << "revision " << c.revision() << " slave " << c.slave_id() << " scale " << Vec(c.scale());
  return o.str();
}
std::string Format(const FixtureCommand& f) {
  std::ostringstream o;
  core::FixtureKind kind = core::FixtureKind::kPassive;
  const bool known = dds::FixtureFromCode(f.fixture(), kind);
  o << "revision " << f.revision() << " fixture " << (known ? std::string(core::ToString(kind)) : "?")
    << " speed_guidance " << (f.speed_guidance() ? "on" : "off") << " set_gains " << f.set_gains();
  return o.str();
}
std::string Format(const Trajectory& t) {
  std::ostringstream o;
  o << "revision " << t.revision() << " curve " << t.curve_type() << " (" << t.points().size() / 3
    << " points) speed " << t.speed_type() << " radius " << t.radius() << " mean " << t.mean()
    << " amplitude " << t.amplitude();
  return o.str();
}

template <typename Msg>
int Echo(const config::DdsConfig& dds_cfg, int count, double timeout_s) {
  rt::InstallStopHandlers();
  dds::Participant participant(dds_cfg, "teleop_echo");
  std::mutex mutex;
  std::vector<std::string> lines;
  auto reader = participant.MakeReader<Msg>([&](const Msg& m) {
    std::lock_guard<std::mutex> lock(mutex);
    lines.push_back(Format(m));
  });
  int printed = 0;
  const std::int64_t start = rt::MonotonicNs();
  while (!rt::StopRequested() && (count <= 0 || printed < count)) {
    std::vector<std::string> batch;
    {
      std::lock_guard<std::mutex> lock(mutex);
      batch.swap(lines);
    }
    for (const std::string& line : batch) {
      if (count > 0 && printed >= count) break;
      std::cout << line << "\n";
      ++printed;
    }
    std::cout << std::flush;
    if (timeout_s > 0 && static_cast<double>(rt::MonotonicNs() - start) * 1e-9 > timeout_s) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  reader.reset();
  if (count > 0 && printed < count) {
    std::cerr << "teleop echo: received " << printed << " of " << count << " samples within "
              << timeout_s << " s on " << Describe(dds_cfg) << "\n";
    return 1;
  }
  return 0;
}

int Status(const config::DdsConfig& dds_cfg, double listen_s) {
  dds::Participant participant(dds_cfg, "teleop_status");
  Monitor monitor(participant);
  std::this_thread::sleep_for(std::chrono::milliseconds(static_cast<int>(listen_s * 1000)));
  std::string line = monitor.StatusLine(listen_s);
  std::cout << Describe(dds_cfg) << ":\n" << line << "\n";
  // Nodes present = their stream arrives.
  const bool any = monitor.MasterCount() > 0;
  std::cout << monitor.Report(listen_s);
  return any ? 0 : 1;
}

}  // namespace

void RegisterDdsCommands(CLI::App& app, int& exit_code) {
  // launch
  {
    auto* cmd = app.add_subcommand("launch", "Start master, proxy and slave nodes from one YAML file");
    auto config = std::make_shared<std::string>();
    auto options = std::make_shared<DdsOptions>();
    auto duration = std::make_shared<double>(0.0);
    auto record_csv = std::make_shared<std::string>();
    cmd->add_option("config", *config, "Configuration file (default config/demo.yaml)");
    options->Add(cmd, false);
    cmd->add_option("--duration", *duration, "Stop after this many seconds (0: until Ctrl-C)")
        ->check(Duration());
    cmd->add_option("--record-csv", *record_csv,
                    "Write every master, proxy and slave sample received to this CSV file "
                    "(tools/plot_slave.py plots it)");
    cmd->callback([=, &exit_code] { exit_code = Launch(*config, *options, *duration, *record_csv); });
  }
  // fixture
  {
    auto* cmd = app.add_subcommand("fixture", "Select the fixture of the running proxy");
    auto kind = std::make_shared<std::string>();
    auto speed = std::make_shared<std::string>("on");
    auto options = std::make_shared<DdsOptions>();
    cmd->add_option("kind", *kind, "freehand | direct_active | active | passive")->required();
    cmd->add_option("--speed-guidance", *speed, "on | off")->check(CLI::IsMember({"on", "off"}));
    options->Add(cmd, true);
    cmd->callback([=, &exit_code] {
      core::FixtureSelection selection;
      if (!core::ParseFixtureKind(*kind, selection.kind)) {
        throw config::ConfigError("fixture: expected freehand, direct_active, active or passive, found '" +
                                  *kind + "'");
      }
      selection.speed_guidance = *speed == "on";
      const auto msg = dds::ToMessage(selection, nullptr, static_cast<unsigned long long>(rt::MonotonicNs()));
      exit_code = PublishOnce(options->Resolve(), msg, "fixture command", 5.0);
    });
  }
  // trajectory
  {
    auto* cmd = app.add_subcommand("trajectory", "Publish the trajectory section of a YAML file");
    auto file = std::make_shared<std::string>();
    auto options = std::make_shared<DdsOptions>();
    cmd->add_option("file", *file, "YAML file with a trajectory section")->required()->check(CLI::ExistingFile);
    options->Add(cmd, true);
    cmd->callback([=, &exit_code] {
      const config::TeleopConfig loaded = config::LoadConfigFile(*file);
      config::BuildGuidanceField(loaded.trajectory);  // Validate before publishing.
      const auto msg = dds::ToMessage(loaded.trajectory, static_cast<unsigned long long>(rt::MonotonicNs()));
      exit_code = PublishOnce(options->Resolve(), msg, "trajectory", 5.0);
    });
  }
  // slave-scale
  {
    auto* cmd = app.add_subcommand(
        "slave-scale", "Change the motion scale of running slaves (re-anchored: nothing jumps)");
    auto factors = std::make_shared<std::vector<double>>();
    auto slave_id = std::make_shared<int>(0);
    auto options = std::make_shared<DdsOptions>();
    cmd->add_option("scale", *factors, "One factor for every axis, or three (x y z); each > 0")
        ->required()
        ->expected(1, 3)
        ->check(Finite(0.0, 100.0, "", true));
    cmd->add_option("--slave-id", *slave_id, "The slave addressed (default 0: every slave)")
        ->check(CLI::NonNegativeNumber);
    options->Add(cmd, true);
    cmd->callback([=, &exit_code] {
      if (factors->size() != 1 && factors->size() != 3) {
        throw config::ConfigError("slave-scale: expected 1 or 3 factors, found " +
                                  std::to_string(factors->size()));
      }
      core::Vec3 scale = factors->size() == 1 ? core::Vec3::Constant((*factors)[0])
                                              : core::Vec3((*factors)[0], (*factors)[1], (*factors)[2]);
      if (!scale.allFinite() || scale.minCoeff() <= 0.0) {
        throw config::ConfigError("slave-scale: expected finite factors > 0, found " +
                                  core::FormatVector(scale));
      }
      if (!options->config_path.empty() && *slave_id != 0) {
        const config::TeleopConfig loaded = config::LoadConfigFile(options->config_path);
        const bool known = std::any_of(loaded.slaves.begin(), loaded.slaves.end(),
                                       [&](const config::SlaveConfig& s) { return s.id == *slave_id; });
        if (!known) {
          throw config::ConfigError("slave-scale: --slave-id " + std::to_string(*slave_id) +
                                    ": no entry with this id in `slaves` of " + options->config_path);
        }
      }
      SlaveCommand msg;
      msg.revision(static_cast<unsigned long long>(rt::MonotonicNs()));
      msg.stamp_ns(rt::MonotonicNs());
      msg.slave_id(static_cast<std::uint32_t>(*slave_id));
      dds::FromVec3(scale, msg.scale());
      exit_code = PublishOnce(options->Resolve(), msg, "slave command", 5.0);
    });
  }
  // echo
  {
    auto* cmd = app.add_subcommand("echo", "Print the samples of a topic");
    auto topic = std::make_shared<std::string>();
    auto count = std::make_shared<int>(0);
    auto timeout = std::make_shared<double>(0.0);
    auto options = std::make_shared<DdsOptions>();
    cmd->add_option("topic", *topic,
                    "master_state | force_command | proxy_state | slave_state | fixture_command | "
                    "trajectory | slave_command (or master/state, ...)")
        ->required();
    cmd->add_option("--count", *count, "Stop after N samples (0: until Ctrl-C)")->check(CLI::NonNegativeNumber);
    cmd->add_option("--timeout", *timeout, "Give up after this many seconds (0: never)")
        ->check(Duration());
    options->Add(cmd, true);
    cmd->callback([=, &exit_code] {
      dds::TopicId id;
      if (!dds::ParseTopic(*topic, id)) throw config::ConfigError("echo: unknown topic '" + *topic + "'");
      const config::DdsConfig d = options->Resolve();
      switch (id) {
        case dds::TopicId::kMasterState: exit_code = Echo<MasterState>(d, *count, *timeout); break;
        case dds::TopicId::kForceCommand: exit_code = Echo<ForceCommand>(d, *count, *timeout); break;
        case dds::TopicId::kProxyState: exit_code = Echo<ProxyState>(d, *count, *timeout); break;
        case dds::TopicId::kSlaveState: exit_code = Echo<SlaveState>(d, *count, *timeout); break;
        case dds::TopicId::kFixtureCommand: exit_code = Echo<FixtureCommand>(d, *count, *timeout); break;
        case dds::TopicId::kTrajectory: exit_code = Echo<Trajectory>(d, *count, *timeout); break;
        case dds::TopicId::kSlaveCommand: exit_code = Echo<SlaveCommand>(d, *count, *timeout); break;
      }
    });
  }
  // status
  {
    auto* cmd = app.add_subcommand("status", "Which nodes are present and their rates");
    auto listen = std::make_shared<double>(1.0);
    auto options = std::make_shared<DdsOptions>();
    cmd->add_option("--listen", *listen, "Listen this many seconds")->check(Finite(0.0, 3600.0, "s", true));
    options->Add(cmd, true);
    cmd->callback([=, &exit_code] { exit_code = Status(options->Resolve(), *listen); });
  }
}

}  // namespace teleop::tools
