// Clocks that disagree (issue 12, item 1) with real processes: master_node, proxy_node and
// slave_node each in its own time namespace (TELEOP_MONOTONIC_OFFSET_S, dds/node_main.hpp), their
// CLOCK_MONOTONIC +1000 s, -1000 s and +500 s from this test's, over real Fast DDS on loopback
// (the test's private network namespace, tools/test.sh). Asserted from what arrives on the topics:
// the system runs as on one host, every offset estimate is within its stated uncertainty and
// within 0.2 ms of the true offset (the time namespaces' offsets are exact), and a command older
// than master.stale_ms is still rejected. Skipped, with the reason, where time namespaces cannot
// be made (not root, kernel < 5.6). Figures are printed ("[clock] ...").
#include "process.hpp"

#include <teleop/dds/convert.hpp>
#include <teleop/dds/node_main.hpp>
#include <teleop/dds/participant.hpp>
#include <teleop/rt/clock.hpp>

#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <thread>
#include <vector>

namespace teleop::testing {
namespace {

using namespace teleop_msgs::msg;
constexpr std::int64_t kMs = 1'000'000;
constexpr std::int64_t kS = 1'000'000'000;

// "" when this process can give a child a time namespace with offsets of +-1000 s, else why not.
std::string TimeNamespaceProblem() {
  if (geteuid() != 0) return "not root: time namespaces (unshare --time) need CAP_SYS_ADMIN";
  if (rt::MonotonicNs() < 1100 * kS) {
    return "CLOCK_MONOTONIC below 1100 s (machine up for less than that): an offset of -1000 s "
           "would make it negative";
  }
  const std::string log = "/tmp/teleop_it_" + std::to_string(getpid()) + "_clock_probe.log";
  for (const char* offset : {"1000", "-1000"}) {
    rt::ChildProcess probe("/usr/bin/unshare",
                           {"--time", "--monotonic", offset, "--fork", "/bin/true"}, log);
    if (!probe.Wait(10.0) || probe.ExitCode() != 0) {
      std::ifstream in(log);
      std::stringstream text;
      text << in.rdbuf();
      return std::string("`unshare --time --monotonic ") + offset + " --fork true` failed (" +
             probe.DescribeExit() + "): " + text.str();
    }
  }
  return "";
}

#define SKIP_WITHOUT_TIME_NAMESPACES()                                                \
  do {                                                                                \
    static const std::string problem = TimeNamespaceProblem();                        \
    if (!problem.empty()) GTEST_SKIP() << "time namespaces unavailable: " << problem; \
  } while (false)

template <typename T>
double Median(std::vector<T> v) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  return static_cast<double>(v[v.size() / 2]);
}

struct Received {
  MasterState m;
  std::int64_t rx_ns;  // This test's clock.
};

/// master_node (+1000 s), proxy_node (-1000 s) and optionally slave_node 1 (+500 s), and what
/// this test's participant (offset 0) receives.
class ClockRig {
 public:
  static constexpr long long kMaster = 1000, kProxy = -1000, kSlave = 500;  // s.

  ClockRig(const std::string& tag, bool with_slave) : tag_(tag), dds_(MakeDds(tag)) {
    config_path_ = WriteTempFile(
        "teleop_it_" + std::to_string(getpid()) + "_clock_" + tag + ".yaml", ConfigText());
    participant_ = std::make_unique<dds::Participant>(dds_, "teleop_test_clock");
    master_reader_ = participant_->MakeReader<MasterState>([this](const MasterState& m) {
      const std::int64_t rx = rt::MonotonicNs();
      std::lock_guard<std::mutex> lock(mutex_);
      masters_.push_back({m, rx});
      echoes_.push_back({m.seq(), m.stamp_ns(), rx});
      if (echoes_.size() > 1000) echoes_.erase(echoes_.begin(), echoes_.begin() + 500);
    });
    proxy_reader_ = participant_->MakeReader<ProxyState>([this](const ProxyState& p) {
      std::lock_guard<std::mutex> lock(mutex_);
      proxies_.push_back(p);
    });
    slave_reader_ = participant_->MakeReader<SlaveState>([this](const SlaveState& s) {
      std::lock_guard<std::mutex> lock(mutex_);
      slaves_.push_back(s);
    });
    if (with_slave) slave_ = Start("slave_node", kSlave, {"--slave-id", "1"});
    proxy_ = Start("proxy_node", kProxy, {});
    master_ = Start("master_node", kMaster, {});
  }
  ~ClockRig() {
    for (rt::ChildProcess* p : {master_.get(), proxy_.get(), slave_.get()}) {
      if (p != nullptr && p->Running()) {
        p->Signal(SIGCONT);
        p->Signal(SIGTERM);
      }
    }
    for (rt::ChildProcess* p : {master_.get(), proxy_.get(), slave_.get()}) {
      if (p != nullptr) p->Wait(5.0);
    }
    slave_reader_.reset();
    proxy_reader_.reset();
    master_reader_.reset();
    CleanSharedMemory();
  }

  /// Until the master renders the proxy's commands (and the slave follows), then `settle_s`.
  bool WaitRunning(bool with_slave, double settle_s) {
    const std::int64_t until = rt::MonotonicNs() + 30 * kS;
    while (rt::MonotonicNs() < until) {
      {
        std::lock_guard<std::mutex> lock(mutex_);
        const bool slave_ok =
            !with_slave ||
            (!slaves_.empty() &&
             slaves_.back().status() == static_cast<std::uint8_t>(dds::SlaveStatus::kFollowing));
        if (!masters_.empty() && !proxies_.empty() && slave_ok &&
            masters_.back().m.status() ==
                static_cast<std::uint8_t>(dds::MasterStatus::kCommanded) &&
            masters_.back().m.command_source_id() == proxies_.back().source_id()) {
          master_id_ = masters_.back().m.source_id();
          proxy_id_ = proxies_.back().source_id();
          break;
        }
      }
      SleepS(0.01);
    }
    if (master_id_ == 0) return false;
    SleepS(settle_s);
    return true;
  }

  std::vector<Received> MastersSince(std::int64_t rx_from) {
    std::lock_guard<std::mutex> lock(mutex_);
    std::vector<Received> out;
    for (const Received& r : masters_) {
      if (r.rx_ns >= rx_from && r.m.source_id() == master_id_) out.push_back(r);
    }
    return out;
  }
  /// A master state to answer: the newest, or the newest received at least `age_ns` ago.
  struct Echo {
    std::uint64_t seq = 0;
    std::int64_t stamp_ns = 0, rx_ns = 0;
  };
  bool PickEcho(std::int64_t now, std::int64_t age_ns, Echo& out) {
    std::lock_guard<std::mutex> lock(mutex_);
    for (std::size_t i = echoes_.size(); i-- > 0;) {
      if (echoes_[i].rx_ns <= now - age_ns) {
        out = echoes_[i];
        return true;
      }
    }
    return false;
  }
  Received LastMaster() {
    std::lock_guard<std::mutex> lock(mutex_);
    return masters_.back();
  }
  std::vector<ProxyState> Proxies() {
    std::lock_guard<std::mutex> lock(mutex_);
    return proxies_;
  }
  std::vector<SlaveState> Slaves() {
    std::lock_guard<std::mutex> lock(mutex_);
    return slaves_;
  }
  std::string Logs() const {
    std::string all;
    for (const char* name : {"master", "proxy", "slave"}) {
      std::ifstream in(LogPath(name));
      std::stringstream text;
      text << in.rdbuf();
      all += text.str();
    }
    return all;
  }

  const std::string tag_;
  const config::DdsConfig dds_;
  std::unique_ptr<dds::Participant> participant_;
  std::unique_ptr<rt::ChildProcess> master_, proxy_, slave_;
  std::uint32_t master_id_ = 0, proxy_id_ = 0;

 private:
  static config::DdsConfig MakeDds(const std::string& tag) {
    config::DdsConfig d = config::LoadConfigFile(SourceDir() + "/config/demo.yaml").dds;
    d.domain = 20 + static_cast<int>((getpid() + std::hash<std::string>{}(tag)) % 200);
    d.name_space = "clock" + std::to_string(getpid());
    return d;
  }
  /// config/demo.yaml with one slave and master.stale_ms 50 (the file's 1000 ms would hide the
  /// rule).
  static std::string ConfigText() {
    std::ifstream in(SourceDir() + "/config/demo.yaml");
    std::stringstream buffer;
    buffer << in.rdbuf();
    std::string text = buffer.str();
    const std::string from = "stale_ms: 1000.0", to = "stale_ms: 50.0";
    const std::size_t at = text.find(from);
    if (at == std::string::npos) throw std::runtime_error("config/demo.yaml: no '" + from + "'");
    text.replace(at, from.size(), to);
    return text + "\nslaves:\n  - {id: 1}\n";
  }
  std::string LogPath(const std::string& name) const {
    return "/tmp/teleop_it_" + std::to_string(getpid()) + "_clock_" + tag_ + "_" + name + ".log";
  }
  std::unique_ptr<rt::ChildProcess> Start(const std::string& node, long long offset_s,
                                          std::vector<std::string> extra) {
    std::vector<std::string> args = {"--config",    config_path_,
                                     "--domain",    std::to_string(dds_.domain),
                                     "--namespace", dds_.name_space};
    args.insert(args.end(), extra.begin(), extra.end());
    const std::string name = node.substr(0, node.find('_'));
    return std::make_unique<rt::ChildProcess>(
        BinDir() + "/" + node, args, LogPath(name),
        std::vector<std::string>{std::string(dds::kMonotonicOffsetVariable) + "=" +
                                 std::to_string(offset_s)});
  }

  std::string config_path_;
  std::mutex mutex_;
  std::vector<Received> masters_;
  std::vector<Echo> echoes_;
  std::vector<ProxyState> proxies_;
  std::vector<SlaveState> slaves_;
  std::unique_ptr<dds::Reader<MasterState>> master_reader_;
  std::unique_ptr<dds::Reader<ProxyState>> proxy_reader_;
  std::unique_ptr<dds::Reader<SlaveState>> slave_reader_;
};

// The three nodes 2000 s and 1500 s apart run as on one host, and each estimate is within its
// stated uncertainty and within 0.2 ms of the true offset on this idle loopback.
TEST(Clocks, NodesThousandSecondsApartRunAsOnOneHost) {
  SKIP_WITHOUT_TIME_NAMESPACES();
  ClockRig rig("run", true);
  ASSERT_TRUE(rig.WaitRunning(true, 1.0)) << rig.Logs();
  const std::int64_t from = rt::MonotonicNs();
  const std::size_t proxies_before = rig.Proxies().size();
  const std::size_t slaves_before = rig.Slaves().size();
  const MasterState first = rig.LastMaster().m;
  SleepS(3.0);
  const std::vector<Received> window = rig.MastersSince(from);
  ASSERT_FALSE(window.empty()) << rig.Logs();
  const MasterState& last = window.back().m;

  // Runs as on one host: commanded, rate, round trip, no command judged stale by age.
  int commanded = 0;
  std::vector<std::int64_t> round_trips, errors, uncertainties;
  int estimated = 0, outside = 0;
  constexpr std::int64_t kTrueMasterOffset = (ClockRig::kProxy - ClockRig::kMaster) * kS;
  for (const Received& r : window) {
    const MasterState& m = r.m;
    if (m.status() == static_cast<std::uint8_t>(dds::MasterStatus::kCommanded)) ++commanded;
    if (m.round_trip_ns() > 0) round_trips.push_back(m.round_trip_ns());
    if (m.clock_source_id() == rig.proxy_id_ && m.clock_uncertainty_ns() >= 0) {
      ++estimated;
      const std::int64_t error = std::llabs(m.clock_offset_ns() - kTrueMasterOffset);
      errors.push_back(error);
      uncertainties.push_back(m.clock_uncertainty_ns());
      if (error > m.clock_uncertainty_ns()) ++outside;
    }
  }
  const std::uint64_t accepted = last.commands_accepted() - first.commands_accepted();
  const std::uint32_t stale = last.rejected_stale() - first.rejected_stale();
  std::printf(
      "[clock] 3 s, clocks master +1000 s, proxy -1000 s, slave +500 s: %zu master states "
      "received, %d commanded, %lu commands accepted, %u stale; round trip median %.3f ms; "
      "master's estimate of the proxy's offset: %d estimates, median |error| %.4f ms, max %.4f "
      "ms, median uncertainty %.4f ms, %d outside it\n",
      window.size(), commanded, static_cast<unsigned long>(accepted), stale,
      Median(round_trips) * 1e-6, estimated, Median(errors) * 1e-6,
      errors.empty() ? NAN
                     : static_cast<double>(*std::max_element(errors.begin(), errors.end())) * 1e-6,
      Median(uncertainties) * 1e-6, outside);
  EXPECT_GT(window.size(), 1500u) << "master/state below 500 Hz at the test's reader";
  EXPECT_GT(commanded, static_cast<int>(0.9 * static_cast<double>(window.size())));
  // The proxy answers each master state it wakes for, the newest of a backlog: >= 300 Hz, the
  // bound of the other multi-process tests (410-475 Hz seen under ctest -j2 on a VM with 50 %
  // steal time, 2026-12-16; ~1 kHz when it is quiet).
  EXPECT_GT(accepted, 900u);
  // With stamps compared across clocks every command would be 2000 s stale.
  EXPECT_LT(stale, accepted / 100 + 1);
  EXPECT_LT(Median(round_trips), 5.0 * kMs);
  EXPECT_GT(estimated, static_cast<int>(0.9 * static_cast<double>(window.size())));
  EXPECT_EQ(outside, 0) << "the stated uncertainty must bound the error";
  EXPECT_LT(Median(errors), 0.2 * kMs);

  // The slave's link: the proxy's estimate (ProxyState, one slave per state) and the slave's
  // copy of it (SlaveState), proxy's clock minus the slave's = -1500 s.
  const std::vector<ProxyState> proxies = rig.Proxies();
  const std::vector<SlaveState> slaves = rig.Slaves();
  constexpr std::int64_t kTrueSlaveOffset = (ClockRig::kProxy - ClockRig::kSlave) * kS;
  std::vector<std::int64_t> slave_errors;
  int slave_outside = 0, following = 0, slave_window = 0;
  for (std::size_t i = slaves_before; i < slaves.size(); ++i) {
    const SlaveState& s = slaves[i];
    ++slave_window;
    if (s.status() == static_cast<std::uint8_t>(dds::SlaveStatus::kFollowing)) ++following;
    if (s.clock_uncertainty_ns() < 0) continue;
    const std::int64_t error = std::llabs(s.clock_offset_ns() - kTrueSlaveOffset);
    slave_errors.push_back(error);
    if (error > s.clock_uncertainty_ns()) ++slave_outside;
  }
  int proxy_estimates = 0, proxy_outside = 0;
  for (std::size_t i = proxies_before; i < proxies.size(); ++i) {
    const ProxyState& p = proxies[i];
    if (p.clock_slave_id() != 1 || p.clock_uncertainty_ns() < 0) continue;
    ++proxy_estimates;
    if (std::llabs(p.clock_offset_ns() + kTrueSlaveOffset) > p.clock_uncertainty_ns()) {
      ++proxy_outside;
    }
  }
  const ProxyState& p_last = proxies.back();
  const SlaveState& s_last = slaves.back();
  std::printf(
      "[clock] slave link: %d slave states (%d following), median |error| of the offset %.4f "
      "ms, %d outside the uncertainty; %d proxy estimates, %d outside; stale by age: proxy "
      "master %u slaves %u, slave %llu\n",
      slave_window, following, Median(slave_errors) * 1e-6, slave_outside, proxy_estimates,
      proxy_outside, p_last.master_stale(), p_last.slaves_stale(),
      static_cast<unsigned long long>(s_last.proxy_stale()));
  EXPECT_GT(following, static_cast<int>(0.9 * slave_window));
  EXPECT_GT(slave_errors.size(), static_cast<std::size_t>(0.9 * slave_window));
  EXPECT_EQ(slave_outside, 0);
  EXPECT_GT(proxy_estimates, 100);
  EXPECT_EQ(proxy_outside, 0);
  EXPECT_LT(Median(slave_errors), 0.5 * kMs);
}

// A command older than stale_ms is rejected with the master's clock 1000 s ahead of its sender's:
// the proxy is stopped (SIGSTOP), this test (offset 0) takes over as a proxy answering the
// master's states, is adopted, then answers each state 80 ms late (a slow link): every such
// command is stale by age, the master's stale counter rises and its watchdog takes the force away.
TEST(Clocks, ACommandOlderThanStaleIsRejectedAcrossClocks) {
  SKIP_WITHOUT_TIME_NAMESPACES();
  ClockRig rig("stale", false);
  ASSERT_TRUE(rig.WaitRunning(false, 0.5)) << rig.Logs();
  auto writer = rig.participant_->MakeWriter<ForceCommand>();
  const std::int64_t matched_until = rt::MonotonicNs() + 5 * kS;
  while (writer->MatchedReaders() == 0 && rt::MonotonicNs() < matched_until) SleepS(0.01);
  ASSERT_GT(writer->MatchedReaders(), 0);
  rig.proxy_->Signal(SIGSTOP);

  constexpr std::uint32_t kTestSource = 0x7e570001u;
  constexpr std::int64_t kLate = 80 * kMs;  // master.stale_ms is 50 in config/demo.yaml.
  std::atomic<bool> late{false}, done{false};
  std::thread sender([&] {
    ForceCommand c;
    c.source_id(kTestSource);
    c.force({0.1, 0.0, 0.0});
    std::uint64_t seq = 0, answered = 0;
    ClockRig::Echo pick;
    while (!done.load()) {
      const std::int64_t now = rt::MonotonicNs();
      const bool is_late = late.load();
      // The state to answer: the newest (fresh), or the newest received kLate ago (late).
      if (rig.PickEcho(now, is_late ? kLate : 0, pick) && pick.seq > answered) {
        answered = pick.seq;
        c.seq(++seq);
        c.master_seq(pick.seq);
        c.master_stamp_ns(pick.stamp_ns);  // t1, the master's clock.
        c.master_receive_ns(pick.rx_ns);   // t2, this test's clock.
        // t3: late, the command was sent when the state arrived and took kLate to get there.
        c.stamp_ns(is_late ? pick.rx_ns : now);
        writer->Write(c);
      }
      SleepS(0.0005);
    }
  });
  // Adoption of the test's stream: the proxy is silent, so after the watchdog and the trial.
  const std::int64_t adopt_until = rt::MonotonicNs() + 10 * kS;
  bool adopted = false;
  while (!adopted && rt::MonotonicNs() < adopt_until) {
    adopted =
        rig.LastMaster().m.command_source_id() == kTestSource &&
        rig.LastMaster().m.status() == static_cast<std::uint8_t>(dds::MasterStatus::kCommanded);
    SleepS(0.01);
  }
  SleepS(0.3);  // Estimates of the test's clock from fresh exchanges.
  const MasterState before = rig.LastMaster().m;
  late = true;
  SleepS(1.5);
  const MasterState after = rig.LastMaster().m;
  done = true;
  sender.join();
  rig.proxy_->Signal(SIGCONT);

  const std::int64_t expected_offset = -ClockRig::kMaster * kS;  // Test's clock minus master's.
  std::printf(
      "[clock] test as a proxy at offset 0, master at +1000 s: adopted %d, estimate before the "
      "late phase %.6f s (error %.4f ms, uncertainty %.4f ms); late phase (%lld ms): stale +%u, "
      "accepted +%u, watchdog trips +%u, status %s\n",
      adopted ? 1 : 0, static_cast<double>(before.clock_offset_ns()) * 1e-9,
      static_cast<double>(std::llabs(before.clock_offset_ns() - expected_offset)) * 1e-6,
      static_cast<double>(before.clock_uncertainty_ns()) * 1e-6,
      static_cast<long long>(kLate / kMs), after.rejected_stale() - before.rejected_stale(),
      after.commands_accepted() - before.commands_accepted(),
      after.watchdog_trips() - before.watchdog_trips(),
      dds::ToString(static_cast<dds::MasterStatus>(after.status())));
  ASSERT_TRUE(adopted) << rig.Logs();
  EXPECT_EQ(before.clock_source_id(), kTestSource);
  EXPECT_LE(std::llabs(before.clock_offset_ns() - expected_offset), before.clock_uncertainty_ns());
  EXPECT_GT(after.rejected_stale() - before.rejected_stale(), 200u);
  EXPECT_LT(after.commands_accepted() - before.commands_accepted(), 100u);
  EXPECT_GE(after.watchdog_trips() - before.watchdog_trips(), 1u);
  EXPECT_NE(after.status(), static_cast<std::uint8_t>(dds::MasterStatus::kCommanded));
}

// A node asked for an offset it cannot apply says so and exits with 2 (never runs on a wrong
// clock); no namespace is needed to test the malformed value.
TEST(Clocks, AMalformedOffsetIsAConfigurationError) {
  const std::string log = "/tmp/teleop_it_" + std::to_string(getpid()) + "_clock_bad.log";
  rt::ChildProcess node(BinDir() + "/master_node", {"--duration", "1"}, log,
                        {std::string(dds::kMonotonicOffsetVariable) + "=12.5"});
  ASSERT_TRUE(node.Wait(10.0));
  EXPECT_EQ(node.ExitCode(), 2);
  std::ifstream in(log);
  std::stringstream text;
  text << in.rdbuf();
  EXPECT_NE(text.str().find("TELEOP_MONOTONIC_OFFSET_S: expected an integer number of seconds"),
            std::string::npos)
      << text.str();
}

std::string ReadFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

// `teleop launch` honours TELEOP_CLOCK_OFFSETS: each node in its own time namespace, and its report
// shows the estimates of the offsets it set.
TEST(Clocks, LaunchRunsEachNodeInTheTimeNamespaceItIsGiven) {
  SKIP_WITHOUT_TIME_NAMESPACES();
  const std::string tag = std::to_string(getpid());
  std::string yaml = ReadFile(SourceDir() + "/config/demo.yaml") + "\nslaves:\n  - {id: 1}\n";
  const std::string config = WriteTempFile("teleop_it_" + tag + "_clock_launch.yaml", yaml);
  const std::string log = "/tmp/teleop_it_" + tag + "_clock_launch.log";
  const int domain = 20 + static_cast<int>(getpid() % 200);
  rt::ChildProcess launch(BinDir() + "/teleop",
                          {"launch", config, "--duration", "5", "--insecure", "--domain",
                           std::to_string(domain), "--namespace", "clocklaunch" + tag},
                          log, {"TELEOP_CLOCK_OFFSETS=master=1000,proxy=-1000,slave=500"});
  ASSERT_TRUE(launch.Wait(60.0));
  CleanSharedMemory();
  const std::string text = ReadFile(log);
  EXPECT_EQ(launch.ExitCode(), 0) << text;
  EXPECT_NE(text.find("master_node in its own time namespace, CLOCK_MONOTONIC +1000 s"),
            std::string::npos)
      << text;
  EXPECT_NE(text.find("proxy_node in its own time namespace, CLOCK_MONOTONIC -1000 s"),
            std::string::npos);
  // The master's estimate of the proxy's clock (-2000 s) and the slave's copy of the proxy's
  // estimate (-1500 s), within 1 ms.
  auto offset_after = [&](const std::string& label) {
    const std::size_t at = text.find(label);
    return at == std::string::npos ? NAN : std::strtod(text.c_str() + at + label.size(), nullptr);
  };
  EXPECT_NEAR(offset_after("clock master<-proxy: offset "), -2000.0, 1e-3) << text;
  EXPECT_NEAR(offset_after("clock slave 1<-proxy: offset "), -1500.0, 1e-3) << text;
}

TEST(Clocks, LaunchRefusesAMalformedClockOffsets) {
  const std::string tag = std::to_string(getpid());
  const std::string config =
      WriteTempFile("teleop_it_" + tag + "_clock_bad_launch.yaml",
                    ReadFile(SourceDir() + "/config/demo.yaml") + "\nslaves:\n  - {id: 1}\n");
  const std::string log = "/tmp/teleop_it_" + tag + "_clock_bad_launch.log";
  rt::ChildProcess launch(BinDir() + "/teleop", {"launch", config, "--duration", "1", "--insecure"},
                          log, {"TELEOP_CLOCK_OFFSETS=master=1000,proxi=5"});
  ASSERT_TRUE(launch.Wait(30.0));
  const std::string text = ReadFile(log);
  EXPECT_EQ(launch.ExitCode(), 2) << text;
  EXPECT_NE(text.find("TELEOP_CLOCK_OFFSETS: expected entries master=S"), std::string::npos)
      << text;
  EXPECT_NE(text.find("found 'proxi=5'"), std::string::npos) << text;
}

}  // namespace
}  // namespace teleop::testing
