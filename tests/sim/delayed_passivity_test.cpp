// Time-domain passivity over a delayed channel, in the lockstep simulator (issue 13, item 3):
// simulated master, spring-damper hand, the proxy engine and a slave with a stiff wall behind
// seeded delay lines. Every run is deterministic.
#include <teleop/sim/delayed_run.hpp>

#include <teleop/config/sim_params.hpp>
#include <teleop/recording/trajectory.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>

namespace teleop::sim {
namespace {

config::TeleopConfig LoadShipped(const std::string& name) {
  return config::LoadConfigFile(std::string(TELEOP_TEST_SOURCE_DIR) + "/config/" + name);
}

// The delayed run of a whole configuration file, as `teleop sim delay-sweep` runs it.
DelayedRunResult RunFile(const config::TeleopConfig& c, const DelayedRunOptions& o) {
  return RunDelayed(config::SimParamsFor(c), *recording::BuildGuidanceField(c.trajectory), o);
}

config::TeleopConfig WallConfig(double stiffness) {
  config::TeleopConfig c = LoadShipped("slave_wall.yaml");
  c.slaves.front().wall.stiffness = stiffness;
  return c;
}

// The push of issue 13: the hand's set point moves at 0.1 m/s for 25 mm into the wall (the tool
// meets it after ~20 mm), is held, and the hand lets go at `release`.
DelayedRunOptions WallPush(double delay, bool tdpa, double release, double duration) {
  DelayedRunOptions o;
  o.duration = duration;
  o.with_slave = true;
  o.forward.delay = o.backward.delay = delay;
  o.forward.seed = 11;
  o.backward.seed = 12;
  o.passivity.enabled = tdpa;
  o.hand.push_speed = 0.1;
  o.hand.push_distance = 0.025;
  o.hand.start_at = 2.0 * delay + 0.05;  // The operator pushes once the link is up.
  o.hand.release_at = release;
  return o;
}

struct Summary {
  double min_master_budget = 1e300, min_proxy_budget = 1e300, min_channel = 1e300;
  double min_slave_budgets = 1e300, min_slave_channel = 1e300;
  double max_device_work = -1e300, final_device_work = 0.0, max_force = 0.0;
  double max_late_speed = 0.0;                     // |v_m| from release + 2 s on.
  double master_active = 0.0, proxy_active = 0.0;  // Share of the samples.
  double contact_time = -1.0;
};

Summary Summarise(const DelayedRunResult& r, double release) {
  Summary s;
  for (const DelayedSample& x : r.samples) {
    s.min_master_budget = std::min(s.min_master_budget, x.master_budget);
    s.min_proxy_budget = std::min(s.min_proxy_budget, x.proxy_budget);
    if (x.same_epoch) s.min_channel = std::min(s.min_channel, x.channel_energy);
    s.min_slave_budgets = std::min({s.min_slave_budgets, x.slave_budget, x.proxy_slave_budget});
    if (x.slave_same_epoch)
      s.min_slave_channel = std::min(s.min_slave_channel, x.slave_channel_energy);
    s.max_device_work = std::max(s.max_device_work, x.device_work);
    s.max_force = std::max(s.max_force, x.device_force.norm());
    s.master_active += x.master_pc_active ? 1.0 : 0.0;
    s.proxy_active += x.proxy_pc_active ? 1.0 : 0.0;
    if (s.contact_time < 0.0 && x.contact_force.norm() > 0.0) s.contact_time = x.time;
    if (release >= 0.0 && x.time >= release + 2.0) {
      s.max_late_speed = std::max(s.max_late_speed, x.master_velocity.norm());
    }
  }
  s.final_device_work = r.samples.back().device_work;
  s.master_active /= static_cast<double>(r.samples.size());
  s.proxy_active /= static_cast<double>(r.samples.size());
  return s;
}

// ---- The baseline: without TDPA the delayed coupling is active. -------------------------------

TEST(DelayedPassivity, WithoutTdpaTheDelayedWallIsUnstable) {
  // Issue 13 measured a limit cycle from 4 ms one-way on slave_wall.yaml. At 1 ms it is stable;
  // from 5 ms on the channel generates energy (W < 0) and the device pumps it into the hand, and
  // the master keeps moving after the hand let go (the limit cycle held by the force limit).
  const double release = 3.0;
  const Summary stable =
      Summarise(RunFile(WallConfig(2000.0), WallPush(0.001, false, release, 5.5)), release);
  EXPECT_LT(stable.max_late_speed, 1e-3);
  for (double delay : {0.005, 0.05}) {
    SCOPED_TRACE(delay);
    const Summary s =
        Summarise(RunFile(WallConfig(2000.0), WallPush(delay, false, release, 5.5)), release);
    EXPECT_LT(s.min_channel, -0.1);       // J: the channel created energy.
    EXPECT_GT(s.final_device_work, 0.1);  // J pumped into the hand.
    EXPECT_GT(s.max_late_speed, 0.1);     // m/s, 2 s after release: still oscillating.
    EXPECT_GE(s.max_force, config::TeleopConfig{}.master.force_limit - 1e-9);  // Saturated.
  }
}

// ---- The energy invariant. --------------------------------------------------------------------

struct LinkCase {
  double delay, jitter, loss, burst_probability;
};

void ExpectInvariant(const DelayedRunResult& r) {
  const Summary s = Summarise(r, -1.0);
  EXPECT_GE(s.min_master_budget, -1e-9);
  EXPECT_GE(s.min_proxy_budget, -1e-9);
  EXPECT_GE(s.min_channel, -1e-9);
  EXPECT_GE(s.min_slave_budgets, -1e-9);
  EXPECT_GE(s.min_slave_channel, -1e-9);
}

TEST(DelayedPassivity, ObservedChannelEnergyNeverNegativeWithDelayJitterAndLoss) {
  // 1-DOF along x into the stiff wall and back, 1 to 200 ms one-way, with jitter (packets
  // reordered), 10-50 % independent loss and 200 ms bursts, on both channels.
  const double delays[] = {0.001, 0.005, 0.01, 0.02, 0.05, 0.1, 0.2};
  int index = 0;
  std::uint64_t bursts = 0;
  for (double delay : delays) {
    for (int variant = 0; variant < 2; ++variant) {
      SCOPED_TRACE("delay " + std::to_string(delay) + " variant " + std::to_string(variant));
      DelayedRunOptions o = WallPush(delay, true, 2.5, 3.5);
      for (LinkParams* link : {&o.forward, &o.backward, &o.slave_forward, &o.slave_backward}) {
        link->delay = link == &o.forward || link == &o.backward ? delay : 0.002;
        link->jitter = 0.5 * link->delay;
        link->loss = variant == 0 ? 0.1 : 0.5;
        link->burst_probability = variant == 0 ? 0.002 : 0.001;  // 200 ms bursts.
        link->burst_length = 0.2;
        link->seed = 100 + static_cast<std::uint64_t>(index++);
      }
      const DelayedRunResult r = RunFile(WallConfig(20000.0), o);
      ExpectInvariant(r);
      bursts += r.forward.lost_burst + r.backward.lost_burst;
      if (delay >= 0.005) {
        EXPECT_GT(r.forward.reordered, 0u);
        // Out-of-order packets were rejected as decreasing, never credited.
        EXPECT_GT(r.proxy_link.rejected_decreasing + r.master_link.rejected_decreasing, 0u);
      }
    }
  }
  EXPECT_GT(bursts, 1000u);  // Packets lost in bursts over all runs.
}

TEST(DelayedPassivity, ObservedChannelEnergyNeverNegativeIn3D) {
  // The passive fixture of demo.yaml on its circle, the hand moving along a diagonal.
  config::TeleopConfig c = LoadShipped("demo.yaml");
  for (double delay : {0.001, 0.01, 0.05, 0.2}) {
    SCOPED_TRACE(delay);
    DelayedRunOptions o;
    o.duration = 3.0;
    o.forward.delay = o.backward.delay = delay;
    o.forward.jitter = o.backward.jitter = 0.3 * delay;
    o.forward.loss = o.backward.loss = 0.2;
    o.backward.seed = 7;
    o.hand.axis = core::Vec3(1.0, -1.0, 0.5).normalized();
    o.hand.profile = HandParams::Profile::kSine;
    o.hand.amplitude = 0.03;
    o.hand.frequency = 1.0;
    const DelayedRunResult r = RunFile(c, o);
    ExpectInvariant(r);
    // The motion is really 3-D at the proxy.
    double z = 0.0;
    for (const DelayedSample& x : r.samples) z = std::max(z, std::abs(x.proxy_copy.z()));
    EXPECT_GT(z, 1e-3);
  }
}

// ---- Stiff wall. ------------------------------------------------------------------------------

TEST(DelayedPassivity, StiffWallStaysStillAndPassiveAt10And100Ms) {
  for (double stiffness : {10e3, 50e3}) {
    for (double delay : {0.01, 0.1}) {
      SCOPED_TRACE("wall " + std::to_string(stiffness) + " N/m, delay " + std::to_string(delay));
      const double release = 5.0;
      const DelayedRunResult r =
          RunFile(WallConfig(stiffness), WallPush(delay, true, release, release + 2.5));
      const Summary s = Summarise(r, release);
      ASSERT_GT(s.contact_time, 0.0);
      ASSERT_LT(s.contact_time + 1.0, release - 0.5);
      const core::WallParams wall =
          WallConfig(stiffness).slaves.front().wall;  // A copy: the config is a temporary.
      double lo = 1e300, hi = -1e300, sum = 0.0, bounce = 0.0;
      int n = 0;
      for (const DelayedSample& x : r.samples) {
        if (x.time >= s.contact_time && x.time < release) {
          bounce = std::max(bounce, wall.normal.dot(x.slave_position - wall.point));
        }
        if (x.time < s.contact_time + 1.0 || x.time >= release) continue;
        const double f = x.device_force.norm();
        lo = std::min(lo, f);
        hi = std::max(hi, f);
        sum += f;
        ++n;
      }
      const double mean = sum / n;
      EXPECT_GT(mean, 0.1);               // N: the wall is felt.
      EXPECT_LT(hi - lo, 0.1 * mean);     // Peak-to-peak after 1 s of contact.
      EXPECT_LT(bounce, 1e-3);            // m: no bounce off the wall.
      EXPECT_LT(s.max_late_speed, 1e-3);  // m/s, from 2 s after release.
      RecordProperty("max_device_work_J", std::to_string(s.max_device_work));
      // Net energy into the hand: <= 0 within 1 mJ (see docs/passivity.md: the observer books
      // the held force times v T, the device does f . dx; the difference is second order).
      EXPECT_LT(s.max_device_work, 1e-3);
      EXPECT_LT(s.final_device_work, 1e-3);
      ExpectInvariant(r);
    }
  }
}

// ---- Transparency at 1 ms and drift. -----------------------------------------------------------

DelayedRunOptions Sine(double delay, bool tdpa) {
  DelayedRunOptions o;
  o.duration = 5.0;
  o.forward.delay = o.backward.delay = delay;
  o.passivity.enabled = tdpa;
  o.hand.profile = HandParams::Profile::kSine;
  o.hand.amplitude = 0.05;  // 1 Hz, 5 cm, two cycles, then held still at the start.
  o.hand.frequency = 1.0;
  o.hand.cycles = 2.0;
  o.hand.start_at = 2.0 * delay + 0.05;
  return o;
}

struct Transparency {
  double master_active, proxy_active, rms_error_ratio;
};

// A 1 Hz, 5 cm sine in free motion at 1 ms one-way, TDPA on against TDPA off.
Transparency MeasureTransparency() {
  const config::TeleopConfig c = LoadShipped("slave_wall.yaml");  // Freehand, K_r = 100 N/m.
  const DelayedRunResult off = RunFile(c, Sine(0.001, false));
  const DelayedRunResult on = RunFile(c, Sine(0.001, true));
  double error2 = 0.0, force2 = 0.0;
  for (std::size_t i = 0; i < on.samples.size(); ++i) {
    error2 += (on.samples[i].device_force - off.samples[i].device_force).squaredNorm();
    force2 += off.samples[i].device_force.squaredNorm();
  }
  const Summary s = Summarise(on, -1.0);
  return {s.master_active, s.proxy_active, std::sqrt(error2 / std::max(force2, 1e-300))};
}

TEST(DelayedPassivity, TransparentAtOneMillisecond) {
  // The bounds: each controller active in < 1 % of the samples, RMS force error < 5 % of
  // the force without TDPA. Measured (docs/passivity.md): master 0.12 %, proxy 0 %,
  // error 0.37 %. They hold because the master's observer counts half of the simulated device's
  // damper (passivity.device_damping: each rise of the coupling force, one round trip late at the
  // master, is a small deficit the damper pays for) and keeps a 10 % local reserve; with the bare
  // channel (device_damping 0) it was 4.4 %, 18.6 % and 5.1 %.
  const Transparency t = MeasureTransparency();
  RecordProperty("master_active", std::to_string(t.master_active));
  RecordProperty("proxy_active", std::to_string(t.proxy_active));
  RecordProperty("rms_error_ratio", std::to_string(t.rms_error_ratio));
  EXPECT_LT(t.master_active, 0.01);
  EXPECT_LT(t.proxy_active, 0.01);
  EXPECT_LT(t.rms_error_ratio, 0.05);
}

TEST(DelayedPassivity, WithoutTheDampingCreditTheBareChannelIsCutMoreOften) {
  // The same run with device_damping 0: the controllers act much more (the credit is what buys
  // the transparency above, not a weaker controller).
  config::TeleopConfig c = LoadShipped("slave_wall.yaml");
  c.passivity.controller.device_damping = 0.0;
  DelayedRunOptions o = Sine(0.001, true);
  o.passivity.proxy_damping_share = 0.0;  // Nor the proxy's (docs/passivity.md).
  const DelayedRunResult on = RunFile(c, o);
  const Summary s = Summarise(on, -1.0);
  EXPECT_GT(s.master_active + s.proxy_active, 0.03);
  ExpectInvariant(on);
}

// The push of slave_wall.yaml at 1 ms one-way on both channels, with the slave (free, and into
// its wall), TDPA on against off: how often each controller acts and the RMS force error.
struct SlaveTransparency {
  double master_active = 0.0, proxy_active = 0.0, slave_active = 0.0, rms_error_ratio = 0.0;
};

SlaveTransparency MeasureSlaveTransparency(bool wall, double proxy_damping_share) {
  config::TeleopConfig c = LoadShipped("slave_wall.yaml");
  c.slaves.front().wall.enabled = wall;
  DelayedRunResult runs[2];
  for (int tdpa = 0; tdpa < 2; ++tdpa) {
    DelayedRunOptions o = WallPush(0.001, tdpa == 1, 1.5, 2.5);
    o.slave_forward.delay = o.slave_backward.delay = 0.001;
    o.passivity.proxy_damping_share = proxy_damping_share;
    runs[tdpa] = RunFile(c, o);
  }
  SlaveTransparency t;
  double error2 = 0.0, force2 = 0.0;
  const auto& on = runs[1].samples;
  for (std::size_t i = 0; i < on.size(); ++i) {
    error2 += (on[i].device_force - runs[0].samples[i].device_force).squaredNorm();
    force2 += runs[0].samples[i].device_force.squaredNorm();
    t.master_active += on[i].master_pc_active ? 1.0 : 0.0;
    t.proxy_active += on[i].proxy_pc_active ? 1.0 : 0.0;
    t.slave_active += on[i].slave_pc_active ? 1.0 : 0.0;
  }
  const double n = static_cast<double>(on.size());
  t.master_active /= n;
  t.proxy_active /= n;
  t.slave_active /= n;
  t.rms_error_ratio = std::sqrt(error2 / std::max(force2, 1e-300));
  return t;
}

TEST(DelayedPassivity, TransparentAtOneMillisecondWithASlave) {
  // Measured (docs/passivity.md, "Proxy damping credit"): free and into the wall, the proxy's
  // admittance port acts in 1.2 % of the samples, the slave channel in 0.08 / 0.28 %. The
  // proxy's admittance port is above the 1 % here (a one-way push at k_sv = 0.05); the
  // bound below is 2 % for it, 1 % for the others.
  for (bool wall : {false, true}) {
    SCOPED_TRACE(wall ? "into the wall" : "free");
    const SlaveTransparency t = MeasureSlaveTransparency(wall, 0.4);
    RecordProperty(wall ? "wall_proxy_active" : "free_proxy_active",
                   std::to_string(t.proxy_active));
    RecordProperty(wall ? "wall_slave_active" : "free_slave_active",
                   std::to_string(t.slave_active));
    EXPECT_LT(t.master_active, 0.01);
    EXPECT_LT(t.proxy_active, 0.02);
    EXPECT_LT(t.slave_active, 0.01);
    EXPECT_LT(t.rms_error_ratio, 0.05);
    // Without the proxy's damping credit the slave channel is cut far more often: the credit is
    // what buys the transparency (the slave's port was starved: 6-16 % of the samples).
    const SlaveTransparency bare = MeasureSlaveTransparency(wall, 0.0);
    EXPECT_GT(bare.slave_active, 0.04);
  }
}

TEST(DelayedPassivity, DriftClosesWithinTwoSecondsOfStopping) {
  const config::TeleopConfig c = LoadShipped("slave_wall.yaml");
  for (double delay : {0.01, 0.05, 0.1}) {
    SCOPED_TRACE(delay);
    DelayedRunOptions o = Sine(delay, true);
    const double stop = o.hand.start_at + o.hand.cycles / o.hand.frequency;
    o.duration = stop + 2.5;
    const DelayedRunResult r = RunFile(c, o);
    double drift_during = 0.0, drift_after = 0.0;
    for (const DelayedSample& x : r.samples) {
      const double d = (x.master_position - x.proxy_copy).norm();
      if (x.time < stop) drift_during = std::max(drift_during, x.drift);
      if (x.time >= stop + 2.0) drift_after = std::max(drift_after, d);
    }
    RecordProperty("drift_during_m", std::to_string(drift_during));
    EXPECT_LT(drift_after, 1e-3);
  }
}

// ---- Edge cases: reconnection and clutch. ------------------------------------------------------

TEST(DelayedPassivity, ProxyRestartAndClutchStartNewEpochsWithoutSpuriousBudget) {
  DelayedRunOptions o = WallPush(0.02, true, 4.0, 5.0);
  o.proxy_restart_at = 1.5;
  o.clutch_from = 2.5;
  o.clutch_to = 3.0;
  const DelayedRunResult r = RunFile(WallConfig(10e3), o);
  ExpectInvariant(r);
  // The restarted proxy was proposed a new epoch by the master, which it adopted.
  EXPECT_GE(r.master_link.epochs_started, 2u);
  EXPECT_EQ(r.master_link.epoch, r.proxy_link.epoch);
  EXPECT_GE(r.slave_link.epochs_started, 2u);  // Clutch release.
  EXPECT_EQ(r.slave_link.epoch, r.proxy_slave_link.epoch);
  // After the restart, the budgets never exceed what entered the channel since then: the new
  // proxy never credited the old epoch's energies.
  for (const DelayedSample& x : r.samples) {
    if (x.time > 1.5) {
      EXPECT_LE(x.proxy_budget, 1.0);
    }
  }
  // And the loop closed again: the new epoch's energies were exchanged both ways.
  EXPECT_GT(r.proxy_link.peer_in, 0.0);
  EXPECT_GT(r.master_link.peer_in + r.master_link.withheld, 0.0);
}

TEST(DelayedPassivity, DeterministicForAGivenSeed) {
  DelayedRunOptions o = WallPush(0.05, true, 1.0, 1.5);
  o.forward.loss = o.backward.loss = 0.3;
  o.forward.jitter = o.backward.jitter = 0.02;
  const DelayedRunResult a = RunFile(WallConfig(10e3), o);
  const DelayedRunResult b = RunFile(WallConfig(10e3), o);
  ASSERT_EQ(a.samples.size(), b.samples.size());
  for (std::size_t i = 0; i < a.samples.size(); ++i) {
    ASSERT_EQ(a.samples[i].device_force, b.samples[i].device_force);
  }
}

}  // namespace
}  // namespace teleop::sim
