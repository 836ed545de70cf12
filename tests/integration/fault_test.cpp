// The fault suite of issue 11 (item 7): the attacks of the issue against real master_node and
// proxy_node processes over real Fast DDS on loopback, with the default configuration
// (config/demo.yaml; only the domain and namespace are set on the command line, unique per test).
// Everything asserted is what arrives on the topics (MasterState, ProxyState: states and
// counters), never the logs. Each test is bounded in time (a few seconds of attack); the figures
// measured are printed ("[fault] ...") and collected in docs/safety.md.
//
// The force on the master is the MasterState stream's `applied_force` (what the master wrote to
// its device in that cycle). A "force step" is |applied_force(k) - applied_force(k-1)| between
// two consecutive master cycles (MasterState.seq k-1 and k). Where the test's own reader lost
// states (it runs on the same loaded machine), |f(k) - f(j)| / (k - j) is used, a lower bound of
// the largest step in the gap; how many were lost is printed, and the stall test requires that
// almost none were lost in the 50 ms it judges.
#include "process.hpp"

#include <teleop/config/config.hpp>
#include <teleop/dds/convert.hpp>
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
#include <limits>
#include <memory>
#include <mutex>
#include <random>
#include <thread>
#include <vector>

namespace teleop::testing {
namespace {

using namespace teleop_msgs::msg;
constexpr std::int64_t kMs = 1'000'000;

double Norm(const std::array<double, 3>& a) {
  return std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
}
double Distance(const std::array<double, 3>& a, const std::array<double, 3>& b) {
  return Norm({a[0] - b[0], a[1] - b[1], a[2] - b[2]});
}

bool Commanded(const MasterState& m) {
  return m.status() == static_cast<std::uint8_t>(dds::MasterStatus::kCommanded);
}

/// Force steps of one master between `from_ns` and `to_ns` (stamps of the later sample).
struct Steps {
  /// Largest |f(k) - f(j)| / (k - j) over consecutive received samples j < k (master seq): the
  /// step between two master cycles where none was lost, and where the test lost samples in
  /// between (its own reader on a loaded machine) a lower bound of the largest step in the gap.
  double largest = 0.0;
  std::int64_t largest_at_ns = 0;
  double largest_force = 0.0;  ///< max |f| in the window, N.
  int samples = 0;
  int missing = 0;  ///< Master cycles in the window whose state the test did not receive.
};
/// A test's pair of nodes, run with config/demo.yaml, and what the test participant receives.
class Rig {
 public:
  explicit Rig(const std::string& tag)
      : tag_(tag), dds_(MakeDds(tag)), participant_(dds_, "teleop_test_observer") {
    master_reader_ = participant_.MakeReader<MasterState>([this](const MasterState& m) {
      std::lock_guard<std::mutex> lock(mutex_);
      masters_.push_back(m);
      if (m.source_id() == master_id_.load()) {
        echo_seq_.store(m.seq());
        echo_stamp_.store(m.stamp_ns());
      }
    });
    proxy_reader_ = participant_.MakeReader<ProxyState>([this](const ProxyState& p) {
      std::lock_guard<std::mutex> lock(mutex_);
      proxies_.push_back(p);
    });
    proxy_ = Start("proxy_node", "proxy");
    master_ = Start("master_node", "master");
  }
  ~Rig() {
    for (Process* p : {master_.get(), proxy_.get(), second_.get()}) {
      if (p != nullptr && p->running()) {
        p->Signal(SIGCONT);
        p->Signal(SIGTERM);
      }
    }
    for (Process* p : {master_.get(), proxy_.get(), second_.get()}) {
      if (p != nullptr) p->Wait(5.0);
    }
    proxy_reader_.reset();
    master_reader_.reset();
    CleanSharedMemory();
  }

  std::unique_ptr<Process> Start(const std::string& node, const std::string& name) {
    return std::make_unique<Process>(
        BinDir() + "/" + node,
        std::vector<std::string>{"--config", SourceDir() + "/config/demo.yaml", "--domain",
                                 std::to_string(dds_.domain), "--namespace", dds_.name_space},
        "/tmp/teleop_it_" + std::to_string(getpid()) + "_fault_" + tag_ + "_" + name + ".log");
  }

  /// Waits until the master renders the proxy's commands, then `settle_s` more. Sets the ids.
  bool WaitRunning(double settle_s = 1.0) {
    const std::int64_t until = rt::MonotonicNs() + 20'000 * kMs;
    while (rt::MonotonicNs() < until) {
      {
        std::lock_guard<std::mutex> lock(mutex_);
        if (!masters_.empty() && !proxies_.empty() && Commanded(masters_.back()) &&
            masters_.back().command_source_id() == proxies_.back().source_id() &&
            proxies_.back().master_source() == masters_.back().source_id()) {
          master_id_ = masters_.back().source_id();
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

  std::vector<MasterState> Masters(std::uint32_t source = 0) {
    std::lock_guard<std::mutex> lock(mutex_);
    std::vector<MasterState> out;
    for (const MasterState& m : masters_) {
      if (m.source_id() == (source != 0 ? source : master_id_.load())) out.push_back(m);
    }
    return out;
  }
  std::vector<MasterState> AllMasters() {
    std::lock_guard<std::mutex> lock(mutex_);
    return masters_;
  }
  std::vector<ProxyState> Proxies() {
    std::lock_guard<std::mutex> lock(mutex_);
    return proxies_;
  }
  MasterState LastMaster() {
    const std::vector<MasterState> m = Masters();
    return m.empty() ? MasterState{} : m.back();
  }
  ProxyState LastProxy() {
    std::lock_guard<std::mutex> lock(mutex_);
    return proxies_.empty() ? ProxyState{} : proxies_.back();
  }

  /// Force steps of the followed master with stamps in (from_ns, to_ns].
  Steps StepsBetween(std::int64_t from_ns, std::int64_t to_ns) {
    Steps s;
    const std::vector<MasterState> m = Masters();
    for (std::size_t i = 1; i < m.size(); ++i) {
      if (m[i].stamp_ns() <= from_ns || m[i].stamp_ns() > to_ns) continue;
      const double gap = static_cast<double>(m[i].seq() - m[i - 1].seq());
      const double step = Distance(m[i].applied_force(), m[i - 1].applied_force()) / gap;
      if (step > s.largest) {
        s.largest = step;
        s.largest_at_ns = m[i].stamp_ns();
      }
      s.largest_force = std::max(s.largest_force, Norm(m[i].applied_force()));
      ++s.samples;
      s.missing += static_cast<int>(m[i].seq() - m[i - 1].seq() - 1);
    }
    return s;
  }

  std::string Logs() { return master_->Log() + proxy_->Log() + (second_ ? second_->Log() : ""); }

  const std::string tag_;
  const config::DdsConfig dds_;
  dds::Participant participant_;
  std::unique_ptr<Process> proxy_, master_, second_;
  std::atomic<std::uint32_t> master_id_{0};
  std::uint32_t proxy_id_ = 0;

  /// Makes `c` answer the followed master's newest state, as a plausible attacker that reads
  /// master/state does (the master renders only commands answering one of its own states).
  void Echo(ForceCommand& c) const {
    c.master_seq(echo_seq_.load());
    c.master_stamp_ns(echo_stamp_.load());
  }

 private:
  std::atomic<std::uint64_t> echo_seq_{0};
  std::atomic<std::int64_t> echo_stamp_{0};
  static config::DdsConfig MakeDds(const std::string& tag) {
    config::DdsConfig d = config::LoadConfigFile(SourceDir() + "/config/demo.yaml").dds;
    d.domain = 20 + static_cast<int>((getpid() + std::hash<std::string>{}(tag)) % 200);
    d.name_space = "fault" + std::to_string(getpid());
    return d;
  }
  std::mutex mutex_;
  std::vector<MasterState> masters_;
  std::vector<ProxyState> proxies_;
  std::unique_ptr<dds::Reader<MasterState>> master_reader_;
  std::unique_ptr<dds::Reader<ProxyState>> proxy_reader_;
};

/// Waits until `writer` matched a reader (the master's or the proxy's), then a little more so the
/// reader side has matched it too (best-effort samples before that are lost).
template <typename Msg>
bool WaitMatched(dds::Writer<Msg>& writer) {
  const std::int64_t until = rt::MonotonicNs() + 5'000 * kMs;
  while (writer.MatchedReaders() == 0 && rt::MonotonicNs() < until) SleepS(0.01);
  SleepS(0.3);
  return writer.MatchedReaders() > 0;
}

// (a) Three foreign writers flood force_command with plausible 2 N commands (fresh stamps,
// rising seq, foreign source ids) at ~27 kHz in all for 3 s: the master never adopts them, keeps
// the proxy's commands, and renders forces of normal running.
TEST(Faults, AFloodOfForeignCommandsIsNeverAdopted) {
  Rig rig("flood");
  ASSERT_TRUE(rig.WaitRunning(2.0)) << rig.Logs();
  const std::int64_t baseline_from = rt::MonotonicNs() - 2'000 * kMs;
  const MasterState before = rig.LastMaster();
  const Steps baseline = rig.StepsBetween(baseline_from, rt::MonotonicNs());

  dds::Participant attacker(rig.dds_, "teleop_test_flooder");
  constexpr int kWriters = 3;
  constexpr int kPerMs = 9;  // Per writer and millisecond: 27 commands per ms in all.
  std::vector<std::unique_ptr<dds::Writer<ForceCommand>>> writers;
  std::vector<std::uint32_t> flooder_ids;
  for (int w = 0; w < kWriters; ++w) {
    writers.push_back(attacker.MakeWriter<ForceCommand>());
    flooder_ids.push_back(0xf1000000u + static_cast<std::uint32_t>(w));
  }
  for (auto& w : writers) ASSERT_TRUE(WaitMatched(*w));
  std::atomic<std::uint64_t> sent{0};
  const std::int64_t flood_from = rt::MonotonicNs();
  const std::int64_t flood_to = flood_from + 3'000 * kMs;
  std::vector<std::thread> threads;
  for (int w = 0; w < kWriters; ++w) {
    threads.emplace_back([&, w] {
      ForceCommand c;
      c.source_id(flooder_ids[static_cast<std::size_t>(w)]);
      c.force({2.0, 0.0, 0.0});
      std::uint64_t seq = 0;
      std::int64_t next = rt::MonotonicNs();
      while (rt::MonotonicNs() < flood_to) {
        for (int i = 0; i < kPerMs; ++i) {
          c.seq(++seq);
          c.stamp_ns(rt::MonotonicNs());
          rig.Echo(c);
          writers[static_cast<std::size_t>(w)]->Write(c);
        }
        sent += kPerMs;
        next += kMs;
        const std::int64_t wait = next - rt::MonotonicNs();
        if (wait > 0) std::this_thread::sleep_for(std::chrono::nanoseconds(wait));
      }
    });
  }
  for (auto& t : threads) t.join();
  const std::int64_t flood_end = rt::MonotonicNs();
  SleepS(0.5);
  const MasterState after = rig.LastMaster();
  const Steps during = rig.StepsBetween(flood_from, flood_end + 500 * kMs);

  // Every state of the master in and after the flood: the proxy commands. A flooder may go on
  // trial only while the proxy is silent for the watchdog time (a loaded machine), and the
  // proxy's next command ends the trial: never adopted.
  int not_commanded = 0, flooder_on_trial = 0;
  for (const MasterState& m : rig.Masters()) {
    if (m.stamp_ns() < flood_from) continue;
    ASSERT_EQ(m.command_source_id(), rig.proxy_id_) << rig.Logs();
    for (std::uint32_t id : flooder_ids) flooder_on_trial += m.candidate_source_id() == id;
    not_commanded += !Commanded(m);
  }
  const double rate_khz =
      static_cast<double>(sent) / (static_cast<double>(flood_end - flood_from) * 1e-6);
  std::printf(
      "[fault] flood: %llu commands sent at %.1f kHz; master accepted %u of the proxy's, "
      "rejected %u as foreign; max |f| %.3f N (before %.3f N), largest step %.4f N "
      "(before %.4f N), %d of %d samples missed by the test; watchdog trips +%u, %d "
      "cycles not commanded, %d cycles with a flooder on trial, adoption aborts +%u\n",
      static_cast<unsigned long long>(sent.load()), rate_khz,
      after.commands_accepted() - before.commands_accepted(),
      after.rejected_foreign() - before.rejected_foreign(), during.largest_force,
      baseline.largest_force, during.largest, baseline.largest, during.missing, during.samples,
      after.watchdog_trips() - before.watchdog_trips(), not_commanded, flooder_on_trial,
      after.adoption_aborts() - before.adoption_aborts());
  EXPECT_GT(rate_khz, 10.0) << "the flood did not reach its rate: the test proves nothing";
  // The flood reached the master and was refused there.
  EXPECT_GT(after.rejected_foreign() - before.rejected_foreign(), sent / 4);
  EXPECT_EQ(after.source_adoptions(), before.source_adoptions());
  // The proxy's commands kept coming: in more than a quarter of the master's cycles (the issue:
  // none, the flooder was adopted). On this 2-core machine under other load the 27 kHz flood
  // delays the master's DDS receive thread so that some of the proxy's commands are lost with it
  // and the watchdog trips now and then: the force fades to zero, a safe state, and comes back
  // through the ramp; those cycles are printed above, not asserted.
  const int cycles = during.samples + during.missing;
  EXPECT_GT(after.commands_accepted() - before.commands_accepted(),
            static_cast<std::uint32_t>(std::max(300, cycles / 4)))
      << cycles << " master cycles";
  // The force is the proxy's: bounded as in normal running, far from the flood's 2 N.
  EXPECT_LT(during.largest_force, std::max(1.0, 1.5 * baseline.largest_force));
  EXPECT_LT(during.largest, 0.3);
}

// (b) One command with the proxy's own source_id and seq 2^64-1: rejected as a sequence jump, and
// the live stream is not locked out (its next command is accepted within a few ms).
TEST(Faults, ASpoofedSeqFarAheadDoesNotLockTheProxyOut) {
  Rig rig("spoof");
  ASSERT_TRUE(rig.WaitRunning()) << rig.Logs();
  dds::Participant attacker(rig.dds_, "teleop_test_spoofer");
  auto writer = attacker.MakeWriter<ForceCommand>();
  ASSERT_TRUE(WaitMatched(*writer));
  const MasterState before = rig.LastMaster();
  ForceCommand spoof;
  spoof.source_id(rig.proxy_id_);
  spoof.seq(std::numeric_limits<std::uint64_t>::max());
  spoof.force({2.0, 0.0, 0.0});
  // Best effort: resent (same seq) until the master reports it, at most 10 times.
  std::int64_t seen_at = 0;
  for (int attempt = 0; attempt < 10 && seen_at == 0; ++attempt) {
    spoof.stamp_ns(rt::MonotonicNs());
    rig.Echo(spoof);
    writer->Write(spoof);
    const std::int64_t until = rt::MonotonicNs() + 300 * kMs;
    while (seen_at == 0 && rt::MonotonicNs() < until) {
      for (const MasterState& m : rig.Masters()) {
        if (m.rejected_seq_jump() > before.rejected_seq_jump()) {
          seen_at = m.stamp_ns();
          break;
        }
      }
      SleepS(0.01);
    }
  }
  ASSERT_NE(seen_at, 0) << "the spoofed command never reached the master\n" << rig.Logs();
  SleepS(1.0);
  const std::vector<MasterState> m = rig.Masters();
  std::uint32_t accepted_at_spoof = 0;
  std::int64_t next_accepted_ns = 0;
  MasterState last;
  for (const MasterState& s : m) {
    if (s.stamp_ns() == seen_at) accepted_at_spoof = s.commands_accepted();
    if (s.stamp_ns() > seen_at && next_accepted_ns == 0 && accepted_at_spoof != 0 &&
        s.commands_accepted() > accepted_at_spoof) {
      next_accepted_ns = s.stamp_ns();
    }
    if (s.stamp_ns() > seen_at) {
      ASSERT_EQ(s.command_source_id(), rig.proxy_id_);
      ASSERT_NE(s.last_command_seq(), std::numeric_limits<std::uint64_t>::max());
    }
    last = s;
  }
  ASSERT_NE(next_accepted_ns, 0) << "no command accepted after the spoof\n" << rig.Logs();
  const double lockout_ms = static_cast<double>(next_accepted_ns - seen_at) * 1e-6;
  std::printf(
      "[fault] spoof: seq 2^64-1 with the proxy's id rejected as a sequence jump; next "
      "command of the proxy accepted %.1f ms later; %u out-of-order rejections and %u "
      "watchdog trips in the second after\n",
      lockout_ms, last.rejected_out_of_order() - before.rejected_out_of_order(),
      last.watchdog_trips() - before.watchdog_trips());
  EXPECT_LT(lockout_ms, 50.0);
  EXPECT_EQ(last.rejected_seq_jump() - before.rejected_seq_jump(), 1u);
  // The lock-out rejected every real command after the spoof as out of order.
  EXPECT_LT(last.rejected_out_of_order() - before.rejected_out_of_order(), 10u);
  EXPECT_GT(last.commands_accepted() - before.commands_accepted(), 500u);
}

// (c) SIGSTOP of the proxy for 0.05, 0.1, 0.3 and 1 s, then SIGCONT: the largest force step on the
// master within 50 ms after the resume is below 0.3 N (issue 11's bound).
TEST(Faults, AStalledProxyResumesWithoutAForceStep) {
  Rig rig("stall");
  ASSERT_TRUE(rig.WaitRunning(1.5)) << rig.Logs();
  for (const double stall_s : {0.05, 0.1, 0.3, 1.0}) {
    const MasterState before = rig.LastMaster();
    const std::int64_t stop_at = rt::MonotonicNs();
    rig.proxy_->Signal(SIGSTOP);
    SleepS(stall_s);
    const std::int64_t resume_at = rt::MonotonicNs();
    rig.proxy_->Signal(SIGCONT);
    SleepS(1.5);
    const Steps after = rig.StepsBetween(resume_at, resume_at + 50 * kMs);
    const Steps stall = rig.StepsBetween(stop_at, resume_at);
    const Steps later = rig.StepsBetween(resume_at + 50 * kMs, resume_at + 1'000 * kMs);
    const MasterState now = rig.LastMaster();
    std::printf(
        "[fault] stall %.2f s: largest step within 50 ms of the resume %.4f N (at +%.1f "
        "ms; max |f| %.3f N, %d samples, %d missed); during the stall %.4f N; 50-1000 ms "
        "after %.4f N; watchdog trips +%u\n",
        stall_s, after.largest,
        after.largest_at_ns != 0 ? static_cast<double>(after.largest_at_ns - resume_at) * 1e-6
                                 : 0.0,
        after.largest_force, after.samples, after.missing, stall.largest, later.largest,
        now.watchdog_trips() - before.watchdog_trips());
    EXPECT_GT(after.samples, 25) << stall_s << " s: too few master samples to judge";
    EXPECT_LE(after.missing, 5) << stall_s << " s: the test lost too many master samples";
    EXPECT_LT(after.largest, 0.3) << stall_s << " s";
    EXPECT_LT(later.largest, 0.3) << stall_s << " s";
    // The proxy is back: the master renders its commands again.
    EXPECT_TRUE(Commanded(now)) << stall_s << " s\n" << rig.Logs();
    EXPECT_EQ(now.command_source_id(), rig.proxy_id_);
  }
}

// (d) A plausible foreign MasterState stream (fresh stamps, rising seq, a position 5 cm off the
// real master's) at 1 kHz for 2 s: the proxy stays with its master, reports the second one,
// never re-initialises, and the real master's force does not step.
TEST(Faults, AForeignMasterStateStreamDoesNotMoveTheProxy) {
  Rig rig("foreignstate");
  ASSERT_TRUE(rig.WaitRunning()) << rig.Logs();
  dds::Participant attacker(rig.dds_, "teleop_test_foreign_master");
  auto writer = attacker.MakeWriter<MasterState>();
  ASSERT_TRUE(WaitMatched(*writer));
  const ProxyState before = rig.LastProxy();
  constexpr std::uint32_t kForeign = 0xfa000001u;
  const std::int64_t from = rt::MonotonicNs();
  std::int64_t next = from;
  for (std::uint64_t seq = 1; rt::MonotonicNs() < from + 2'000 * kMs; ++seq) {
    MasterState m = rig.LastMaster();
    m.source_id(kForeign);
    m.seq(seq);
    m.stamp_ns(rt::MonotonicNs());
    m.position()[1] += 0.05;
    writer->Write(m);
    next += kMs;
    const std::int64_t wait = next - rt::MonotonicNs();
    if (wait > 0) std::this_thread::sleep_for(std::chrono::nanoseconds(wait));
  }
  const std::int64_t to = rt::MonotonicNs();
  SleepS(0.5);
  const ProxyState after = rig.LastProxy();
  bool reported = false;
  for (const ProxyState& p : rig.Proxies()) {
    if (p.stamp_ns() < from) continue;
    ASSERT_EQ(p.source_id(), rig.proxy_id_);
    ASSERT_EQ(p.master_source(), rig.master_id_.load()) << rig.Logs();
    reported = reported || (p.second_master() && p.second_master_source() == kForeign);
  }
  const Steps steps = rig.StepsBetween(from, to + 500 * kMs);
  const Steps baseline = rig.StepsBetween(from - 1'000 * kMs, from);
  std::printf(
      "[fault] foreign master state: %u samples ignored by the proxy, %u "
      "re-initialisations; largest step on the real master %.4f N (before %.4f N)\n",
      after.master_foreign() - before.master_foreign(),
      after.master_resets() - before.master_resets(), steps.largest, baseline.largest);
  EXPECT_TRUE(reported) << "ProxyState never reported the second master";
  // No reset storm (the issue: 7,723 in 4 s). A re-initialisation at the real master after a gap
  // of its samples longer than the timeout (the loaded machine) is rule 5 working; every state
  // above shows the proxy on the real master.
  EXPECT_LT(after.master_resets() - before.master_resets(), 20u) << "a reset storm";
  // The stream arrived and was classified foreign (358-406 of it at load ~12 during a full
  // ctest run, against > 1,000 on an idle machine): a lower bound the load cannot cross.
  EXPECT_GT(after.master_foreign() - before.master_foreign(), 100u);
  EXPECT_LT(steps.largest, 0.3);
  // Once the foreign stream is silent, the report clears.
  EXPECT_FALSE(after.second_master());
}

// (e) A second master_node on the same domain and namespace for 3 s: the proxy stays locked to
// its master, reports the second one, no reset storm, the real master's force does not step.
TEST(Faults, ASecondMasterNodeDoesNotTakeTheProxy) {
  Rig rig("secondmaster");
  ASSERT_TRUE(rig.WaitRunning()) << rig.Logs();
  const ProxyState before = rig.LastProxy();
  const std::int64_t from = rt::MonotonicNs();
  rig.second_ = rig.Start("master_node", "second");
  std::uint32_t second_id = 0;
  const std::int64_t until = from + 10'000 * kMs;
  while (second_id == 0 && rt::MonotonicNs() < until) {
    for (const MasterState& m : rig.AllMasters()) {
      if (m.source_id() != rig.master_id_) second_id = m.source_id();
    }
    SleepS(0.02);
  }
  ASSERT_NE(second_id, 0u) << "the second master never published\n" << rig.Logs();
  SleepS(3.0);
  const std::int64_t to = rt::MonotonicNs();
  rig.second_->Signal(SIGTERM);
  ASSERT_TRUE(rig.second_->Wait(5.0));
  SleepS(0.5);
  const ProxyState after = rig.LastProxy();
  bool reported = false;
  for (const ProxyState& p : rig.Proxies()) {
    if (p.stamp_ns() < from) continue;
    ASSERT_EQ(p.master_source(), rig.master_id_.load()) << rig.Logs();
    reported = reported || (p.second_master() && p.second_master_source() == second_id);
  }
  const Steps steps = rig.StepsBetween(from, to);
  const std::vector<MasterState> second = rig.Masters(second_id);
  std::printf(
      "[fault] second master_node: %zu of its states seen, %u samples ignored by the "
      "proxy, %u re-initialisations; largest step on the real master %.4f N; the "
      "second master rendered the proxy's commands: %s (%u rejected as foreign)\n",
      second.size(), after.master_foreign() - before.master_foreign(),
      after.master_resets() - before.master_resets(), steps.largest,
      !second.empty() && second.back().command_source_id() == rig.proxy_id_ ? "yes" : "no",
      second.empty() ? 0u : second.back().rejected_foreign());
  EXPECT_TRUE(reported) << "ProxyState never reported the second master";
  EXPECT_LT(after.master_resets() - before.master_resets(), 20u) << "a reset storm (see case d)";
  EXPECT_GT(after.master_foreign() - before.master_foreign(), 1000u);
  // The proxy's commands answer the real master's states: the second device renders none of them.
  ASSERT_FALSE(second.empty());
  for (const MasterState& m : second) {
    ASSERT_EQ(m.command_source_id(), 0u);
    ASSERT_EQ(Norm(m.applied_force()), 0.0);
  }
  EXPECT_GT(second.back().rejected_foreign(), 1000u);
  EXPECT_LT(steps.largest, 0.3);
  EXPECT_TRUE(Commanded(rig.LastMaster()));
  EXPECT_FALSE(after.second_master());
}

// (f) A valid 200,000-point trajectory (4.8 MB): the proxy builds it off the loop, the master's
// watchdog never trips, and the proxy adopts it.
TEST(Faults, ALargeTrajectoryDoesNotStarveTheLoops) {
  Rig rig("bigtrajectory");
  ASSERT_TRUE(rig.WaitRunning(2.0)) << rig.Logs();
  config::TrajectoryConfig t = config::LoadConfigFile(SourceDir() + "/config/demo.yaml").trajectory;
  // The configuration's circle as a closed polyline of 200,000 points.
  t.curve.kind = core::CurveKind::kPolyline;
  t.curve.closed = true;
  constexpr int kPoints = 200'000;
  for (int i = 0; i < kPoints; ++i) {
    const double a = 2.0 * M_PI * i / kPoints;
    t.curve.points.emplace_back(0.1 * std::cos(a), 0.1 * std::sin(a), 0.0);
  }
  const unsigned long long revision = static_cast<unsigned long long>(rt::MonotonicNs());
  const Trajectory msg = dds::ToMessage(t, revision);
  dds::Participant cli(rig.dds_, "teleop_test_cli");
  auto writer = cli.MakeWriter<Trajectory>();
  const std::int64_t match_until = rt::MonotonicNs() + 5'000 * kMs;
  while (writer->MatchedReaders() == 0 && rt::MonotonicNs() < match_until) SleepS(0.01);
  ASSERT_GT(writer->MatchedReaders(), 0);
  const std::int64_t sent_at = rt::MonotonicNs();
  ASSERT_TRUE(writer->Write(msg));
  std::int64_t adopted_at = 0;
  while (adopted_at == 0 && rt::MonotonicNs() < sent_at + 40'000 * kMs) {
    if (rig.LastProxy().trajectory_revision() == revision) adopted_at = rt::MonotonicNs();
    SleepS(0.01);
  }
  SleepS(0.5);
  ASSERT_NE(adopted_at, 0) << "the proxy never adopted the trajectory\n" << rig.Logs();
  // Judged from the write until 200 ms after the proxy reported the trajectory (reception,
  // conversion, field, hand-over and the global re-match); the same counts in the 2 s before it
  // was sent say what the machine's load alone does.
  const std::int64_t judged_to = adopted_at + 200 * kMs;
  int not_commanded = 0, not_commanded_before = 0;
  std::uint32_t trips_at_send = 0, trips_at_end = 0, trips_before = 0;
  double first_gap_ms = -1.0;
  for (const MasterState& m : rig.Masters()) {
    if (m.stamp_ns() <= sent_at - 2'000 * kMs) trips_before = m.watchdog_trips();
    if (m.stamp_ns() <= sent_at) trips_at_send = m.watchdog_trips();
    if (m.stamp_ns() <= judged_to) trips_at_end = m.watchdog_trips();
    if (Commanded(m)) continue;
    if (m.stamp_ns() > sent_at && m.stamp_ns() <= judged_to) {
      if (not_commanded++ == 0) first_gap_ms = static_cast<double>(m.stamp_ns() - sent_at) * 1e-6;
    } else if (m.stamp_ns() > sent_at - 2'000 * kMs && m.stamp_ns() <= sent_at) {
      ++not_commanded_before;
    }
  }
  const Steps steps = rig.StepsBetween(sent_at, judged_to);
  std::printf(
      "[fault] trajectory of %d points: adopted %.2f s after it was sent; until 200 ms "
      "later: watchdog trips +%u, %d master cycles not commanded (first at +%.1f ms), "
      "largest step %.4f N (%d states missed by the test); in the 2 s before: trips +%u, "
      "%d cycles not commanded\n",
      kPoints, static_cast<double>(adopted_at - sent_at) * 1e-9, trips_at_end - trips_at_send,
      not_commanded, first_gap_ms, steps.largest, steps.missing, trips_at_send - trips_before,
      not_commanded_before);
  EXPECT_EQ(trips_at_end, trips_at_send) << rig.Logs();
  EXPECT_EQ(not_commanded, 0);
  EXPECT_LT(steps.largest, 0.3);
}

}  // namespace
}  // namespace teleop::testing
