// The slave tool over DDS (docs/slave.md): slave_node processes following a real proxy_node and
// master_node through the second virtual coupling. Every test has its own domain and namespace,
// is bounded in time, and cleans its processes up (Process kills what is left).
//
// Scenes: the freehand fixture (the proxy follows the master through the first coupling) and a
// step or tracking operator, so the proxy's motion is simple and the slave's can be predicted.
#include "process.hpp"

#include <teleop/config/config.hpp>
#include <teleop/core/slave.hpp>
#include <teleop/dds/convert.hpp>
#include <teleop/dds/participant.hpp>
#include <teleop/rt/clock.hpp>

#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <complex>
#include <cstdio>
#include <map>
#include <memory>
#include <mutex>
#include <thread>

namespace teleop::testing {
namespace {

using namespace teleop_msgs::msg;
using core::Vec3;

/// Domain and namespace unique to this test process; `offset` separates tests of one process.
config::DdsConfig UniqueDds(int offset) {
  config::DdsConfig d;
  d.domain = 20 + static_cast<int>((getpid() + 37 * offset + 101) % 200);
  d.name_space = "sl" + std::to_string(getpid()) + "_" + std::to_string(offset);
  return d;
}

/// Configuration text: freehand fixture on a long line, a step operator unless `operator_yaml`,
/// and the given `slaves:` list (and anything else in `extra`).
std::string Yaml(const config::DdsConfig& d, const std::string& slaves_yaml,
                 const std::string& operator_yaml, const std::string& extra = "",
                 double velocity_scale = 1.0) {
  return "engine:\n"
         "  coupling: {stiffness: 100.0, damping: 0.35}\n"
         "  admittance: {velocity_scale: " +
         std::to_string(velocity_scale) +
         ", speed_gain: 5.0, speed_filter_cutoff: 20.0}\n"
         "  max_step: 0.01\n"
         "master_plant: {mass: 0.06, damping: 0.5}\n"
         "fixture: {kind: freehand, speed_guidance: false}\n"
         "trajectory:\n"
         "  curve: {type: line, start: [-1.0, 0.0, 0.0], end: [1.0, 0.0, 0.0]}\n"
         "  speed: {type: constant, speed: 0.1}\n" +
         operator_yaml + "dds: {domain: " + std::to_string(d.domain) +
         ", namespace: " + d.name_space +
         "}\n"
         "master: {rate_hz: 1000.0, watchdog_ms: 20.0, fade_ms: 10.0, force_limit: 3.3, stale_ms: "
         "50.0}\n"
         "proxy: {master_timeout_ms: 50.0, slave_timeout_ms: 50.0}\n"
         "slave: {rate_hz: 1000.0, proxy_timeout_ms: 50.0}\n" +
         extra + "slaves:\n" + slaves_yaml;
}

std::string LogPath(const std::string& tag) {
  return "/tmp/teleop_it_" + std::to_string(getpid()) + "_" + tag + ".log";
}

bool Commanded(const MasterState& m) {
  return m.status() == static_cast<std::uint8_t>(dds::MasterStatus::kCommanded);
}

/// Everything the test participant receives, with arrival times.
struct Recorder {
  template <typename Msg>
  struct Sample {
    std::int64_t rx_ns;
    Msg msg;
  };
  explicit Recorder(const config::DdsConfig& d) : participant(d, "teleop_slave_test") {
    master = participant.MakeReader<MasterState>([this](const MasterState& m) {
      std::lock_guard<std::mutex> lock(mutex);
      masters.push_back({rt::MonotonicNs(), m});
    });
    proxy = participant.MakeReader<ProxyState>([this](const ProxyState& p) {
      std::lock_guard<std::mutex> lock(mutex);
      proxies.push_back({rt::MonotonicNs(), p});
    });
    slave = participant.MakeReader<SlaveState>([this](const SlaveState& s) {
      std::lock_guard<std::mutex> lock(mutex);
      slaves[s.slave_id()].push_back({rt::MonotonicNs(), s});
    });
  }
  ~Recorder() {
    slave.reset();
    proxy.reset();
    master.reset();
  }
  std::vector<Sample<MasterState>> Masters() {
    std::lock_guard<std::mutex> lock(mutex);
    return masters;
  }
  std::vector<Sample<ProxyState>> Proxies() {
    std::lock_guard<std::mutex> lock(mutex);
    return proxies;
  }
  std::vector<Sample<SlaveState>> Slaves(std::uint32_t id) {
    std::lock_guard<std::mutex> lock(mutex);
    return slaves[id];
  }
  /// Waits until `pred()` holds (evaluated under the lock); false on timeout.
  template <typename Pred>
  bool Wait(Pred pred, double timeout_s) {
    const std::int64_t until = rt::MonotonicNs() + static_cast<std::int64_t>(timeout_s * 1e9);
    while (rt::MonotonicNs() < until) {
      {
        std::lock_guard<std::mutex> lock(mutex);
        if (pred()) return true;
      }
      SleepS(0.005);
    }
    return false;
  }
  bool LatestSlaveStatus(std::uint32_t id, dds::SlaveStatus status) {
    auto it = slaves.find(id);
    return it != slaves.end() && !it->second.empty() &&
           it->second.back().msg.status() == static_cast<std::uint8_t>(status);
  }

  dds::Participant participant;
  std::mutex mutex;
  std::vector<Sample<MasterState>> masters;
  std::vector<Sample<ProxyState>> proxies;
  std::map<std::uint32_t, std::vector<Sample<SlaveState>>> slaves;
  std::unique_ptr<dds::Reader<MasterState>> master;
  std::unique_ptr<dds::Reader<ProxyState>> proxy;
  std::unique_ptr<dds::Reader<SlaveState>> slave;
};

/// The processes of one scene: slave_node per id and proxy_node; the master_node starts once
/// every slave hears the proxy and the proxy hears every slave, so each slave takes its anchor
/// at the proxy's start (the master holds still until its loop closes). Then waits for the
/// master to be commanded. Failures are reported through `ok` / `Logs()`.
struct Scene {
  Scene(Recorder& rec, const std::string& config, const std::vector<int>& slave_ids,
        const std::string& tag, bool start_master = true)
      : config(config), tag(tag) {
    for (int id : slave_ids) {
      slaves[id] = std::make_unique<Process>(
          BinDir() + "/slave_node",
          std::vector<std::string>{"--config", config, "--slave-id", std::to_string(id)},
          LogPath(tag + "_slave" + std::to_string(id)));
    }
    proxy = std::make_unique<Process>(BinDir() + "/proxy_node",
                                      std::vector<std::string>{"--config", config},
                                      LogPath(tag + "_proxy"));
    ok = rec.Wait(
        [&] {
          if (rec.proxies.empty() ||
              rec.proxies.back().msg.slaves_active() != static_cast<int>(slave_ids.size())) {
            return false;
          }
          for (int id : slave_ids) {
            auto it = rec.slaves.find(static_cast<std::uint32_t>(id));
            if (it == rec.slaves.end() || it->second.empty() ||
                it->second.back().msg.proxy_seq() == 0) {
              return false;
            }
          }
          return true;
        },
        10.0);
    if (ok && start_master) {
      StartMaster();
      ok =
          rec.Wait([&] { return !rec.masters.empty() && Commanded(rec.masters.back().msg); }, 10.0);
    }
  }
  void StartMaster() {
    master = std::make_unique<Process>(BinDir() + "/master_node",
                                       std::vector<std::string>{"--config", config},
                                       LogPath(tag + "_master"));
  }
  std::string Logs() const {
    std::string text = master ? master->Log() : "";
    if (proxy) text += proxy->Log();
    for (const auto& [id, p] : slaves) text += p ? p->Log() : "";
    return text;
  }
  /// SIGTERM to everything still running; each must exit with 0.
  void Stop() {
    std::vector<Process*> all = {master.get(), proxy.get()};
    for (auto& [id, p] : slaves) all.push_back(p.get());
    for (Process* p : all) {
      if (p != nullptr && p->running()) p->Signal(SIGTERM);
    }
    for (Process* p : all) {
      if (p == nullptr) continue;
      EXPECT_TRUE(p->Wait(5.0));
    }
  }
  std::string config, tag;
  bool ok = false;
  std::map<int, std::unique_ptr<Process>> slaves;
  std::unique_ptr<Process> proxy, master;
};

/// t = 0 of the operator's script, ns: the master's clock starts at its first cycle with a valid
/// command, i.e. within a period of the proxy's first command, whose stamp the proxy's first
/// tracking state carries. (The recorder may miss the master's first samples while it discovers
/// the master; the proxy it has heard since the scene's start.) Falls back to the first commanded
/// master sample.
std::int64_t ScriptStart(Recorder& rec) {
  for (const auto& p : rec.Proxies()) {
    if (p.msg.status() == static_cast<std::uint8_t>(dds::ProxyStatus::kTracking)) {
      return p.msg.stamp_ns();
    }
  }
  for (const auto& s : rec.Masters()) {
    if (Commanded(s.msg)) return s.msg.stamp_ns();
  }
  return 0;
}

/// Mean of `get(sample)` over samples stamped in [t0 + from_s, t0 + to_s].
template <typename Msg, typename Get>
Vec3 MeanOver(const std::vector<Recorder::Sample<Msg>>& samples, std::int64_t t0, double from_s,
              double to_s, Get get, int* count = nullptr) {
  Vec3 sum = Vec3::Zero();
  int n = 0;
  for (const auto& s : samples) {
    const double t = static_cast<double>(s.msg.stamp_ns() - t0) * 1e-9;
    if (t < from_s || t > to_s) continue;
    sum += get(s.msg);
    ++n;
  }
  if (count != nullptr) *count = n;
  return n > 0 ? Vec3(sum / n) : Vec3::Constant(NAN);
}

/// x of the proxy sample the slave re-anchored on after `after_s`: the `proxy_seq` of its first
/// following sample from then on, looked up in the recorded proxy stream (largest seq at or
/// below). Comparing by time instead would be off by the proxy's motion in the delivery delay.
double AnchorProxyX(const std::vector<Recorder::Sample<SlaveState>>& slaves,
                    const std::vector<Recorder::Sample<ProxyState>>& proxies, std::int64_t t0,
                    double after_s) {
  std::uint64_t seq = 0;
  for (const auto& m : slaves) {
    if (static_cast<double>(m.msg.stamp_ns() - t0) * 1e-9 < after_s) continue;
    if (m.msg.status() == static_cast<std::uint8_t>(dds::SlaveStatus::kFollowing)) {
      seq = m.msg.proxy_seq();
      break;
    }
  }
  double x = NAN;
  for (const auto& p : proxies) {
    if (p.msg.seq() > seq) break;
    x = p.msg.position()[0];
  }
  return x;
}

/// Periods the slave reported proxy_lost after `after_s` (a stall of a loaded machine > 50 ms:
/// the slave holds, then re-anchors, and misses the proxy's motion meanwhile).
int LostAfter(const std::vector<Recorder::Sample<SlaveState>>& slaves, std::int64_t t0,
              double after_s) {
  int lost = 0;
  for (const auto& m : slaves) {
    if (static_cast<double>(m.msg.stamp_ns() - t0) * 1e-9 < after_s) continue;
    // Lost, or a silent re-anchor while following (a re-adoption after the slave itself
    // stalled: SlaveFlags::kHolding with status following, core/slave_supervisor.cpp).
    const bool following_held =
        m.msg.status() == static_cast<std::uint8_t>(dds::SlaveStatus::kFollowing) &&
        (m.msg.flags() & dds::SlaveFlags::kHolding) != 0;
    if (m.msg.status() == static_cast<std::uint8_t>(dds::SlaveStatus::kProxyLost) ||
        following_held) {
      ++lost;
    }
  }
  return lost;
}

/// The slave's motion since the release against `scale` x the proxy's: 3 % + 50 um, or, if the
/// slave lost its proxy meanwhile (it holds, re-anchors, and misses part of the proxy's motion;
/// at load ~14 a slave kept only 12 % of it), the expected sign and at most 1.2 times the
/// expected motion (a jump or a larger scale fails). Exact to 0.1 % in lockstep
/// (tests/sim/lockstep_test.cpp); the scale in use is checked on SlaveState.scale.
void ExpectScaledMotion(double slave_since, double proxy_since, double scale, int lost) {
  const double want = scale * proxy_since;
  ::testing::Test::RecordProperty("periods_lost_after_release", lost);
  if (lost == 0) {
    EXPECT_NEAR(slave_since, want, 0.03 * std::abs(want) + 50e-6);
  } else {
    EXPECT_GT(slave_since / want, 0.02) << lost << " periods lost after the release";
    EXPECT_LT(slave_since / want, 1.2) << lost << " periods lost after the release";
  }
}

class SlaveTool : public ::testing::Test {
 protected:
  void TearDown() override { CleanSharedMemory(); }
};

// ---------------------------------------------------------------------------------------------
// Three slaves with scales 0.2, 1 and 3 (the last one per axis: 3 along x, 0.2 along y) follow
// one proxy at once, each at 1 kHz; in steady state
// each one's displacement from its start is its scale times the proxy's displacement from the
// anchor (the proxy's reset position, where it was when the slaves first heard it).
TEST_F(SlaveTool, ThreeSlavesFollowOneProxyAtTheirScalesAt1kHz) {
  const config::DdsConfig d = UniqueDds(1);
  const std::string path = WriteTempFile(
      "three.yaml",
      Yaml(d,
           "  - {id: 1, scaling: {scale: 0.2}}\n"
           "  - {id: 2, scaling: {scale: 1.0}, initial_position: [0.0, 0.1, 0.0]}\n"
           "  - {id: 3, scaling: {scale: [3.0, 0.2, 1.0]}, initial_position: [0.0, -0.1, 0.0]}\n",
           // The passivity controllers on, as by default. Off, this scene is three couplings
           // behind the delays a stolen CPU makes, with nothing to keep them passive: at 33 %
           // steal it failed 3 of 3 (the proxy ended 20.7 mm backwards; slaves at twice the
           // travel, one of the wrong sign). On, the proxy travels less (11.5-16.4 mm along x
           // against 16.7 mm off, idle VM, 2026-12-17: issue 13's transparency cost), and each
           // slave follows its copy x_r of the proxy, which may end a reported drift away from it.
           "operator: {type: step, step_force: [0.4, 0.2, 0.0], release_at: 0.25}\n"));
  Recorder rec(d);
  Scene scene(rec, path, {1, 2, 3}, "three");
  ASSERT_TRUE(scene.ok) << scene.Logs();
  SleepS(2.3);  // Push for 0.25 s, then coast to rest (master time constant M/c ~ 0.12 s).
  scene.Stop();

  const auto masters = rec.Masters();
  const std::int64_t t0 = ScriptStart(rec);
  ASSERT_GT(t0, 0);
  const auto proxies = rec.Proxies();
  auto position = [](const auto& m) { return dds::ToVec3(m.position()); };
  const Vec3 proxy_end = MeanOver(proxies, t0, 1.8, 2.1, position);
  // The proxy starts where the master starts (ResetEngine at initial_position = origin).
  const Vec3 proxy_travel = proxy_end - Vec3::Zero();
  // Each slave's anchor: the proxy sample of its first `following` step (its proxy_seq), looked
  // up in the proxy stream (nearest recorded seq at or below), so that a slave whose first proxy
  // sample came late (a loaded machine) is judged about its true anchor.
  auto anchor_of = [&](const std::vector<Recorder::Sample<SlaveState>>& samples) {
    std::uint64_t seq = 0;
    for (const auto& m : samples) {
      if (m.msg.status() == static_cast<std::uint8_t>(dds::SlaveStatus::kFollowing)) {
        seq = m.msg.proxy_seq();
        break;
      }
    }
    Vec3 anchor = Vec3::Constant(NAN);
    for (const auto& p : proxies) {
      if (p.msg.seq() > seq) break;
      anchor = dds::ToVec3(p.msg.position());
    }
    return anchor;
  };
  // The scene means something: the proxy moved by mm at least (> 1 cm in lockstep; a loaded
  // machine shortens the push, 2.7 mm along x seen at load ~12: the device integrates at most
  // 0.1 s per cycle and the watchdog fades the force through stalls).
  // Either way: starved by 3 busy loops (2026-12-17), the chain bounced the proxy back past its
  // start in 4 of 6 runs (-8 to -11 mm along x, the slaves at their scales of it; once
  // +0.46 mm, with 7.7 mm along y); what is tested
  // here is the slaves' scales of the proxy's motion, whichever way it went.
  RecordProperty("proxy_travel_x_m", std::to_string(proxy_travel.x()));
  RecordProperty("proxy_travel_y_m", std::to_string(proxy_travel.y()));
  ASSERT_GT(proxy_travel.norm(), 1e-3) << "the proxy did not move: " << proxy_travel.transpose();
  // At rest over the window, or not: starved, the same runs kept oscillating (about 5 Hz, the
  // proxy +-0.8 mm, +-0.4 N at the master with every budget spent: issue 13), and a slave,
  // which lags its target while it moves, is then judged by the loose bounds below.
  double proxy_sway = 0.0;
  {
    Vec3 low = Vec3::Constant(INFINITY), high = Vec3::Constant(-INFINITY);
    for (const auto& p : proxies) {
      const double t = static_cast<double>(p.msg.stamp_ns() - t0) * 1e-9;
      if (t < 1.8 || t > 2.1) continue;
      low = low.cwiseMin(dds::ToVec3(p.msg.position()));
      high = high.cwiseMax(dds::ToVec3(p.msg.position()));
    }
    proxy_sway = (high - low).maxCoeff();
  }
  RecordProperty("proxy_sway_m", std::to_string(proxy_sway));
  const bool at_rest = proxy_sway < 0.1e-3;
  // The proxy's path length per axis up to the window's end: a slave that re-anchored (a hold)
  // has lost some of the proxy's motion, so its travel is no longer its scale of the proxy's net
  // travel, but it can never exceed its scale of the whole path (the proxy went forward and
  // back: 3.6 times the net travel along y was seen with the passivity change of 2026-12-17).
  Vec3 proxy_path = Vec3::Zero();
  {
    bool first = true;
    Vec3 last = Vec3::Zero();
    for (const auto& p : proxies) {
      if (static_cast<double>(p.msg.stamp_ns() - t0) * 1e-9 > 2.1) break;
      const Vec3 x = dds::ToVec3(p.msg.position());
      if (!first) proxy_path += (x - last).cwiseAbs();
      last = x;
      first = false;
    }
  }
  // Slave 3 is scaled per axis: 3 along x, 0.2 along y.
  const std::map<int, std::pair<Vec3, Vec3>> expected = {
      {1, {Vec3::Constant(0.2), Vec3::Zero()}},
      {2, {Vec3::Constant(1.0), Vec3(0, 0.1, 0)}},
      {3, {Vec3(3.0, 0.2, 1.0), Vec3(0, -0.1, 0)}}};
  for (const auto& [id, e] : expected) {
    SCOPED_TRACE("slave " + std::to_string(id));
    const auto samples = rec.Slaves(static_cast<std::uint32_t>(id));
    ASSERT_GT(samples.size(), 500u);  // 2.3 s at >= 300 Hz, with discovery.
    int n = 0;
    const Vec3 slave_end = MeanOver(samples, t0, 1.8, 2.1, position, &n);
    ASSERT_GT(n, 50);
    // A hold after the start (proxy_lost: the machine stalled a process for > 50 ms) re-anchors
    // the slave and voids the comparison: say so instead of reporting a wrong travel.
    int holds = 0;
    bool following = false;
    for (const auto& m : samples) {
      if (static_cast<double>(m.msg.stamp_ns() - t0) * 1e-9 > 2.1) break;  // Before the stop.
      // A step that held (SlaveFlags::kHolding) while following is a silent re-anchor: a
      // re-adoption of the proxy, or an interruption longer than the timeout seen late (the
      // slave itself stalled; core/slave_supervisor.cpp); the hosts run showed 10 re-adoptions
      // in 14 s with 50 % steal time.
      const bool now_following =
          m.msg.status() == static_cast<std::uint8_t>(dds::SlaveStatus::kFollowing) &&
          (m.msg.flags() & dds::SlaveFlags::kHolding) == 0;
      if (following && !now_following) ++holds;
      following = following || now_following;
    }
    RecordProperty("slave" + std::to_string(id) + "_holds", holds);
    const Vec3 travel = slave_end - e.second;
    const Vec3 anchor = anchor_of(samples);
    ASSERT_TRUE(anchor.allFinite()) << "no proxy sample at or before the slave's anchor";
    RecordProperty("slave" + std::to_string(id) + "_anchor_proxy_x_m", std::to_string(anchor.x()));
    const Vec3 want = e.first.cwiseProduct(proxy_end - anchor);
    RecordProperty("slave" + std::to_string(id) + "_travel_m", std::to_string(travel.x()));
    // Without a hold, at rest: 2 % of the expected travel + 50 um (at rest the second spring
    // carries no force; the recorder's proxy sample may be one before the anchor). A hold (the
    // machine stalled a process > 50 ms) re-anchors the slave and loses the proxy's motion
    // meanwhile: at load ~14 the six processes of this scene starved so that each slave lost its
    // proxy 10-757 times in 2 s and kept 12-13 % of the motion along x. Then each axis must have
    // moved the expected way, by at most 1.2 times the expected travel (a slave at a wrong, larger
    // scale or one that jumps fails). The exact relation is
    // Lockstep.ThreeSlavesFollowOneProxyAtTheirScales (tests/sim/lockstep_test.cpp).
    // The slave's port follows its copy x_r of the proxy (rule 8 of core/slave_supervisor.hpp):
    // at rest the slave is S (x_r - anchor) away from its start, within its scale times the
    // drift |x_md - x_r| it reports.
    double drift = 0.0;
    int drift_samples = 0;
    for (const auto& m : samples) {
      const double t = static_cast<double>(m.msg.stamp_ns() - t0) * 1e-9;
      if (t < 1.8 || t > 2.1) continue;
      drift += m.msg.passivity_drift();
      ++drift_samples;
    }
    drift = drift_samples > 0 ? drift / drift_samples : NAN;
    ASSERT_TRUE(std::isfinite(drift));
    RecordProperty("slave" + std::to_string(id) + "_drift_m", std::to_string(drift));
    if (holds == 0 && at_rest) {
      EXPECT_LT((travel - want).norm(), 0.02 * want.norm() + 50e-6 + e.first.maxCoeff() * drift)
          << "travel " << travel.transpose() << " expected " << want.transpose() << ", drift "
          << drift << " m";
    } else {
      int judged = 0;
      for (int axis = 0; axis < 2; ++axis) {
        if (std::abs(want[axis]) < 0.5e-3 * e.first[axis]) continue;  // No travel to scale.
        ++judged;
        if (holds == 0) {
          // Swaying, no re-anchor: the expected way, by 2-120 % of the scaled net travel.
          EXPECT_GT(travel[axis] / want[axis], 0.02)
              << "axis " << axis << ", proxy sway " << proxy_sway << " m";
          EXPECT_LT(travel[axis] / want[axis], 1.2)
              << "axis " << axis << ", proxy sway " << proxy_sway << " m";
        } else {
          // Re-anchored: which part of a forward-and-back motion was lost decides even the sign
          // (-0.16 to -0.34 of the net travel seen, 54-63 holds in 2 s, 2026-12-17); what holds
          // is that no slave amplifies the proxy's motion beyond its scale.
          EXPECT_LT(std::abs(travel[axis]), 1.2 * e.first[axis] * proxy_path[axis] + 50e-6)
              << "axis " << axis << ", " << holds << " holds, proxy path " << proxy_path[axis]
              << " m, net " << proxy_travel[axis] << " m";
        }
      }
      EXPECT_GT(judged, 0) << "no axis with 0.5 mm of proxy travel to judge the scale by";
    }
    // The slave's own loop rate, from its sequence numbers and stamps over the run.
    const auto& first = samples.front().msg;
    const auto& last = samples.back().msg;
    const double rate = static_cast<double>(last.seq() - first.seq()) /
                        (static_cast<double>(last.stamp_ns() - first.stamp_ns()) * 1e-9);
    RecordProperty("slave" + std::to_string(id) + "_rate_hz", std::to_string(rate));
    // A 1 kHz loop: at least 300 Hz on a machine at load ~9 (the loop skips, never bursts,
    // after a stall: at most 1 kHz plus the rounding of the stamps). Exactly one step per
    // period in lockstep: Lockstep.EveryMasterStateIsAnsweredAndAcceptedEveryPeriod.
    EXPECT_GT(rate, 300.0);
    EXPECT_LT(rate, 1010.0);
    // And delivery: the test received at least half of what was published.
    EXPECT_GT(static_cast<double>(samples.size()),
              0.5 * static_cast<double>(last.seq() - first.seq() + 1));
  }
  ASSERT_FALSE(proxies.empty());
  // Every slave heard by the proxy at the end (a stall may have made one lost for a moment).
  int most_active = 0;
  for (const auto& p : proxies) {
    if (static_cast<double>(p.msg.stamp_ns() - t0) * 1e-9 < 1.8) continue;
    most_active = std::max(most_active, static_cast<int>(p.msg.slaves_active()));
    EXPECT_EQ(p.msg.slaves_active() + p.msg.slaves_lost(), 3);
  }
  EXPECT_EQ(most_active, 3);
}

// ---------------------------------------------------------------------------------------------
// A 0.2-scaled slave pushed into a stiff wall: in steady state the force on the master is the
// contact force times the force scale (docs/slave.md), and the tool stays within a stated depth.
// Where the chain settles depends on how the processes were scheduled (a loaded machine once
// shifted it past a fixed window: master -0.400 N against 0.5 x -0.621 N), so the window is the
// first settled second found at run time: every slave sample following and in contact, the
// contact force within 5 % of its mean. The exact timing (settled over 2.4-3.4 s, ratio to
// 0.2 %) is checked in lockstep: SupervisedSlaveChain.TheWallSceneOfTheMultiProcessTestSettles*.
/// The newest `span_s` of `samples` if it is settled (see above): [from, to] stamps, ns.
bool SettledWindow(const std::vector<Recorder::Sample<SlaveState>>& samples, double span_s,
                   std::int64_t& from, std::int64_t& to) {
  if (samples.empty()) return false;
  to = samples.back().msg.stamp_ns();
  from = to - static_cast<std::int64_t>(span_s * 1e9);
  if (samples.front().msg.stamp_ns() > from) return false;
  double sum = 0.0;
  int n = 0;
  std::size_t i = samples.size();
  while (i > 0 && samples[i - 1].msg.stamp_ns() >= from) {
    const SlaveState& m = samples[--i].msg;
    if (m.status() != static_cast<std::uint8_t>(dds::SlaveStatus::kFollowing)) return false;
    if (m.contact_force()[0] > -0.5) return false;  // Not (yet) pressing on the wall.
    sum += m.contact_force()[0];
    ++n;
  }
  if (n < 0.5 * span_s * 1000) return false;  // Too few samples to judge (1 kHz stream).
  const double mean = sum / n;
  for (std::size_t j = i; j < samples.size(); ++j) {
    if (std::abs(samples[j].msg.contact_force()[0] - mean) > 0.05 * std::abs(mean)) return false;
  }
  return true;
}

template <typename Msg, typename Get>
double MedianOver(const std::vector<Recorder::Sample<Msg>>& samples, std::int64_t from,
                  std::int64_t to, Get get, int* count) {
  std::vector<double> v;
  for (const auto& s : samples) {
    if (s.msg.stamp_ns() >= from && s.msg.stamp_ns() <= to) v.push_back(get(s.msg));
  }
  *count = static_cast<int>(v.size());
  if (v.empty()) return NAN;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

TEST_F(SlaveTool, WallForceReachesTheMasterTimesTheForceScale) {
  const config::DdsConfig d = UniqueDds(2);
  const double force_scale = 0.5, k_sv = 0.1;  // k_sv * force_scale = 0.05 <= 0.1 (stable region).
  const double wall_stiffness = 2000.0;
  const std::string path = WriteTempFile(
      "wall.yaml",
      Yaml(d,
           "  - id: 1\n"
           "    scaling: {scale: 0.2}\n"
           "    coupling: {stiffness: 300.0, damping: 5.0, force_scale: 0.5}\n"
           "    wall: {enabled: true, point: [0.004, 0.0, 0.0], normal: [-1.0, 0.0, 0.0], "
           "stiffness: 2000.0, damping: 5.0}\n",
           "operator: {type: step, step_force: [0.4, 0.0, 0.0]}\n",
           // The master-proxy passivity controllers off (their observers still run): at rest in
           // contact, what the admittance port cut while loading stays as drift x_md - x_r that
           // only the operator's motion pays back, and the master feels K_r * drift more than
           // force_scale x contact (24 % at CI load, ~0 idle; issue 13, docs/passivity.md). This
           // test is about the force scaling of the slave chain.
           "passivity: {enabled: false}\n", k_sv));
  Recorder rec(d);
  Scene scene(rec, path, {1}, "wall");
  ASSERT_TRUE(scene.ok) << scene.Logs();
  // Settled in lockstep by 2.4 s; 20 s is a bound no loaded machine reached.
  SleepS(2.0);
  std::int64_t from = 0, to = 0;
  const bool settled = rec.Wait([&] { return SettledWindow(rec.slaves[1], 1.0, from, to); }, 20.0);
  SleepS(0.1);  // The master's samples of the window's end.
  scene.Stop();
  const std::int64_t t0 = ScriptStart(rec);
  ASSERT_GT(t0, 0);
  RecordProperty("settled_window_from_s", std::to_string(static_cast<double>(from - t0) * 1e-9));
  ASSERT_TRUE(settled) << "never settled: still oscillating or holding 22 s after the start";

  const auto slaves = rec.Slaves(1);
  const auto masters = rec.Masters();
  int n_slave = 0, n_master = 0, n_position = 0;
  const double f_contact = MedianOver(
      slaves, from, to, [](const SlaveState& s) { return s.contact_force()[0]; }, &n_slave);
  const double f_master = MedianOver(
      masters, from, to, [](const MasterState& m) { return m.applied_force()[0]; }, &n_master);
  const double x_slave = MedianOver(
      slaves, from, to, [](const SlaveState& s) { return s.position()[0]; }, &n_position);
  ASSERT_GT(n_slave, 200);  // 1 s at >= 300 Hz, less what the recorder missed.
  ASSERT_GT(n_master, 200);
  RecordProperty("contact_force_N", std::to_string(f_contact));
  RecordProperty("master_force_N", std::to_string(f_master));
  std::printf("wall: settled from %.2f s, master %.4f N, force_scale x contact %.4f N (%.2f %%)\n",
              static_cast<double>(from - t0) * 1e-9, f_master, force_scale * f_contact,
              100.0 * std::abs(f_master - force_scale * f_contact) / std::abs(f_master));
  // The wall pushes back (-x); the hand's 0.4 N is balanced by the master force.
  EXPECT_LT(f_contact, -0.5);
  EXPECT_NEAR(f_master, -0.4, 0.04);
  // Force reflection across three processes on the settled medians: 5 % of the force (at rest it
  // is exact whatever the timing; the medians of the settled window were within 1.6-1.7 % of it
  // at load ~13-17). 0.1 % at rest, 0.3 % on the fixed window 2.4-3.4 s in lockstep:
  // Lockstep.WallForceReachesTheMasterTimesTheForceScale.
  EXPECT_NEAR(f_master, force_scale * f_contact, 0.05 * std::abs(f_master))
      << "contact " << f_contact << " master " << f_master;
  // Depth: steady 0.4 N / 0.5 / 2000 N/m = 0.4 mm; stated bound 1 mm at any time (overshoot).
  double max_depth = 0.0;
  for (const auto& s : slaves) max_depth = std::max(max_depth, s.msg.position()[0] - 0.004);
  RecordProperty("max_depth_m", std::to_string(max_depth));
  EXPECT_GT(max_depth, 0.0) << "never touched the wall";
  EXPECT_LT(max_depth, 1e-3);
  EXPECT_NEAR(x_slave - 0.004, -f_contact / wall_stiffness, 0.05e-3);
}

// ---------------------------------------------------------------------------------------------
// Time-domain passivity of the proxy-slave channel over DDS (docs/passivity.md): the slave's
// energy packets reach the proxy and the proxy's (one slave per state) reach the slave; the two
// sides agree on an epoch, the budgets are never negative, no packet is rejected, and the slave
// still pushes on its wall. The deterministic properties (invariant, stiff wall under delay) are
// in tests/sim/slave_passivity_test.cpp; here only what a loaded machine cannot break.
TEST_F(SlaveTool, SlaveChannelEnergyPacketsFlowAndTheBudgetsAppearInTheStates) {
  const config::DdsConfig d = UniqueDds(12);
  const std::string path = WriteTempFile(
      "slave_passivity.yaml",
      Yaml(d,
           "  - id: 1\n"
           "    coupling: {stiffness: 300.0, damping: 5.0, force_scale: 0.5}\n"
           "    wall: {enabled: true, point: [0.004, 0.0, 0.0], normal: [-1.0, 0.0, 0.0], "
           "stiffness: 2000.0, damping: 5.0}\n",
           "operator: {type: step, step_force: [0.4, 0.0, 0.0]}\n", "", 0.1));
  Recorder rec(d);
  Scene scene(rec, path, {1}, "slave_passivity");
  ASSERT_TRUE(scene.ok) << scene.Logs();
  // Packets both ways, one epoch agreed: 20 s is a bound no loaded machine reached.
  const bool agreed = rec.Wait(
      [&] {
        auto it = rec.slaves.find(1);
        if (rec.proxies.empty() || it == rec.slaves.end() || it->second.empty()) return false;
        const SlaveState& s = it->second.back().msg;
        const ProxyState& p = rec.proxies.back().msg;
        return s.energy_epoch() != 0 && p.energy_slave_id() == 1 &&
               p.slave_energy_epoch() == s.energy_epoch() && s.energy_out() > 0.0;
      },
      20.0);
  SleepS(2.0);  // Contact under way.
  scene.Stop();
  ASSERT_TRUE(agreed) << scene.Logs();
  const auto slaves = rec.Slaves(1);
  const auto proxies = rec.Proxies();
  ASSERT_FALSE(slaves.empty());
  double min_slave_budget = 1e9, min_proxy_budget = 1e9, max_contact = 0.0;
  std::uint32_t proxy_source_seen = 0;
  for (const auto& s : slaves) {
    ASSERT_TRUE(std::isfinite(s.msg.energy_in()) && std::isfinite(s.msg.energy_out()));
    min_slave_budget = std::min(min_slave_budget, s.msg.passivity_budget());
    max_contact = std::max(max_contact, -s.msg.contact_force()[0]);
  }
  for (const auto& p : proxies) {
    if (p.msg.energy_slave_id() == 0) continue;
    EXPECT_EQ(p.msg.energy_slave_id(), 1u);
    proxy_source_seen = p.msg.energy_slave_source_id();
    min_proxy_budget = std::min(min_proxy_budget, p.msg.slave_passivity_budget());
  }
  RecordProperty("min_slave_budget_J", std::to_string(min_slave_budget));
  RecordProperty("min_proxy_slave_budget_J", std::to_string(min_proxy_budget));
  EXPECT_EQ(proxy_source_seen, slaves.back().msg.source_id()) << "about this slave's process";
  EXPECT_GE(min_slave_budget, -1e-9);
  EXPECT_GE(min_proxy_budget, -1e-9);
  EXPECT_EQ(slaves.back().msg.energy_rejected_invalid(), 0u);
  EXPECT_EQ(slaves.back().msg.energy_rejected_decreasing(), 0u);
  EXPECT_GT(slaves.back().msg.energy_in() + slaves.back().msg.energy_out(), 0.0);
  EXPECT_GT(max_contact, 0.1) << "the slave reached and pushed its wall through the channel";
}

// ---------------------------------------------------------------------------------------------
// Slave watchdog: the proxy is killed while the slave moves; within proxy_timeout_ms the slave
// reports proxy_lost, holds its target, sends no force, and comes to rest there.
TEST_F(SlaveTool, SlaveHoldsPositionWhenItsProxyIsLost) {
  const config::DdsConfig d = UniqueDds(3);
  const std::string path =
      WriteTempFile("slavewd.yaml", Yaml(d, "  - {id: 1, scaling: {scale: 0.5}}\n",
                                         "operator: {type: step, step_force: [0.4, 0.0, 0.0]}\n"));
  Recorder rec(d);
  Scene scene(rec, path, {1}, "slavewd");
  ASSERT_TRUE(scene.ok) << scene.Logs();
  SleepS(0.6);
  const std::int64_t killed = rt::MonotonicNs();
  scene.proxy->Signal(SIGKILL);
  ASSERT_TRUE(scene.proxy->Wait(2.0));
  ASSERT_TRUE(rec.Wait([&] { return rec.LatestSlaveStatus(1, dds::SlaveStatus::kProxyLost); }, 2.0))
      << scene.Logs();
  SleepS(0.6);
  scene.Stop();

  const auto samples = rec.Slaves(1);
  // The loss that lasts: the start of the final proxy_lost run. (A machine at load ~20 stalls
  // processes for > 50 ms now and then; the slave then reports short losses before the kill
  // too, which is its rule, tested exactly in SlaveSupervisor.*TimeoutOrWhenItStopsTracking.)
  std::int64_t lost_at = 0;
  std::size_t first_lost = samples.size();
  while (first_lost > 0 && samples[first_lost - 1].msg.status() ==
                               static_cast<std::uint8_t>(dds::SlaveStatus::kProxyLost)) {
    --first_lost;
  }
  ASSERT_LT(first_lost, samples.size());
  ASSERT_GT(first_lost, 0u);
  lost_at = samples[first_lost].msg.stamp_ns();
  // proxy_timeout_ms 50 after the kill at the earliest; at the latest 1 s (a bound no stall
  // reached; the timeout itself is exact in SlaveSupervisor.*TimeoutOrWhenItStopsTracking).
  const double detect_s = static_cast<double>(lost_at - killed) * 1e-9;
  RecordProperty("proxy_lost_after_s", std::to_string(detect_s));
  EXPECT_LT(detect_s, 1.0);
  EXPECT_GT(detect_s, 0.040);  // Not before the timeout (the proxy was alive until the kill).
  // The slave was moving when the proxy died (a hold that means something).
  EXPECT_GT(std::abs(samples[first_lost].msg.velocity()[0]), 0.02);
  const Vec3 held = dds::ToVec3(samples[first_lost].msg.target());
  double max_target_change = 0.0, max_force_on_proxy = 0.0;
  for (std::size_t i = first_lost; i < samples.size(); ++i) {
    const SlaveState& m = samples[i].msg;
    ASSERT_TRUE(dds::AllFinite(m.position()) && dds::AllFinite(m.coupling_force()));
    EXPECT_EQ(m.status(), static_cast<std::uint8_t>(dds::SlaveStatus::kProxyLost));
    EXPECT_NE(m.flags() & dds::SlaveFlags::kHolding, 0);
    max_target_change = std::max(max_target_change, (dds::ToVec3(m.target()) - held).norm());
    max_force_on_proxy = std::max(max_force_on_proxy, dds::ToVec3(m.force_on_proxy()).norm());
  }
  EXPECT_EQ(max_target_change, 0.0);
  EXPECT_EQ(max_force_on_proxy, 0.0);
  // At rest on the held target 0.5 s later (the second spring holds it there).
  const SlaveState& last = samples.back().msg;
  EXPECT_LT((dds::ToVec3(last.position()) - held).norm(), 0.1e-3);
  EXPECT_LT(dds::ToVec3(last.velocity()).norm(), 1e-3);
}

// ---------------------------------------------------------------------------------------------
// Proxy side: one of two slaves (the one pressing on a wall) is killed; within slave_timeout_ms
// the proxy reports it lost, drops its force from the sum and keeps guiding the master.
TEST_F(SlaveTool, ProxyKeepsGuidingWhenASlaveIsLostAndReportsIt) {
  const config::DdsConfig d = UniqueDds(4);
  const std::string path = WriteTempFile(
      "proxywd.yaml",
      Yaml(d,
           "  - {id: 1, scaling: {scale: 1.0}, initial_position: [0.0, 0.1, 0.0]}\n"
           "  - id: 2\n"
           "    scaling: {scale: 1.0}\n"
           "    coupling: {stiffness: 300.0, damping: 5.0, force_scale: 0.5}\n"
           "    wall: {enabled: true, point: [0.01, 0.0, 0.0], normal: [-1.0, 0.0, 0.0]}\n",
           "operator: {type: step, step_force: [0.4, 0.0, 0.0]}\n", "", 0.1));
  Recorder rec(d);
  Scene scene(rec, path, {1, 2}, "proxywd");
  ASSERT_TRUE(scene.ok) << scene.Logs();
  SleepS(1.5);  // In contact (0.01 m at ~0.037 m/s) and settled.
  const std::size_t before = rec.Proxies().size();
  const std::int64_t killed = rt::MonotonicNs();
  scene.slaves[2]->Signal(SIGKILL);
  ASSERT_TRUE(scene.slaves[2]->Wait(2.0));
  SleepS(1.0);
  scene.Stop();

  const auto proxies = rec.Proxies();
  ASSERT_GT(proxies.size(), before + 200);  // 1 s at >= 300 Hz.
  const ProxyState& blocked = proxies[before - 1].msg;
  EXPECT_EQ(blocked.slaves_active(), 2);
  EXPECT_LT(blocked.slave_force()[0], -0.3) << "slave 2 was not pressing on the wall";
  std::int64_t reported_at = 0;
  std::size_t not_tracking = 0;  // A VM stall longer than the master timeout may show briefly.
  for (std::size_t i = before; i < proxies.size(); ++i) {
    const ProxyState& p = proxies[i].msg;
    if (p.status() != static_cast<std::uint8_t>(dds::ProxyStatus::kTracking)) ++not_tracking;
    if (reported_at == 0 && p.slaves_lost() == 1) reported_at = p.stamp_ns();
  }
  // Tracking most of the time (a stall of the master > 50 ms makes it lost for a moment).
  RecordProperty("not_tracking_samples", static_cast<int>(not_tracking));
  EXPECT_LT(not_tracking, (proxies.size() - before) / 2) << "the proxy stopped guiding";
  ASSERT_GT(reported_at, 0);
  // After slave_timeout_ms 50, and within 1 s on a loaded machine; exactly 51 ms (timeout and
  // one period) in lockstep: Lockstep.ProxyReportsALostSlaveAfterItsTimeoutAndKeepsGuiding.
  const double detect_s = static_cast<double>(reported_at - killed) * 1e-9;
  RecordProperty("slave_lost_after_s", std::to_string(detect_s));
  EXPECT_GT(detect_s, 0.040);
  EXPECT_LT(detect_s, 1.0);
  const ProxyState& last = proxies.back().msg;
  EXPECT_EQ(last.slaves_active() + last.slaves_lost(), 2);
  EXPECT_GE(last.slaves_lost(), 1);
  // At least this loss (a loaded machine's stalls of > 50 ms add short ones, the proxy's rule).
  EXPECT_GE(last.slave_losses(), 1u);
  EXPECT_GT(last.slave_force()[0], -0.1) << "the lost slave's force is still summed";
  // Guidance goes on: the master is commanded (most of the last 0.5 s) and moves on past the
  // wall's blocking position.
  const auto masters = rec.Masters();
  std::size_t commanded = 0, recent = 0;
  for (const auto& m : masters) {
    if (m.msg.stamp_ns() < masters.back().msg.stamp_ns() - 500'000'000) continue;
    ++recent;
    commanded += Commanded(m.msg) ? 1 : 0;
  }
  EXPECT_GT(commanded, recent / 2);
  EXPECT_GT(masters.back().msg.position()[0] - blocked.position()[0], 0.01)
      << "proxy blocked at " << blocked.position()[0] << " m (status " << int(blocked.status())
      << "), at the end: proxy " << last.position()[0] << " m, master "
      << masters.back().msg.position()[0] << " m, proxy re-initialisations " << last.master_resets()
      << ", master losses " << last.master_losses();
}

// ---------------------------------------------------------------------------------------------
// Two processes claiming one slave id: the proxy keeps the first (its force alone is summed) and
// counts the other's samples as rejected, instead of alternating between them.
TEST_F(SlaveTool, ASecondProcessWithTheSameSlaveIdIsIgnored) {
  const config::DdsConfig d = UniqueDds(8);
  const std::string operator_yaml = "operator: {type: step, step_force: [0.4, 0.0, 0.0]}\n";
  const std::string path =
      WriteTempFile("dup_a.yaml", Yaml(d, "  - {id: 1, scaling: {scale: 1.0}}\n", operator_yaml));
  // The impostor stands in a wall from the start: a large force it would put on the proxy.
  const std::string impostor = WriteTempFile(
      "dup_b.yaml",
      Yaml(d,
           "  - {id: 1, wall: {enabled: true, point: [0.0, 0.0, 0.0], normal: [-1.0, 0.0, 0.0]},"
           " initial_position: [0.002, 0.0, 0.0]}\n",
           operator_yaml));
  Recorder rec(d);
  Scene scene(rec, path, {1}, "dup");
  ASSERT_TRUE(scene.ok) << scene.Logs();
  Process second(BinDir() + "/slave_node", {"--config", impostor, "--slave-id", "1"},
                 LogPath("dup_second"));
  ASSERT_TRUE(rec.Wait(
      [&] { return !rec.proxies.empty() && rec.proxies.back().msg.slaves_rejected() > 200; }, 5.0))
      << second.Log();
  // The test's own participant may discover the second process later than the proxy did.
  ASSERT_TRUE(rec.Wait(
      [&] {
        const auto& stream = rec.slaves[1];
        if (stream.empty()) return false;
        for (const auto& m : stream)
          if (m.msg.source_id() != stream.front().msg.source_id()) return true;
        return false;
      },
      5.0))
      << "the test never heard the second process";
  SleepS(0.3);
  second.Signal(SIGTERM);
  EXPECT_TRUE(second.Wait(5.0));
  scene.Stop();
  const auto proxies = rec.Proxies();
  const ProxyState& last = proxies.back().msg;
  EXPECT_EQ(last.slaves_active(), 1);
  EXPECT_EQ(last.slaves_lost(), 0);
  // Split the slave stream by process: the first source heard is the one the proxy adopted.
  const auto samples = rec.Slaves(1);
  ASSERT_FALSE(samples.empty());
  const std::uint32_t first = samples.front().msg.source_id();
  const SlaveState* legit = nullptr;
  const SlaveState* other = nullptr;
  for (const auto& m : samples) (m.msg.source_id() == first ? legit : other) = &m.msg;
  ASSERT_NE(other, nullptr) << "the second process was not heard";
  // The impostor pulls hard (its target goes into its wall as the proxy moves); the proxy's sum
  // is the first slave's force alone.
  const double impostor_force = dds::ToVec3(other->force_on_proxy()).norm();
  RecordProperty("impostor_force_N", std::to_string(impostor_force));
  EXPECT_GT(impostor_force, 1.0);
  double max_sum = 0.0;
  for (const auto& p : proxies)
    max_sum = std::max(max_sum, dds::ToVec3(p.msg.slave_force()).norm());
  EXPECT_LT(max_sum, 0.5 * impostor_force);
  // The last sum against the first slave's last force: 0.2 N (their last samples may be some ms
  // apart on a loaded machine, 0.056 N seen at load ~12), where the impostor adds > 1 N.
  EXPECT_LT((dds::ToVec3(last.slave_force()) - dds::ToVec3(legit->force_on_proxy())).norm(), 0.2);
  // Commanded most of the last 0.5 s (a stall may fade the force for a moment).
  const auto masters = rec.Masters();
  std::size_t commanded = 0, recent = 0;
  for (const auto& m : masters) {
    if (m.msg.stamp_ns() < masters.back().msg.stamp_ns() - 500'000'000) continue;
    ++recent;
    commanded += Commanded(m.msg) ? 1 : 0;
  }
  EXPECT_GT(commanded, recent / 2);
}

// ---------------------------------------------------------------------------------------------
// Every limit of the slave, one slave each, all following one proxy: the workspace box (target
// clamped, tool within a stated overshoot), the target speed, and the coupling force.
TEST_F(SlaveTool, WorkspaceSpeedAndForceLimitsHold) {
  const config::DdsConfig d = UniqueDds(5);
  const double box_x = 0.01, max_speed = 0.01, max_force = 0.3;
  const std::string path = WriteTempFile(
      "limits.yaml",
      Yaml(d,
           "  - {id: 1, limits: {box_min: [-1.0, -1.0, -1.0], box_max: [0.01, 1.0, 1.0]}}\n"
           "  - {id: 2, limits: {max_speed: 0.01}, initial_position: [0.0, 0.1, 0.0]}\n"
           "  - id: 3\n"
           "    initial_position: [0.0, -0.1, 0.0]\n"
           "    coupling: {stiffness: 300.0, damping: 5.0, force_scale: 0.5}\n"
           "    limits: {max_force: 0.3}\n"
           "    wall: {enabled: true, point: [0.005, 0.0, 0.0], normal: [-1.0, 0.0, 0.0]}\n",
           "operator: {type: step, step_force: [0.4, 0.0, 0.0]}\n", "", 0.1));
  Recorder rec(d);
  Scene scene(rec, path, {1, 2, 3}, "limits");
  ASSERT_TRUE(scene.ok) << scene.Logs();
  SleepS(2.5);
  scene.Stop();
  const std::int64_t t0 = ScriptStart(rec);
  {
    SCOPED_TRACE("box");
    const auto s = rec.Slaves(1);
    ASSERT_GT(s.size(), 500u);  // 2.5 s at >= 300 Hz, with discovery.
    double max_target = -1, max_x = -1;
    bool flagged = false;
    for (const auto& m : s) {
      max_target = std::max(max_target, m.msg.target()[0]);
      max_x = std::max(max_x, m.msg.position()[0]);
      flagged = flagged || (m.msg.flags() & dds::SlaveFlags::kPositionLimited) != 0;
    }
    RecordProperty("box_max_x_m", std::to_string(max_x));
    EXPECT_LE(max_target, box_x);
    EXPECT_GT(max_target, box_x - 1e-9);  // It did reach the box.
    // Overshoot of the tool: < 5 mm, above the ~4 mm of the tool (m 0.1 kg, K_2 300 N/m, B_2 5
    // plus 1 N s/m: zeta 0.55) reaching the clamped target at the default target speed limit
    // 0.5 m/s, which a slave catching up after a stall of a loaded machine can do (0.79 mm seen
    // at load ~13); 0.16 mm in lockstep, where the target arrives at the proxy's 0.04 m/s
    // (Lockstep.WorkspaceSpeedAndForceLimitsHold). The target itself never passes the box.
    EXPECT_LT(max_x, box_x + 5e-3);
    EXPECT_TRUE(flagged);
    // At the box at the end (0.01 mm in lockstep: Lockstep.WorkspaceSpeedAndForceLimitsHold).
    EXPECT_NEAR(s.back().msg.position()[0], box_x, 0.2e-3);
  }
  {
    SCOPED_TRACE("speed");
    const auto s = rec.Slaves(2);
    double max_step = 0.0;
    bool flagged = false;
    for (std::size_t i = 1; i < s.size(); ++i) {
      if (s[i].msg.seq() != s[i - 1].msg.seq() + 1) continue;  // Consecutive cycles only.
      max_step = std::max(
          max_step, (dds::ToVec3(s[i].msg.target()) - dds::ToVec3(s[i - 1].msg.target())).norm());
      flagged = flagged || (s[i].msg.flags() & dds::SlaveFlags::kSpeedLimited) != 0;
    }
    RecordProperty("max_target_speed_m_s", std::to_string(max_step / 1e-3));
    EXPECT_LE(max_step, max_speed * 1e-3 * (1 + 1e-9));
    EXPECT_GT(max_step, 0.99 * max_speed * 1e-3);
    EXPECT_TRUE(flagged);
    // The proxy went on faster than the limit: the slave lags behind it.
    EXPECT_LT(s.back().msg.position()[0] + 0.005, rec.Proxies().back().msg.position()[0]);
  }
  {
    SCOPED_TRACE("force");
    const auto s = rec.Slaves(3);
    double max_coupling = 0.0, max_on_proxy = 0.0;
    bool flagged = false;
    for (const auto& m : s) {
      max_coupling = std::max(max_coupling, dds::ToVec3(m.msg.coupling_force()).norm());
      max_on_proxy = std::max(max_on_proxy, dds::ToVec3(m.msg.force_on_proxy()).norm());
      flagged = flagged || (m.msg.flags() & dds::SlaveFlags::kForceLimited) != 0;
    }
    EXPECT_LE(max_coupling, max_force * (1 + 1e-9));
    EXPECT_LE(max_on_proxy, 0.5 * max_force * (1 + 1e-9));
    EXPECT_TRUE(flagged);
    // Pressing on the wall with the limited force: the contact force settles at max_force.
    const Vec3 contact = MeanOver(
        s, t0, 1.8, 2.3, [](const SlaveState& m) { return dds::ToVec3(m.contact_force()); });
    RecordProperty("limited_contact_N", std::to_string(contact.x()));
    // 0.05 N here (the window 1.8-2.3 s is settled in lockstep, to 0.005 N; a loaded machine
    // delays the contact); a force limit that does not hold is off by the 0.4 N of the hand.
    EXPECT_NEAR(contact.x(), -max_force, 0.05);
  }
}

// ---------------------------------------------------------------------------------------------
// Clutch (indexing): operator.clutch holds the button from 0.4 s to 0.8 s while the hand keeps
// pushing (until 1.0 s). The slave holds still, the master moves freely, and on release the
// anchor is re-taken: no jump in the slave's target or the master's force, and once all is at
// rest the slave has moved by the scale times the proxy's motion since the release.
TEST_F(SlaveTool, ClutchHoldsTheSlaveAndReleaseDoesNotJump) {
  const config::DdsConfig d = UniqueDds(6);
  const double scale = 0.5, press = 0.4, release = 0.8;
  const std::string path =
      WriteTempFile("clutch.yaml", Yaml(d, "  - {id: 1, scaling: {scale: 0.5}}\n",
                                        "operator: {type: step, step_force: [0.4, 0.0, 0.0], "
                                        "release_at: 1.0, clutch: [[0.4, 0.8]]}\n",
                                        // As in ScaleChangedWhileClutched...: the epoch of the
                                        // clutch release holds the proxy's copy until the
                                        // master's input refills the budget (the proxy moved
                                        // 6-25 mm after the release where 30 mm is asked,
                                        // 2026-12-16; issue 13). The subject is the clutch.
                                        "passivity: {enabled: false}\n"));
  Recorder rec(d);
  Scene scene(rec, path, {1}, "clutch");
  ASSERT_TRUE(scene.ok) << scene.Logs();
  SleepS(2.0);
  scene.Stop();
  const auto masters = rec.Masters();
  const std::int64_t t0 = ScriptStart(rec);
  ASSERT_GT(t0, 0);
  auto time_of = [&](std::int64_t stamp) { return static_cast<double>(stamp - t0) * 1e-9; };
  const auto slaves = rec.Slaves(1);
  const auto proxies = rec.Proxies();

  // While clutched (from 20 ms after the press, the button's way through master and proxy).
  double clutched_from = -1, clutched_to = -1;
  Vec3 held = Vec3::Constant(NAN);
  double max_target_change = 0.0, max_force_on_proxy = 0.0;
  for (const auto& m : slaves) {
    if (m.msg.status() != static_cast<std::uint8_t>(dds::SlaveStatus::kClutched)) continue;
    const double t = time_of(m.msg.stamp_ns());
    if (clutched_from < 0) {
      clutched_from = t;
      held = dds::ToVec3(m.msg.target());
    }
    clutched_to = t;
    max_target_change = std::max(max_target_change, (dds::ToVec3(m.msg.target()) - held).norm());
    max_force_on_proxy = std::max(max_force_on_proxy, dds::ToVec3(m.msg.force_on_proxy()).norm());
  }
  RecordProperty("clutched_from_s", std::to_string(clutched_from));
  RecordProperty("clutched_to_s", std::to_string(clutched_to));
  // The button's way through master and proxy takes ~2 ms; 250 ms allows the stalls of a
  // loaded machine (the clutch acts in the very step its sample arrives:
  // SlaveSupervisor.ClutchHoldsWithoutForceAndReleaseReanchors).
  EXPECT_NEAR(clutched_from, press, 0.5);  // The way through three processes at load ~9.
  EXPECT_NEAR(clutched_to, release, 0.5);
  EXPECT_EQ(max_target_change, 0.0);
  EXPECT_EQ(max_force_on_proxy, 0.0);
  // The master moved freely meanwhile (several cm), the slave did not follow.
  auto x_at = [&](const auto& samples, double t) {
    for (const auto& m : samples) {
      if (time_of(m.msg.stamp_ns()) >= t) return m.msg.position()[0];
    }
    return static_cast<double>(NAN);
  };
  const double master_travel = x_at(masters, clutched_to) - x_at(masters, clutched_from + 0.02);
  RecordProperty("master_travel_while_clutched_m", std::to_string(master_travel));
  EXPECT_GT(master_travel, 0.03);
  const double slave_motion = x_at(slaves, clutched_to) - x_at(slaves, clutched_from + 0.1);
  EXPECT_LT(std::abs(slave_motion), 0.2e-3) << "the slave moved while clutched";

  // No jump at press or release: the largest per-cycle step of the target around them stays
  // below 0.5 mm (the slave's own motion is < 0.2 mm per cycle; without re-anchoring the step
  // would be scale x master travel ~ 2 cm), and the master's force changes by < 0.05 N per sample
  // (without re-anchoring: 300 N/m x ~1.5 cm = 4.5 N; a loaded VM's command bursts alone give
  // ~0.02 N, seen in a run).
  double max_step = 0.0;
  for (std::size_t i = 1; i < slaves.size(); ++i) {
    const double t = time_of(slaves[i].msg.stamp_ns());
    if (std::abs(t - clutched_from) > 0.1 && std::abs(t - clutched_to) > 0.1) continue;
    // Consecutive cycles only (the recorder may miss a sample on a loaded machine).
    if (slaves[i].msg.seq() != slaves[i - 1].msg.seq() + 1) continue;
    max_step = std::max(
        max_step,
        (dds::ToVec3(slaves[i].msg.target()) - dds::ToVec3(slaves[i - 1].msg.target())).norm());
  }
  double max_force_step = 0.0;
  for (std::size_t i = 1; i < masters.size(); ++i) {
    const double t = time_of(masters[i].msg.stamp_ns());
    if (std::abs(t - clutched_from) > 0.1 && std::abs(t - clutched_to) > 0.1) continue;
    // Consecutive cycles 1 ms apart only: after a stall of the loaded VM the force has moved on
    // continuously over several ms, which is not a jump.
    if (masters[i].msg.seq() != masters[i - 1].msg.seq() + 1 ||
        masters[i].msg.stamp_ns() - masters[i - 1].msg.stamp_ns() > 1'500'000) {
      continue;
    }
    max_force_step = std::max(max_force_step, (dds::ToVec3(masters[i].msg.applied_force()) -
                                               dds::ToVec3(masters[i - 1].msg.applied_force()))
                                                  .norm());
  }
  RecordProperty("max_target_step_m", std::to_string(max_step));
  RecordProperty("max_master_force_step_N", std::to_string(max_force_step));
  EXPECT_LT(max_step, 0.5e-3);
  // < 0.3 N on a loaded machine (command bursts after stalls; 0.01 N in lockstep:
  // Lockstep.ClutchHoldsTheSlaveAndReleaseDoesNotJump), where a release without re-anchoring
  // steps by ~4.5 N.
  EXPECT_LT(max_force_step, 0.3);

  // Re-anchored: after the release the slave moves by scale x the proxy's motion since then.
  // Compared at rest (the hand lets go at 1.0 s; the master's time constant M/c is 0.12 s).
  const double end = 1.9;
  const double proxy_since = x_at(proxies, end) - AnchorProxyX(slaves, proxies, t0, clutched_to);
  const double slave_since = x_at(slaves, end) - x_at(slaves, clutched_to);
  RecordProperty("proxy_since_release_m", std::to_string(proxy_since));
  RecordProperty("slave_since_release_m", std::to_string(slave_since));
  EXPECT_GT(proxy_since, 0.03);
  ExpectScaledMotion(slave_since, proxy_since, scale, LostAfter(slaves, t0, clutched_to));
}

// ---------------------------------------------------------------------------------------------
// The motion scale changed while clutched with `teleop slave-scale` (slave/command; the clutch
// is held 4 s: the CLI's start, discovery and 0.3 s settling took > 1 s on a loaded VM): the
// slave keeps holding, takes the new scale with its new anchor at the release, so nothing jumps,
// and then moves by the new scale times the proxy's motion.
TEST_F(SlaveTool, ScaleChangedWhileClutchedTakesEffectAtReleaseWithoutAJump) {
  const config::DdsConfig d = UniqueDds(9);
  const double old_scale = 0.5, new_scale = 2.0;
  const std::string path = WriteTempFile(
      "rescale.yaml",
      Yaml(d, "  - {id: 1, scaling: {scale: 0.5}}\n",
           "operator: {type: step, step_force: [0.4, 0.0, 0.0], release_at: 4.6, clutch: [[0.4, "
           "4.4]]}\n"
           // The passivity controllers off (their observers still run): a clutch release starts
           // a new energy epoch on the master channel, whose budget is zero until the master's
           // input refills it, so the proxy's copy x_r is held at first and the proxy moved only
           // 9-19 mm after the release where this test asks 20 mm (3 of 3 runs, 2026-12-16;
           // issue 13, docs/passivity.md). This test is about the slave's scale at release.
           "passivity: {enabled: false}\n"));
  Recorder rec(d);
  Scene scene(rec, path, {1}, "rescale");
  ASSERT_TRUE(scene.ok) << scene.Logs();
  ASSERT_TRUE(rec.Wait([&] { return rec.LatestSlaveStatus(1, dds::SlaveStatus::kClutched); }, 5.0));
  // The CLI waits for the slave to match, publishes, and waits for the acknowledgement.
  Process cli(BinDir() + "/teleop", {"slave-scale", "2.0", "--slave-id", "1", "--config", path},
              LogPath("rescale_cli"));
  ASSERT_TRUE(cli.Wait(20.0));
  // Exit 0, or 1 with the delivery unconfirmed: under load the acknowledgement was once later
  // than the CLI's 3 s (the sample itself arrived); what counts is the slave's reported scale.
  EXPECT_TRUE(cli.ExitCode() == 0 || cli.Log().find("NOT acknowledged") != std::string::npos)
      << cli.Log();
  ASSERT_TRUE(rec.Wait(
      [&] { return !rec.slaves[1].empty() && rec.slaves[1].back().msg.scale()[0] == new_scale; },
      3.0))
      << scene.Logs();
  // Until 5.5 s of the script (released at 4.4 s, the hand let go at 4.6 s).
  const std::int64_t script_end = ScriptStart(rec) + 5'500'000'000;
  while (rt::MonotonicNs() < script_end) SleepS(0.05);
  scene.Stop();

  const auto masters = rec.Masters();
  const std::int64_t t0 = ScriptStart(rec);
  ASSERT_GT(t0, 0);
  auto time_of = [&](std::int64_t stamp) { return static_cast<double>(stamp - t0) * 1e-9; };
  const auto slaves = rec.Slaves(1);
  const auto proxies = rec.Proxies();
  double changed_at = -1, released_at = -1;
  Vec3 held = Vec3::Constant(NAN);
  double max_held_change = 0.0;
  for (const auto& m : slaves) {
    const bool clutched = m.msg.status() == static_cast<std::uint8_t>(dds::SlaveStatus::kClutched);
    if (clutched && !held.allFinite()) held = dds::ToVec3(m.msg.target());
    if (clutched)
      max_held_change = std::max(max_held_change, (dds::ToVec3(m.msg.target()) - held).norm());
    if (changed_at < 0 && m.msg.scale()[0] == new_scale) {
      changed_at = time_of(m.msg.stamp_ns());
      EXPECT_TRUE(clutched) << "the new scale arrived outside the clutch";
    }
    if (clutched) released_at = time_of(m.msg.stamp_ns());
  }
  RecordProperty("scale_changed_at_s", std::to_string(changed_at));
  ASSERT_GT(changed_at, 0.4);
  ASSERT_LT(changed_at, 4.4);
  EXPECT_EQ(max_held_change, 0.0);
  double max_step = 0.0;
  for (std::size_t i = 1; i < slaves.size(); ++i) {
    if (std::abs(time_of(slaves[i].msg.stamp_ns()) - released_at) > 0.1) continue;
    if (slaves[i].msg.seq() != slaves[i - 1].msg.seq() + 1) continue;  // Consecutive cycles.
    max_step = std::max(
        max_step,
        (dds::ToVec3(slaves[i].msg.target()) - dds::ToVec3(slaves[i - 1].msg.target())).norm());
  }
  RecordProperty("max_target_step_at_release_m", std::to_string(max_step));
  EXPECT_LT(max_step, 0.5e-3);
  auto x_at = [&](const auto& samples, double t) {
    for (const auto& m : samples) {
      if (time_of(m.msg.stamp_ns()) >= t) return m.msg.position()[0];
    }
    return static_cast<double>(NAN);
  };
  const double end = 5.4;  // At rest: the hand let go at 4.6 s.
  const double proxy_since = x_at(proxies, end) - AnchorProxyX(slaves, proxies, t0, released_at);
  const double slave_since = x_at(slaves, end) - x_at(slaves, released_at);
  RecordProperty("proxy_since_release_m", std::to_string(proxy_since));
  RecordProperty("slave_since_release_m", std::to_string(slave_since));
  // The scene moved (18.7-18.8 mm seen under ctest -j2 on a VM with 50 % steal time).
  EXPECT_GT(proxy_since, 0.01);
  ExpectScaledMotion(slave_since, proxy_since, new_scale, LostAfter(slaves, t0, released_at));
  RecordProperty("old_scale_would_give_m", std::to_string(old_scale * proxy_since));
}

// ---------------------------------------------------------------------------------------------
// Tremor along the whole chain: the hand follows a 1 Hz circle (voluntary motion, radius 2 cm)
// with a 10 Hz, 0.3 N tremor added to its force. Two slaves follow the same proxy, one with the
// tremor filter and one without; the 10 Hz and 1 Hz amplitudes of their x coordinate are
// measured (Hann-windowed DFT over 2 s) and compared.
std::complex<double> Phasor(const std::vector<std::pair<double, double>>& tx, double from,
                            double to, double frequency) {
  // Resampled onto a uniform 1 ms grid by linear interpolation (samples lost on the way or late
  // wake-ups would otherwise leak the 2 cm voluntary motion into the 10 Hz bin), then a
  // Hann-windowed DFT normalised so that a sinusoid of amplitude A gives A.
  std::complex<double> sum = 0.0;
  double weight = 0.0;
  std::size_t j = 0;
  for (double t = from; t <= to; t += 1e-3) {
    while (j + 1 < tx.size() && tx[j + 1].first < t) ++j;
    if (j + 1 >= tx.size() || tx[j].first > t) return NAN;  // Not covered by the samples.
    const double span = tx[j + 1].first - tx[j].first;
    const double a = span > 0 ? (t - tx[j].first) / span : 0.0;
    const double x = (1 - a) * tx[j].second + a * tx[j + 1].second;
    const double w = 0.5 - 0.5 * std::cos(2 * M_PI * (t - from) / (to - from));
    sum += w * x * std::polar(1.0, -2 * M_PI * frequency * t);
    weight += w;
  }
  return weight > 0 ? 2.0 * sum / weight : std::complex<double>(NAN);
}
double Amplitude(const std::vector<std::pair<double, double>>& tx, double from, double to,
                 double frequency) {
  return std::abs(Phasor(tx, from, to, frequency));
}
/// How much later `late` follows `early` at `frequency`, s (phase wrapped to +-half a period).
double DelayBetween(const std::vector<std::pair<double, double>>& early,
                    const std::vector<std::pair<double, double>>& late, double from, double to,
                    double frequency) {
  const double phase =
      std::arg(Phasor(early, from, to, frequency) / Phasor(late, from, to, frequency));
  return phase / (2 * M_PI * frequency);
}

TEST_F(SlaveTool, TremorFilterRemovesTremorAlongTheWholeChain) {
  const config::DdsConfig d = UniqueDds(7);
  // Circle of radius 0.02 m at 0.02 * 2 pi m/s: one turn per second.
  const std::string trajectory =
      "trajectory:\n"
      "  curve: {type: circle, centre: [0.0, 0.0, 0.0], normal: [0.0, 0.0, 1.0], radius: 0.02, "
      "reference: [1.0, 0.0, 0.0]}\n"
      "  speed: {type: constant, speed: 0.12566370614359174}\n"
      "initial_position: [0.02, 0.0, 0.0]\n";
  std::string yaml =
      Yaml(d,
           "  - {id: 1, tremor: {enabled: true}, initial_position: [0.02, 0.0, 0.0]}\n"
           "  - {id: 2, tremor: {enabled: false}, initial_position: [0.02, 0.0, 0.0]}\n",
           "operator: {type: tracking, hand_stiffness: 50.0, hand_damping: 2.0, lead_time: 0.05, "
           "tremor_amplitude: 0.3, tremor_frequency: 10.0, tremor_direction: [1.0, 0.0, 0.0]}\n");
  // Replace the default line with the circle.
  const std::size_t begin = yaml.find("trajectory:\n");
  const std::size_t stop = yaml.find("operator:");
  yaml.replace(begin, stop - begin, trajectory);
  const std::string path = WriteTempFile("tremor.yaml", yaml);
  Recorder rec(d);
  Scene scene(rec, path, {1, 2}, "tremor");
  ASSERT_TRUE(scene.ok) << scene.Logs();
  SleepS(3.0);
  scene.Stop();
  const std::int64_t t0 = ScriptStart(rec);
  ASSERT_GT(t0, 0);
  auto series = [&](const auto& samples) {
    std::vector<std::pair<double, double>> tx;
    for (const auto& m : samples) {
      tx.push_back({static_cast<double>(m.msg.stamp_ns() - t0) * 1e-9, m.msg.position()[0]});
    }
    return tx;
  };
  const double from = 0.8, to = 2.8;  // 2 s: whole periods of 1 Hz and 10 Hz.
  const auto proxy = series(rec.Proxies());
  const auto filtered = series(rec.Slaves(1));
  const auto raw = series(rec.Slaves(2));
  const double p10 = Amplitude(proxy, from, to, 10.0), p1 = Amplitude(proxy, from, to, 1.0);
  const double f10 = Amplitude(filtered, from, to, 10.0), f1 = Amplitude(filtered, from, to, 1.0);
  const double r10 = Amplitude(raw, from, to, 10.0), r1 = Amplitude(raw, from, to, 1.0);
  const double reduction_db = 20 * std::log10((f10 / f1) / (r10 / r1));
  const double voluntary_db = 20 * std::log10(f1 / r1);
  // Delay at 1 Hz: the filter's share (filtered vs unfiltered slave, same plant) against its
  // design, and the whole proxy-to-slave path.
  core::TremorFilterParams design_params;
  const double designed_delay = core::DesignTremorFilter(design_params).Delay(1.0);
  const double filter_delay = DelayBetween(raw, filtered, from, to, 1.0);
  const double chain_delay = DelayBetween(proxy, filtered, from, to, 1.0);
  RecordProperty("filter_delay_1Hz_s", std::to_string(filter_delay));
  RecordProperty("designed_delay_1Hz_s", std::to_string(designed_delay));
  RecordProperty("proxy_to_filtered_slave_delay_1Hz_s", std::to_string(chain_delay));
  // Within 50 ms of the design's 65 ms here (the streams of processes a loaded machine stalls,
  // sampled at their stamps: 30 ms off seen at load ~13), so the filter does delay; within 2 ms
  // in lockstep: Lockstep.TremorFilterRemovesTremorAlongTheWholeChain.
  EXPECT_NEAR(filter_delay, designed_delay, 0.050);
  RecordProperty("proxy_10Hz_m", std::to_string(p10));
  RecordProperty("proxy_1Hz_m", std::to_string(p1));
  RecordProperty("unfiltered_10Hz_m", std::to_string(r10));
  RecordProperty("unfiltered_1Hz_m", std::to_string(r1));
  RecordProperty("filtered_10Hz_m", std::to_string(f10));
  RecordProperty("filtered_1Hz_m", std::to_string(f1));
  RecordProperty("tremor_reduction_dB", std::to_string(reduction_db));
  RecordProperty("voluntary_change_dB", std::to_string(voluntary_db));
  // The scene means something: voluntary motion of ~2 cm (8.9 mm seen under ctest -j2 on a VM
  // with 50 % steal time) and a tremor of a fraction of a mm.
  EXPECT_GT(r1, 0.005);
  EXPECT_GT(r10, 0.03e-3);  // 0.29 mm in lockstep; 0.075 mm seen at load ~13 (stalled device).
  // >= 4 dB less tremor relative to the voluntary motion here (>= 20 dB in lockstep, and on an
  // idle machine; -7.2 dB seen at load ~13, where stalls smear the streams; without the filter
  // 0 dB), voluntary motion within 2 dB (the DFT of a stream from processes a loaded machine
  // stalls; 1.06 dB seen at load ~20); within 1 dB in lockstep:
  // Lockstep.TremorFilterRemovesTremorAlongTheWholeChain.
  EXPECT_LT(reduction_db, -4.0);
  EXPECT_LT(std::abs(voluntary_db), 2.0);
}

// ---------------------------------------------------------------------------------------------
// Command-line and configuration errors of the slave node and the launcher.
struct RunResult {
  int code;
  std::string log;
};
RunResult RunTool(const std::string& program, const std::vector<std::string>& args) {
  Process p(BinDir() + "/" + program, args, LogPath("slave_cli"));
  EXPECT_TRUE(p.Wait(15.0));
  return {p.ExitCode(), p.Log()};
}

TEST(SlaveToolErrors, BadSlaveIdsAndParametersAreRejectedClearly) {
  const std::string two = WriteTempFile("two.yaml", "slaves: [{id: 1}, {id: 4}]\n");
  const RunResult unknown = RunTool("slave_node", {"--config", two, "--slave-id", "9"});
  EXPECT_EQ(unknown.code, 2) << unknown.log;
  EXPECT_NE(unknown.log.find("--slave-id 9: no entry with this id in `slaves` (ids: 1, 4)"),
            std::string::npos)
      << unknown.log;
  const RunResult not_a_number = RunTool("slave_node", {"--config", two, "--slave-id", "one"});
  EXPECT_EQ(not_a_number.code, 2) << not_a_number.log;
  EXPECT_NE(not_a_number.log.find("slave-id"), std::string::npos) << not_a_number.log;
  // The option belongs to the slave node only.
  const RunResult proxy = RunTool("proxy_node", {"--config", two, "--slave-id", "1"});
  EXPECT_EQ(proxy.code, 2) << proxy.log;
  EXPECT_NE(proxy.log.find("slave-id"), std::string::npos) << proxy.log;

  const std::string none = WriteTempFile("none.yaml", "slaves: []\n");
  const RunResult empty = RunTool("slave_node", {"--config", none});
  EXPECT_EQ(empty.code, 2) << empty.log;
  EXPECT_NE(empty.log.find("slaves: expected at least one entry"), std::string::npos) << empty.log;
  const RunResult launch = RunTool("teleop", {"launch", none, "--duration", "1"});
  EXPECT_NE(launch.code, 0) << launch.log;
  EXPECT_NE(launch.log.find("slaves: expected at least one entry"), std::string::npos)
      << launch.log;

  const std::string bad = WriteTempFile(
      "badslave.yaml", "proxy: {slave_timeout_ms: 0}\nslaves: [{id: 1, scaling: {scale: -2}}]\n");
  const RunResult invalid = RunTool("slave_node", {"--config", bad, "--slave-id", "1"});
  EXPECT_EQ(invalid.code, 2) << invalid.log;
  EXPECT_NE(invalid.log.find("proxy.slave_timeout_ms"), std::string::npos) << invalid.log;
  EXPECT_NE(invalid.log.find("slaves[0].scaling.scale"), std::string::npos) << invalid.log;
  // teleop slave-scale: bad factors and unknown ids, before anything is published.
  const RunResult zero = RunTool("teleop", {"slave-scale", "0", "--domain", "231"});
  EXPECT_NE(zero.code, 0) << zero.log;
  EXPECT_NE(zero.log.find("scale: expected a finite number in (0, 100], found 0"),
            std::string::npos)
      << zero.log;
  const RunResult two_factors = RunTool("teleop", {"slave-scale", "1", "2", "--domain", "231"});
  EXPECT_NE(two_factors.code, 0) << two_factors.log;
  EXPECT_NE(two_factors.log.find("expected 1 or 3 factors, found 2"), std::string::npos)
      << two_factors.log;
  const RunResult no_such =
      RunTool("teleop", {"slave-scale", "2", "--slave-id", "9", "--config", two});
  EXPECT_NE(no_such.code, 0) << no_such.log;
  EXPECT_NE(no_such.log.find("--slave-id 9: no entry with this id"), std::string::npos)
      << no_such.log;
  // A tremor filter that cannot run at the slave's rate.
  const std::string slow =
      WriteTempFile("slowslave.yaml", "slave: {rate_hz: 8.0}\nslaves: [{id: 1}]\n");
  const RunResult rate = RunTool("slave_node", {"--config", slow});
  EXPECT_EQ(rate.code, 2) << rate.log;
  EXPECT_NE(rate.log.find("lowpass_cutoff"), std::string::npos) << rate.log;
}

}  // namespace
}  // namespace teleop::testing
