// Time-domain passivity over a delayed network (issue 13, docs/passivity.md): master_node in one
// DDS domain, proxy_node and slave_node in another, and a relay in this test process that takes
// master/state from the first and force_command from the second and writes each into the other
// domain D ms later (constant delay, order kept). Nothing of the production path is changed: the
// nodes run as shipped, only their domains differ.
//
// Scene: config/slave_wall.yaml (stiff wall at the slave, a 0.4 N push, let go later). With the
// passivity controllers off the delayed coupling pumps energy into the device (a limit cycle
// held by the force limit); with them on the observed channel energy never goes below -1e-9 J
// and the device does no net work on the hand. Bounds: the energy invariant holds by
// construction at every sample whatever the timing; the energy pumped without TDPA is tens of
// times the tolerance of the run with it.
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
#include <cstdlib>
#include <deque>
#include <fstream>
#include <functional>
#include <memory>
#include <mutex>
#include <regex>
#include <sstream>
#include <thread>
#include <vector>

namespace teleop::testing {
namespace {

using namespace teleop_msgs::msg;

/// Takes `Msg` from one participant and writes it on another `delay_ns` after its arrival, from
/// its own thread (never from the listener). `tap` sees every sample on arrival.
template <typename Msg>
class DelayedForward {
 public:
  DelayedForward(dds::Participant& from, dds::Participant& to, std::int64_t delay_ns,
                 std::function<void(const Msg&)> tap = {})
      : delay_ns_(delay_ns), tap_(std::move(tap)) {
    writer_ = to.MakeWriter<Msg>();
    reader_ = from.MakeReader<Msg>([this](const Msg& m) {
      if (tap_) tap_(m);
      std::lock_guard<std::mutex> lock(mutex_);
      queue_.push_back({rt::MonotonicNs() + delay_ns_, m});
    });
    thread_ = std::thread([this] { Run(); });
  }
  ~DelayedForward() {
    reader_.reset();
    stop_ = true;
    thread_.join();
    writer_.reset();
  }

 private:
  struct Pending {
    std::int64_t release_ns;
    Msg msg;
  };
  void Run() {
    while (!stop_) {
      bool have = false;
      Msg msg;
      {
        std::lock_guard<std::mutex> lock(mutex_);
        if (!queue_.empty() && queue_.front().release_ns <= rt::MonotonicNs()) {
          msg = queue_.front().msg;
          queue_.pop_front();
          have = true;
        }
      }
      if (have) {
        writer_->Write(msg);
      } else {
        std::this_thread::sleep_for(std::chrono::microseconds(100));
      }
    }
  }
  const std::int64_t delay_ns_;
  std::function<void(const Msg&)> tap_;
  std::mutex mutex_;
  std::deque<Pending> queue_;
  std::unique_ptr<dds::Writer<Msg>> writer_;
  std::unique_ptr<dds::Reader<Msg>> reader_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

/// config/slave_wall.yaml with its domain, namespace, passivity switch and release time replaced.
std::string SceneYaml(int domain, const std::string& name_space, bool tdpa, double release_s) {
  std::ifstream in(SourceDir() + "/config/slave_wall.yaml");
  std::stringstream ss;
  ss << in.rdbuf();
  std::string text = ss.str();
  text = std::regex_replace(text, std::regex(R"(dds: \{[^}]*\})"),
                            "dds: {domain: " + std::to_string(domain) +
                                ", namespace: " + name_space + ", udp_only: true}");
  text = std::regex_replace(text, std::regex(R"(release_at: [0-9.]+)"),
                            "release_at: " + std::to_string(release_s));
  text += std::string("passivity: {enabled: ") + (tdpa ? "true" : "false") + "}\n";
  return text;
}

struct MasterRow {
  std::int64_t stamp_ns;
  double force_x, velocity_x, position_x;
  double power;  // applied_force . velocity, W: the device's power into the hand and mass.
  std::uint32_t epoch;
  double in, out;  // Total input (packet + reserve) and output at the master's port, J.
  bool commanded, active, alarm;
  double damping;
};
struct ProxyRow {
  std::int64_t stamp_ns;
  std::uint32_t epoch;
  double in, out;
};

struct RunResult {
  bool ok = false;
  std::string logs;
  double device_work = 0.0;    ///< J, integral of F.v at the device while commanded.
  double min_channel = 1e300;  ///< J, smallest observed channel energy (same epoch).
  int channel_samples = 0;
  double late_force_p2p = 0.0;     ///< N, force x peak-to-peak in the last second after release.
  double contact_force_p2p = 0.0;  ///< N, in [2, release) s.
  double active_share = 0.0;       ///< Share of commanded samples with the master's PC active.
  double max_damping = 0.0;        ///< N s/m.
  std::uint32_t alarms = 0;        ///< MasterState.passivity_alarms at the end.
  double late_speed = 0.0;         ///< Largest |v| in the last 0.5 s, m/s.
};

RunResult RunScene(bool tdpa, double delay_ms, int offset) {
  RunResult r;
  const int domain_m = 20 + static_cast<int>((getpid() + 2 * offset + 211) % 200);
  const int domain_p = 20 + (domain_m - 20 + 1) % 200;
  const std::string ns = "dl" + std::to_string(getpid()) + "_" + std::to_string(offset);
  constexpr double kRelease = 4.0, kEnd = 5.5;  // s of the operator's script.
  const std::string tag = std::string(tdpa ? "on" : "off") + std::to_string(offset);
  const std::string config_m =
      WriteTempFile("delay_m_" + tag + ".yaml", SceneYaml(domain_m, ns, tdpa, kRelease));
  const std::string config_p =
      WriteTempFile("delay_p_" + tag + ".yaml", SceneYaml(domain_p, ns, tdpa, kRelease));
  config::DdsConfig dm, dp;
  dm.domain = domain_m;
  dm.name_space = ns;
  dp.domain = domain_p;
  dp.name_space = ns;

  std::mutex mutex;
  std::vector<MasterRow> masters;
  std::vector<ProxyRow> proxies;
  bool slave_hears_proxy = false;
  std::uint32_t alarms = 0;
  {
    dds::Participant pm(dm, "teleop_delay_relay_m"), pp(dp, "teleop_delay_relay_p");
    const auto delay_ns = static_cast<std::int64_t>(delay_ms * 1e6);
    DelayedForward<MasterState> forward(pm, pp, delay_ns, [&](const MasterState& m) {
      const double power = dds::ToVec3(m.applied_force()).dot(dds::ToVec3(m.velocity()));
      std::lock_guard<std::mutex> lock(mutex);
      masters.push_back({m.stamp_ns(), m.applied_force()[0], m.velocity()[0], m.position()[0],
                         power, m.energy_epoch(), m.energy_in() + m.energy_reserve(),
                         m.energy_out(),
                         m.status() == static_cast<std::uint8_t>(dds::MasterStatus::kCommanded),
                         m.passivity_active(), m.passivity_alarm(), m.passivity_damping()});
      alarms = m.passivity_alarms();
    });
    DelayedForward<ForceCommand> backward(pp, pm, delay_ns);
    auto proxy_reader = pp.MakeReader<ProxyState>([&](const ProxyState& s) {
      std::lock_guard<std::mutex> lock(mutex);
      proxies.push_back({s.stamp_ns(), s.energy_epoch(), s.energy_in(), s.energy_out()});
    });
    auto slave_reader = pp.MakeReader<SlaveState>([&](const SlaveState& s) {
      std::lock_guard<std::mutex> lock(mutex);
      slave_hears_proxy = slave_hears_proxy || s.proxy_seq() != 0;
    });
    const std::string log = "/tmp/teleop_it_" + std::to_string(getpid()) + "_delay_" + tag;
    Process slave(BinDir() + "/slave_node", {"--config", config_p, "--slave-id", "1"},
                  log + "_slave.log");
    Process proxy(BinDir() + "/proxy_node", {"--config", config_p}, log + "_proxy.log");
    const auto wait = [&](auto pred, double timeout_s) {
      const std::int64_t until = rt::MonotonicNs() + static_cast<std::int64_t>(timeout_s * 1e9);
      while (rt::MonotonicNs() < until) {
        {
          std::lock_guard<std::mutex> lock(mutex);
          if (pred()) return true;
        }
        SleepS(0.01);
      }
      return false;
    };
    r.ok = wait([&] { return slave_hears_proxy; }, 10.0);
    std::unique_ptr<Process> master;
    std::int64_t t0 = 0;
    if (r.ok) {
      master = std::make_unique<Process>(BinDir() + "/master_node",
                                         std::vector<std::string>{"--config", config_m},
                                         log + "_master.log");
      r.ok = wait(
          [&] {
            for (const MasterRow& m : masters) {
              if (m.commanded) {
                t0 = m.stamp_ns;
                return true;
              }
            }
            return false;
          },
          15.0);
    }
    if (r.ok) {
      // The master's clock runs from its first commanded cycle; record until kEnd of it.
      const double left = kEnd - static_cast<double>(rt::MonotonicNs() - t0) * 1e-9;
      if (left > 0.0) SleepS(left);
    }
    for (Process* p : {master.get(), &proxy, &slave}) {
      if (p != nullptr && p->running()) p->Signal(SIGTERM);
    }
    for (Process* p : {master.get(), &proxy, &slave}) {
      if (p != nullptr) p->Wait(5.0);
    }
    r.logs = (master ? master->Log() : "") + proxy.Log() + slave.Log();
    proxy_reader.reset();
    slave_reader.reset();
    if (!r.ok) return r;

    std::lock_guard<std::mutex> lock(mutex);
    std::sort(masters.begin(), masters.end(),
              [](const MasterRow& a, const MasterRow& b) { return a.stamp_ns < b.stamp_ns; });
    std::sort(proxies.begin(), proxies.end(),
              [](const ProxyRow& a, const ProxyRow& b) { return a.stamp_ns < b.stamp_ns; });
    double late_min = 1e300, late_max = -1e300, contact_min = 1e300, contact_max = -1e300;
    int commanded = 0, active = 0;
    std::size_t j = 0;
    for (std::size_t i = 0; i < masters.size(); ++i) {
      const MasterRow& m = masters[i];
      const double t = static_cast<double>(m.stamp_ns - t0) * 1e-9;
      if (t < 0.0 || t > kEnd) continue;
      if (m.commanded) {
        ++commanded;
        if (m.active) ++active;
        if (i + 1 < masters.size()) {
          // The force is held from this sample to the next.
          const double dt = static_cast<double>(masters[i + 1].stamp_ns - m.stamp_ns) * 1e-9;
          r.device_work += m.power * std::min(dt, 0.01);
        }
      }
      r.max_damping = std::max(r.max_damping, m.damping);
      if (t >= kEnd - 1.0) {
        late_min = std::min(late_min, m.force_x);
        late_max = std::max(late_max, m.force_x);
      }
      if (t >= kEnd - 0.5) r.late_speed = std::max(r.late_speed, std::abs(m.velocity_x));
      if (t >= 2.0 && t < kRelease) {
        contact_min = std::min(contact_min, m.force_x);
        contact_max = std::max(contact_max, m.force_x);
      }
      // The channel's energy: the master's port now and the proxy's at its latest state stamped
      // no later, in the same epoch (each side's budget uses only older values of the other).
      while (j + 1 < proxies.size() && proxies[j + 1].stamp_ns <= m.stamp_ns) ++j;
      if (j < proxies.size() && proxies[j].stamp_ns <= m.stamp_ns && proxies[j].epoch == m.epoch &&
          m.epoch != 0) {
        const double e = m.in + proxies[j].in - m.out - proxies[j].out;
        r.min_channel = std::min(r.min_channel, e);
        ++r.channel_samples;
      }
    }
    r.late_force_p2p = late_max - late_min;
    r.contact_force_p2p = contact_max - contact_min;
    r.active_share = commanded > 0 ? static_cast<double>(active) / commanded : 0.0;
    r.alarms = alarms;
  }
  return r;
}

void Print(const char* name, double delay_ms, const RunResult& r) {
  std::printf(
      "%s at %.0f ms one-way: device work %+.4f J, min channel energy %.3g J (%d "
      "samples), contact force p-p %.3f N, late force p-p %.3f N, late |v| %.4f m/s, PC "
      "active %.1f %%, max damping %.2f N s/m, alarms %u\n",
      name, delay_ms, r.device_work, r.min_channel, r.channel_samples, r.contact_force_p2p,
      r.late_force_p2p, r.late_speed, 100.0 * r.active_share, r.max_damping, r.alarms);
}

TEST(DelayedTdpa, StiffContactPumpsEnergyWithoutTdpaAndStaysPassiveWithIt) {
  CleanSharedMemory();
  // One-way: the 60 ms round trip of a long network. TELEOP_DELAY_MS measures another delay
  // by hand (the same bounds held at 5, 30 and 200 ms on 2026-12-16).
  const char* env = std::getenv("TELEOP_DELAY_MS");
  const double kDelayMs = env != nullptr ? std::atof(env) : 30.0;
  const RunResult off = RunScene(false, kDelayMs, 0);
  ASSERT_TRUE(off.ok) << off.logs;
  Print("TDPA off", kDelayMs, off);
  const RunResult on = RunScene(true, kDelayMs, 1);
  ASSERT_TRUE(on.ok) << on.logs;
  Print("TDPA on", kDelayMs, on);

  // Without the controllers: the delayed coupling is active. The observer sees the channel
  // output energy it never received, the device does net work on the hand, and the alarm rises.
  EXPECT_LT(off.min_channel, -0.01);
  EXPECT_GT(off.device_work, 0.05);
  EXPECT_GT(off.alarms, 0u);

  // With them: the observed energy of the channel never below -1e-9 J at any sample, the device
  // pumps no net energy into the hand, and it is still at the end.
  EXPECT_GT(on.channel_samples, 2000);
  EXPECT_GE(on.min_channel, -1e-9);
  EXPECT_LE(on.device_work, 0.005);
  EXPECT_LE(on.max_damping, 20.0 + 1e-9);  // passivity.max_damping.
  EXPECT_LT(on.late_force_p2p, 0.5 * off.late_force_p2p);
}

}  // namespace
}  // namespace teleop::testing
