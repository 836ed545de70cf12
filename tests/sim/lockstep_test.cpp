// The lockstep simulator running the nodes' own supervisors (sim/lockstep.hpp): the scenes of the
// multi-process tests (tests/integration/slave_test.cpp, dds_loopback_test.cpp,
// security_test.cpp) from the same configuration text, with the exact timing those tests cannot
// assert on a loaded machine. Deterministic: fixed period, seeded links.
#include <teleop/recording/trajectory.hpp>
#include <teleop/sim/lockstep.hpp>

#include <teleop/config/config.hpp>
#include <teleop/config/sim_params.hpp>
#include <teleop/core/master_plant.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <string>
#include <vector>

namespace teleop::sim {
namespace {

using core::Vec3;
constexpr double kPi = 3.14159265358979323846;

/// The configuration of tests/integration/slave_test.cpp (freehand on a long line) without DDS.
std::string SlaveYaml(const std::string& slaves_yaml, const std::string& operator_yaml,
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
         operator_yaml +
         "master: {rate_hz: 1000.0, watchdog_ms: 20.0, fade_ms: 10.0, force_limit: 3.3, "
         "stale_ms: 50.0}\n"
         "proxy: {master_timeout_ms: 50.0, slave_timeout_ms: 50.0}\n"
         "slave: {rate_hz: 1000.0, proxy_timeout_ms: 50.0}\n"
         "slaves:\n" +
         slaves_yaml;
}

struct Scene {
  explicit Scene(const std::string& yaml)
      : config(config::LoadConfigText(yaml)),
        sim(config::SimParamsFor(config), recording::BuildGuidanceField(config.trajectory)) {}
  /// The same, with the slaves' passivity controllers off (their observers still run).
  Scene(const std::string& yaml, bool slave_passivity)
      : config(config::LoadConfigText(yaml)),
        sim(WithSlavePassivity(config::SimParamsFor(config), slave_passivity),
            recording::BuildGuidanceField(config.trajectory)) {}
  static SimParams WithSlavePassivity(SimParams p, bool on) {
    for (SimSlaveParams& s : p.slaves) s.supervisor.passivity.controller.enabled = on;
    return p;
  }
  /// Runs until operator time `until` s; `each` sees every master row.
  template <typename Each>
  void RunUntil(double until, Each each) {
    while (sim.time() <= until + 1e-9) each(sim.Step());
  }
  void RunUntil(double until) {
    RunUntil(until, [](const SimSample&) {});
  }
  config::TeleopConfig config;
  LockstepSimulation sim;
};

// ---------------------------------------------------------------------------------------------
// Start-up and the rate (SecurityTest.SecureSystemRunsAt1kHz, SlaveTool.*At1kHz): the loop
// closes after the master's adoption trial, then every master state is answered by one command
// that the master accepts in the same period, and every slave steps once per period.
TEST(Lockstep, EveryMasterStateIsAnsweredAndAcceptedEveryPeriod) {
  Scene scene(SlaveYaml("  - {id: 1}\n  - {id: 2, initial_position: [0.0, 0.1, 0.0]}\n",
                        "operator: {type: step, step_force: [0.4, 0.0, 0.0]}\n"));
  // Adoption: 100 ms of consistent commands (master.adoption_ms), counted from the first one.
  EXPECT_EQ(scene.sim.startup_periods(), 100);
  scene.sim.Step();  // The period in which the loop closed (run and counted by the constructor).
  const std::uint64_t accepted0 = scene.sim.master_safety().counters.accepted;
  const std::uint64_t steps0 = scene.sim.proxy().steps;
  const std::uint64_t cycles0 = scene.sim.slave_supervisor(0).counters.cycles;
  int n = 0;
  scene.RunUntil(1.0, [&](const SimSample& s) {
    ++n;
    EXPECT_EQ(s.master_status, core::MasterSafetyStatus::kCommanded);
    EXPECT_EQ(s.tracking, core::ProxyTracking::kTracking);
  });
  EXPECT_EQ(scene.sim.proxy().steps - steps0, static_cast<std::uint64_t>(n));
  EXPECT_EQ(scene.sim.master_safety().counters.accepted - accepted0, static_cast<std::uint64_t>(n));
  EXPECT_EQ(scene.sim.master_safety().counters.superseded, 0u);
  for (int i = 0; i < 2; ++i) {
    EXPECT_EQ(scene.sim.slave_supervisor(i).counters.cycles - cycles0,
              static_cast<std::uint64_t>(n));
    EXPECT_EQ(scene.sim.slave(i).out.mode, core::SlaveMode::kFollowing);
  }
  EXPECT_EQ(scene.sim.proxy().slaves_active, 2);
}

// ---------------------------------------------------------------------------------------------
// SlaveTool.ThreeSlavesFollowOneProxyAtTheirScalesAt1kHz: at rest, each slave's displacement is
// its scale (per axis) times the proxy's displacement from the slave's anchor.
TEST(Lockstep, ThreeSlavesFollowOneProxyAtTheirScales) {
  Scene scene(SlaveYaml(
      "  - {id: 1, scaling: {scale: 0.2}}\n"
      "  - {id: 2, scaling: {scale: 1.0}, initial_position: [0.0, 0.1, 0.0]}\n"
      "  - {id: 3, scaling: {scale: [3.0, 0.2, 1.0]}, initial_position: [0.0, -0.1, 0.0]}\n",
      "operator: {type: step, step_force: [0.4, 0.2, 0.0], release_at: 0.25}\n"));
  scene.RunUntil(2.1);
  const Vec3 proxy_end = scene.sim.proxy().engine.proxy_position;
  ASSERT_GT(proxy_end.x(), 0.01);
  ASSERT_GT(proxy_end.y(), 0.004);
  const Vec3 scales[3] = {Vec3::Constant(0.2), Vec3::Constant(1.0), Vec3(3.0, 0.2, 1.0)};
  const Vec3 starts[3] = {Vec3::Zero(), Vec3(0, 0.1, 0), Vec3(0, -0.1, 0)};
  for (int i = 0; i < 3; ++i) {
    SCOPED_TRACE("slave " + std::to_string(i + 1));
    const core::SlaveSupervisorState& s = scene.sim.slave_supervisor(i);
    // Anchored once, at the proxy's reset position (the master's start), never lost.
    EXPECT_EQ(s.counters.adoptions, 1u);
    EXPECT_EQ(s.counters.proxy_losses, 0u);
    EXPECT_LT(s.channel.anchor_proxy.norm(), 1e-12);
    const Vec3 travel = scene.sim.slave(i).position - starts[i];
    const Vec3 want = scales[i].cwiseProduct(proxy_end - s.channel.anchor_proxy);
    // At rest 1.85 s after the hand let go: the second spring carries no force.
    EXPECT_LT((travel - want).norm(), 1e-4 * want.norm() + 1e-6)
        << "travel " << travel.transpose() << " expected " << want.transpose();
    EXPECT_EQ(scene.sim.slave(i).out.mode, core::SlaveMode::kFollowing);
  }
  EXPECT_EQ(scene.sim.proxy().slaves_active, 3);
  EXPECT_EQ(scene.sim.proxy().slaves_lost, 0);
}

// The three-slave push of SlaveTool.ThreeSlaves... with the passivity controllers on, against off
// (issue 13's transparency with slaves). On ideal links the proxy ends where it ends without them
// (16.6 against 16.7 mm along x, 2026-12-16). With 1 ms +- 1 ms of jitter on every link (what the
// DDS run looks like to the energy packets) it ended at 82 % of it (92 % since the slaves' ports
// count their sampled springs and the drift springs are limited, docs/passivity.md): each rise of
// the coupling force
// reaches the master one jittered round trip late (a delayed spring: about K_r times 4-6 ms =
// 0.4-0.6 N s/m of negative damping against the 0.25 N s/m credited for the device's damper), the
// proxy's admittance port shrinks 11-18 steps of the push, and after the hand lets go nobody pays
// for the drift compensation, so the master is drawn back to the proxy's copy. Over DDS the same
// scene kept 41-82 % (docs/passivity.md). The bounds guard what is reached; the goal is 100 %.
TEST(Lockstep, ThreeSlavesKeepTheirTravelWithThePassivityControllers) {
  auto travel = [](bool tdpa, double jitter) {
    const config::TeleopConfig config = config::LoadConfigText(SlaveYaml(
        "  - {id: 1, scaling: {scale: 0.2}}\n"
        "  - {id: 2, scaling: {scale: 1.0}, initial_position: [0.0, 0.1, 0.0]}\n"
        "  - {id: 3, scaling: {scale: [3.0, 0.2, 1.0]}, initial_position: [0.0, -0.1, 0.0]}\n",
        std::string("operator: {type: step, step_force: [0.4, 0.2, 0.0], release_at: 0.25}\n") +
            (tdpa ? "" : "passivity: {enabled: false}\n")));
    SimParams params = config::SimParamsFor(config);
    std::uint64_t seed = 1;
    for (SimLink* link : {&params.links.master_to_proxy, &params.links.proxy_to_master,
                          &params.links.proxy_to_slave, &params.links.slave_to_proxy}) {
      if (jitter <= 0.0) break;
      link->ideal = false;
      link->params.delay = 0.001;
      link->params.jitter = jitter;
      link->params.seed = seed++;
    }
    if (!tdpa) {
      for (SimSlaveParams& slave : params.slaves) {
        slave.supervisor.passivity.controller.enabled = false;
      }
    }
    LockstepSimulation sim(params, recording::BuildGuidanceField(config.trajectory));
    while (sim.time() <= 2.1) sim.Step();
    return Vec3(sim.proxy().engine.proxy_position);
  };
  const Vec3 ideal_off = travel(false, 0.0), ideal_on = travel(true, 0.0);
  ASSERT_GT(ideal_off.x(), 0.01);
  EXPECT_GT(ideal_on.x(), 0.97 * ideal_off.x());
  EXPECT_GT(ideal_on.y(), 0.97 * ideal_off.y());
  const Vec3 jitter_off = travel(false, 0.001), jitter_on = travel(true, 0.001);
  RecordProperty("jittered_on_over_off_x", std::to_string(jitter_on.x() / jitter_off.x()));
  EXPECT_GT(jitter_on.x(), 0.85 * jitter_off.x());
  EXPECT_GT(jitter_on.y(), 0.85 * jitter_off.y());
}
// The same push with every node at a period T of 2 or 5 ms, ideal links. Counting the slaves'
// sampled spring with the stiffness of the channel itself (force_scale K_2 S per axis, ignoring
// the tremor filter's small direct gain and the damper) made the chain sway by 1.3 m at 5 ms: the
// ports held x_r back and the drift springs (up to 900 N/m) reached the massless proxy a period
// late. With the channel's same-sample stiffness (ChannelPortStiffness) and the drift springs
// limited (n K_d T / b <= 0.3, docs/passivity.md) the push keeps most of its travel and comes to
// rest. Measured 2026-12-17: 16.21 mm (2 ms) and 15.42 mm (5 ms) against 16.88 and 17.26 off.
TEST(Lockstep, ThreeSlavesComeToRestAtLongPeriodsWithTheirSampledSpringsCounted) {
  auto run = [](double T, bool tdpa, double& sway) {
    const std::string rate = std::to_string(1.0 / T);
    std::string yaml = SlaveYaml(
        "  - {id: 1, scaling: {scale: 0.2}}\n"
        "  - {id: 2, scaling: {scale: 1.0}, initial_position: [0.0, 0.1, 0.0]}\n"
        "  - {id: 3, scaling: {scale: [3.0, 0.2, 1.0]}, initial_position: [0.0, -0.1, 0.0]}\n",
        std::string("operator: {type: step, step_force: [0.4, 0.2, 0.0], release_at: 0.25}\n") +
            (tdpa ? "" : "passivity: {enabled: false}\n"));
    auto replace = [&](const std::string& from, const std::string& to) {
      const std::size_t at = yaml.find(from);
      ASSERT_NE(at, std::string::npos) << from;
      yaml.replace(at, from.size(), to);
    };
    replace("master: {rate_hz: 1000.0", "master: {rate_hz: " + rate);
    replace("slave: {rate_hz: 1000.0", "slave: {rate_hz: " + rate);
    replace("watchdog_ms: 20.0", "watchdog_ms: " + std::to_string(4e3 * T + 20.0));
    replace("fade_ms: 10.0", "fade_ms: " + std::to_string(2e3 * T + 10.0));
    yaml += "sim: {rate_hz: " + rate + "}\n";
    const config::TeleopConfig config = config::LoadConfigText(yaml);
    SimParams params = config::SimParamsFor(config);
    if (!tdpa) {
      for (SimSlaveParams& slave : params.slaves) {
        slave.supervisor.passivity.controller.enabled = false;
      }
    }
    LockstepSimulation sim(params, recording::BuildGuidanceField(config.trajectory));
    double low = 1e9, high = -1e9;
    while (sim.time() <= 4.0) {
      sim.Step();
      const double x = sim.proxy().engine.proxy_position.x();
      EXPECT_LT(std::abs(x), 0.03) << "T " << T << " at " << sim.time() << " s";
      if (sim.time() > 3.5) {
        low = std::min(low, x);
        high = std::max(high, x);
      }
    }
    sway = high - low;
    return sim.proxy().engine.proxy_position.x();
  };
  for (const double T : {0.002, 0.005}) {
    double sway_off = 0.0, sway_on = 0.0;
    const double off = run(T, false, sway_off), on = run(T, true, sway_on);
    std::printf(
        "three-slave push at T = %.0f ms: proxy travel %.2f mm with TDPA, %.2f off; sway "
        "over the last 0.5 s %.4f mm\n",
        T * 1e3, on * 1e3, off * 1e3, sway_on * 1e3);
    ASSERT_GT(off, 0.01);
    EXPECT_GT(on, 0.85 * off) << "T " << T;
    EXPECT_LT(sway_on, 1e-5) << "T " << T << ": not at rest";
  }
}
// ---------------------------------------------------------------------------------------------
// SlaveTool.WallForceReachesTheMasterTimesTheForceScale: the master's rendered force is
// force_scale times the contact force at rest, with MasterSafety in the loop; settled (within
// 0.3 %) in the window 2.4-3.4 s, exact to 0.1 % in 4.4-5.4 s.
TEST(Lockstep, WallForceReachesTheMasterTimesTheForceScale) {
  Scene scene(SlaveYaml("  - id: 1\n"
                        "    scaling: {scale: 0.2}\n"
                        "    coupling: {stiffness: 300.0, damping: 5.0, force_scale: 0.5}\n"
                        "    wall: {enabled: true, point: [0.004, 0.0, 0.0], normal: [-1.0, 0.0, "
                        "0.0], stiffness: 2000.0, damping: 5.0}\n",
                        "operator: {type: step, step_force: [0.4, 0.0, 0.0]}\n", 0.1),
              // The slave's passivity controller off (its observer still runs), as in
              // SlaveTool.WallForceReachesTheMasterTimesTheForceScale for the master channel: at
              // rest in contact what the slave's admittance port cut while loading stays as drift
              // x_md - x_r, which only motion pays back, and the master feels force_scale K_2 S
              // drift more than force_scale x contact (5 %: 0.400 N against 0.380 N, issue 13,
              // docs/passivity.md). This test is about the force scaling of the slave chain.
              false);
  double contact_sum = 0.0, master_sum = 0.0, depth_sum = 0.0, max_depth = -1.0;
  double low = 0.0, high = -1e9, early_contact = 0.0, early_master = 0.0;
  int n = 0, early_n = 0;
  scene.RunUntil(5.4, [&](const SimSample& m) {
    const SimSlaveSample& s = scene.sim.slave(0);
    max_depth = std::max(max_depth, s.position.x() - 0.004);
    if (m.time >= 2.4 && m.time <= 3.4) {
      early_contact += s.contact_force.x();
      early_master += m.coupling_force.x();
      ++early_n;
    }
    if (m.time < 4.4) return;
    contact_sum += s.contact_force.x();
    master_sum += m.coupling_force.x();
    depth_sum += s.position.x() - 0.004;
    low = std::min(low, s.contact_force.x());
    high = std::max(high, s.contact_force.x());
    ++n;
  });
  const double contact = contact_sum / n, master = master_sum / n, depth = depth_sum / n;
  RecordProperty("contact_force_N", std::to_string(contact));
  RecordProperty("master_force_N", std::to_string(master));
  EXPECT_LT(contact, -0.5);
  EXPECT_NEAR(master, -0.4, 0.002);  // The hand's 0.4 N, balanced.
  EXPECT_NEAR(master, 0.5 * contact, 0.001 * std::abs(master));
  EXPECT_NEAR(early_master / early_n, 0.5 * early_contact / early_n,
              0.003 * std::abs(early_master / early_n));
  EXPECT_GT(max_depth, 0.0);
  EXPECT_LT(max_depth, 1e-3);
  EXPECT_NEAR(depth, -contact / 2000.0, 0.01e-3);
  EXPECT_LT(std::max(high - contact, contact - low), 0.05 * std::abs(contact)) << "oscillating";
  EXPECT_EQ(scene.sim.slave_supervisor(0).counters.proxy_losses, 0u);
}

// ---------------------------------------------------------------------------------------------
// SlaveTool.ProxyKeepsGuidingWhenASlaveIsLostAndReportsIt: slave 2 (on a wall) dies; the proxy
// reports it lost exactly slave_timeout after its last sample, its force leaves the sum, and the
// master is guided on past the wall's position.
TEST(Lockstep, ProxyReportsALostSlaveAfterItsTimeoutAndKeepsGuiding) {
  Scene scene(
      SlaveYaml("  - {id: 1, scaling: {scale: 1.0}, initial_position: [0.0, 0.1, 0.0]}\n"
                "  - id: 2\n"
                "    scaling: {scale: 1.0}\n"
                "    coupling: {stiffness: 300.0, damping: 5.0, force_scale: 0.5}\n"
                "    wall: {enabled: true, point: [0.01, 0.0, 0.0], normal: [-1.0, 0.0, "
                "0.0]}\n",
                "operator: {type: step, step_force: [0.4, 0.0, 0.0]}\n", 0.1));
  scene.RunUntil(1.5);
  ASSERT_EQ(scene.sim.proxy().slaves_active, 2);
  ASSERT_LT(scene.sim.proxy().slave_force.x(), -0.3) << "slave 2 presses on the wall";
  const double blocked_x = scene.sim.proxy().engine.proxy_position.x();
  scene.sim.StopSlave(1);  // Its last state went out in the previous period.
  const double killed = scene.sim.time();
  double reported = -1.0;
  bool always_tracking = true;
  scene.RunUntil(2.5, [&](const SimSample& m) {
    always_tracking = always_tracking && m.tracking == core::ProxyTracking::kTracking &&
                      m.master_status == core::MasterSafetyStatus::kCommanded;
    if (reported < 0 && scene.sim.proxy().slaves_lost == 1) reported = m.time;
  });
  ASSERT_GE(reported, 0.0);
  // Its last sample arrived at the proxy at `killed` (sent one period earlier); lost once more
  // than 50 ms have passed since.
  EXPECT_NEAR(reported - killed, 0.050 + 0.001, 1e-9);
  EXPECT_TRUE(always_tracking);
  EXPECT_EQ(scene.sim.proxy().slaves_active, 1);
  EXPECT_EQ(scene.sim.proxy().slave_losses, 1u);
  // The sum is slave 1's force alone (sent one period before the proxy's step).
  EXPECT_LT((scene.sim.proxy().slave_force - scene.sim.slave(0).out.channel.force_on_proxy).norm(),
            1e-3);
  EXPECT_GT(scene.sim.proxy().engine.proxy_position.x() - blocked_x, 0.01);
}

// ---------------------------------------------------------------------------------------------
// SlaveTool.WorkspaceSpeedAndForceLimitsHold: the box, the target speed and the coupling force.
TEST(Lockstep, WorkspaceSpeedAndForceLimitsHold) {
  Scene scene(
      SlaveYaml("  - {id: 1, limits: {box_min: [-1.0, -1.0, -1.0], box_max: [0.01, 1.0, 1.0]}}\n"
                "  - {id: 2, limits: {max_speed: 0.01}, initial_position: [0.0, 0.1, 0.0]}\n"
                "  - id: 3\n"
                "    initial_position: [0.0, -0.1, 0.0]\n"
                "    coupling: {stiffness: 300.0, damping: 5.0, force_scale: 0.5}\n"
                "    limits: {max_force: 0.3}\n"
                "    wall: {enabled: true, point: [0.005, 0.0, 0.0], normal: [-1.0, 0.0, 0.0]}\n",
                "operator: {type: step, step_force: [0.4, 0.0, 0.0]}\n", 0.1));
  const double box_x = 0.01, max_speed = 0.01, max_force = 0.3, T = scene.sim.period();
  double max_target = -1, max_x = -1, max_step = 0, max_coupling = 0, max_on_proxy = 0;
  double contact_sum = 0;
  int contact_n = 0;
  Vec3 last_target = scene.sim.slave(1).out.channel.target;
  bool box_flag = false, speed_flag = false, force_flag = false;
  scene.RunUntil(2.3, [&](const SimSample& m) {
    const SimSlaveSample& a = scene.sim.slave(0);
    const SimSlaveSample& b = scene.sim.slave(1);
    const SimSlaveSample& c = scene.sim.slave(2);
    max_target = std::max(max_target, a.out.channel.target.x());
    max_x = std::max(max_x, a.position.x());
    box_flag = box_flag || a.out.channel.position_limited;
    max_step = std::max(max_step, (b.out.channel.target - last_target).norm());
    last_target = b.out.channel.target;
    speed_flag = speed_flag || b.out.channel.speed_limited;
    max_coupling = std::max(max_coupling, c.out.channel.coupling_force.norm());
    max_on_proxy = std::max(max_on_proxy, c.out.channel.force_on_proxy.norm());
    force_flag = force_flag || c.out.channel.force_limited;
    if (m.time >= 1.8) {
      contact_sum += c.contact_force.x();
      ++contact_n;
    }
  });
  EXPECT_LE(max_target, box_x);
  EXPECT_GT(max_target, box_x - 1e-9);
  RecordProperty("box_max_x_m", std::to_string(max_x));
  EXPECT_LT(max_x, box_x + 0.5e-3);
  EXPECT_TRUE(box_flag);
  EXPECT_NEAR(scene.sim.slave(0).position.x(), box_x, 0.01e-3);
  EXPECT_LE(max_step, max_speed * T * (1 + 1e-9));
  EXPECT_GT(max_step, 0.99 * max_speed * T);
  EXPECT_TRUE(speed_flag);
  EXPECT_LT(scene.sim.slave(1).position.x() + 0.005, scene.sim.proxy().engine.proxy_position.x());
  EXPECT_LE(max_coupling, max_force * (1 + 1e-9));
  EXPECT_LE(max_on_proxy, 0.5 * max_force * (1 + 1e-9));
  EXPECT_TRUE(force_flag);
  EXPECT_NEAR(contact_sum / contact_n, -max_force, 0.005);
}

// ---------------------------------------------------------------------------------------------
// SlaveTool.ClutchHoldsTheSlaveAndReleaseDoesNotJump: the clutch acts in the period the button
// is read (ideal links), the slave holds, nothing jumps, and after the release the slave moves by
// the scale times the proxy's motion since the re-anchoring.
struct ClutchTrace {
  double clutched_from = -1, clutched_to = -1;
  double max_held_change = 0, max_force_on_proxy_held = 0;
  double max_target_step = 0, max_master_force_step = 0;  ///< Within 0.1 s of press / release.
  double master_travel = 0, slave_motion_held = 0;
  double proxy_since = 0, slave_since = 0;  ///< From the release to the end, at rest.
  Vec3 scale_at_end = Vec3::Zero();
  double scale_changed_at = -1;
};

ClutchTrace RunClutch(Scene& scene, double end, double command_at, double new_scale) {
  ClutchTrace c;
  Vec3 held = Vec3::Constant(NAN), last_target = scene.sim.slave(0).out.channel.target;
  Vec3 last_force = Vec3::Zero(), anchor_proxy = Vec3::Zero(), slave_at_release = Vec3::Zero();
  double master_at_press = 0, slave_at_press = 0;
  bool was_clutched = false, sent = false, released = false;
  std::vector<std::pair<double, double>> steps;  // (time, target step), (time, force step)
  std::vector<std::pair<double, double>> force_steps;
  scene.RunUntil(end, [&](const SimSample& m) {
    if (!sent && command_at >= 0 && m.time >= command_at) {
      scene.sim.SendScaleCommand({1, 1, Vec3::Constant(new_scale)});  // Taken next period.
      sent = true;
    }
    const SimSlaveSample& s = scene.sim.slave(0);
    const bool clutched = s.out.mode == core::SlaveMode::kClutched;
    steps.push_back({m.time, (s.out.channel.target - last_target).norm()});
    force_steps.push_back({m.time, (m.coupling_force - last_force).norm()});
    last_target = s.out.channel.target;
    last_force = m.coupling_force;
    if (c.scale_changed_at < 0 && s.out.scale.x() == new_scale) c.scale_changed_at = m.time;
    if (clutched) {
      if (c.clutched_from < 0) {
        c.clutched_from = m.time;
        held = s.out.channel.target;
        master_at_press = m.master_position.x();
        slave_at_press = s.position.x();
      }
      c.clutched_to = m.time;
      c.max_held_change = std::max(c.max_held_change, (s.out.channel.target - held).norm());
      c.max_force_on_proxy_held =
          std::max(c.max_force_on_proxy_held, s.out.channel.force_on_proxy.norm());
      c.master_travel = m.master_position.x() - master_at_press;
      // From 0.1 s after the press: the slave, moving when clutched, comes to rest at the target.
      if (m.time < c.clutched_from + 0.1) slave_at_press = s.position.x();
      c.slave_motion_held =
          std::max(c.slave_motion_held, std::abs(s.position.x() - slave_at_press));
    } else if (was_clutched && !released) {
      released = true;
      anchor_proxy = scene.sim.slave_supervisor(0).channel.anchor_proxy;
      slave_at_release = s.position;
    }
    was_clutched = clutched;
  });
  for (std::size_t i = 1; i < steps.size(); ++i) {
    const double t = steps[i].first;
    if (std::abs(t - c.clutched_from) > 0.1 && std::abs(t - c.clutched_to) > 0.1) continue;
    c.max_target_step = std::max(c.max_target_step, steps[i].second);
    c.max_master_force_step = std::max(c.max_master_force_step, force_steps[i].second);
  }
  c.proxy_since = scene.sim.proxy().engine.proxy_position.x() - anchor_proxy.x();
  c.slave_since = scene.sim.slave(0).position.x() - slave_at_release.x();
  c.scale_at_end = scene.sim.slave(0).out.scale;
  return c;
}

TEST(Lockstep, ClutchHoldsTheSlaveAndReleaseDoesNotJump) {
  Scene scene(SlaveYaml("  - {id: 1, scaling: {scale: 0.5}}\n",
                        "operator: {type: step, step_force: [0.4, 0.0, 0.0], release_at: 1.0, "
                        "clutch: [[0.4, 0.8]]}\n"));
  const ClutchTrace c = RunClutch(scene, 1.9, -1.0, 0.0);
  // The button reaches the slave in the period it is read: clutched over [0.4, 0.8).
  EXPECT_NEAR(c.clutched_from, 0.4, 1e-9);
  EXPECT_NEAR(c.clutched_to, 0.8 - 0.001, 1e-9);
  EXPECT_EQ(c.max_held_change, 0.0);
  EXPECT_EQ(c.max_force_on_proxy_held, 0.0);
  RecordProperty("master_travel_while_clutched_m", std::to_string(c.master_travel));
  EXPECT_GT(c.master_travel, 0.03);
  EXPECT_LT(c.slave_motion_held, 0.2e-3);
  RecordProperty("max_target_step_m", std::to_string(c.max_target_step));
  RecordProperty("max_master_force_step_N", std::to_string(c.max_master_force_step));
  EXPECT_LT(c.max_target_step, 0.1e-3);
  EXPECT_LT(c.max_master_force_step, 0.01);
  EXPECT_GT(c.proxy_since, 0.03);
  EXPECT_NEAR(c.slave_since, 0.5 * c.proxy_since, 1e-3 * 0.5 * c.proxy_since);
}

// SlaveTool.ScaleChangedWhileClutchedTakesEffectAtReleaseWithoutAJump.
TEST(Lockstep, ScaleChangedWhileClutchedTakesEffectAtReleaseWithoutAJump) {
  Scene scene(SlaveYaml("  - {id: 1, scaling: {scale: 0.5}}\n",
                        "operator: {type: step, step_force: [0.4, 0.0, 0.0], release_at: 2.6, "
                        "clutch: [[0.4, 2.4]]}\n"));
  const ClutchTrace c = RunClutch(scene, 3.4, 1.0, 2.0);
  EXPECT_NEAR(c.scale_changed_at, 1.0 + 0.001, 1e-9);  // Taken at the slave's next step.
  EXPECT_EQ(c.max_held_change, 0.0);
  EXPECT_EQ(c.scale_at_end, Vec3::Constant(2.0));
  RecordProperty("max_target_step_at_release_m", std::to_string(c.max_target_step));
  // The target moves with 2 x the proxy (0.2 mm per period at 0.1 m/s) and does not jump (by
  // 2 x the master's travel while clutched without the new anchor, cm).
  EXPECT_LT(c.max_target_step, 0.3e-3);
  EXPECT_LT(c.max_master_force_step, 0.01);
  EXPECT_GT(c.proxy_since, 0.02);
  EXPECT_NEAR(c.slave_since, 2.0 * c.proxy_since, 1e-3 * 2.0 * c.proxy_since)
      << "the old scale would give " << 0.5 * c.proxy_since;
}

// ---------------------------------------------------------------------------------------------
// SlaveTool.TremorFilterRemovesTremorAlongTheWholeChain: 1 Hz circle with a 10 Hz, 0.3 N tremor;
// two slaves, one filtered. Hann-windowed DFT over 0.8-2.8 s of each x coordinate (1 ms grid).
std::complex<double> Phasor(const std::vector<double>& x, double frequency) {
  std::complex<double> sum = 0.0;
  double weight = 0.0;
  const std::size_t n = x.size();
  for (std::size_t i = 0; i < n; ++i) {
    const double t = 0.8 + static_cast<double>(i) * 1e-3;
    const double w = 0.5 - 0.5 * std::cos(2 * kPi * static_cast<double>(i) / (n - 1.0));
    sum += w * x[i] * std::polar(1.0, -2 * kPi * frequency * t);
    weight += w;
  }
  return 2.0 * sum / weight;
}

TEST(Lockstep, TremorFilterRemovesTremorAlongTheWholeChain) {
  std::string yaml = SlaveYaml(
      "  - {id: 1, tremor: {enabled: true}, initial_position: [0.02, 0.0, 0.0]}\n"
      "  - {id: 2, tremor: {enabled: false}, initial_position: [0.02, 0.0, 0.0]}\n",
      "operator: {type: tracking, hand_stiffness: 50.0, hand_damping: 2.0, lead_time: 0.05, "
      "tremor_amplitude: 0.3, tremor_frequency: 10.0, tremor_direction: [1.0, 0.0, 0.0]}\n");
  const std::size_t begin = yaml.find("trajectory:\n");
  yaml.replace(begin, yaml.find("operator:") - begin,
               "trajectory:\n"
               "  curve: {type: circle, centre: [0.0, 0.0, 0.0], normal: [0.0, 0.0, 1.0], "
               "radius: 0.02, reference: [1.0, 0.0, 0.0]}\n"
               "  speed: {type: constant, speed: 0.12566370614359174}\n"
               "initial_position: [0.02, 0.0, 0.0]\n");
  Scene scene(yaml);
  std::vector<double> proxy, filtered, raw;
  scene.RunUntil(2.8, [&](const SimSample& m) {
    if (m.time < 0.8 - 1e-9) return;
    proxy.push_back(scene.sim.proxy().engine.proxy_position.x());
    filtered.push_back(scene.sim.slave(0).position.x());
    raw.push_back(scene.sim.slave(1).position.x());
  });
  ASSERT_EQ(proxy.size(), 2001u);
  const double p10 = std::abs(Phasor(proxy, 10.0));
  const double f10 = std::abs(Phasor(filtered, 10.0)), f1 = std::abs(Phasor(filtered, 1.0));
  const double r10 = std::abs(Phasor(raw, 10.0)), r1 = std::abs(Phasor(raw, 1.0));
  const double reduction_db = 20 * std::log10((f10 / f1) / (r10 / r1));
  const double voluntary_db = 20 * std::log10(f1 / r1);
  const double filter_delay = std::arg(Phasor(raw, 1.0) / Phasor(filtered, 1.0)) / (2 * kPi * 1.0);
  core::TremorFilterParams design;
  const double designed_delay = core::DesignTremorFilter(design).Delay(1.0);
  RecordProperty("proxy_10Hz_m", std::to_string(p10));
  RecordProperty("tremor_reduction_dB", std::to_string(reduction_db));
  RecordProperty("voluntary_change_dB", std::to_string(voluntary_db));
  RecordProperty("filter_delay_1Hz_s", std::to_string(filter_delay));
  EXPECT_GT(r1, 0.01);
  EXPECT_GT(r10, 0.1e-3);
  EXPECT_LT(reduction_db, -20.0);
  EXPECT_LT(std::abs(voluntary_db), 1.0);
  // The filtered slave lags the unfiltered one by the filter's design delay (same plant).
  EXPECT_NEAR(filter_delay, designed_delay, 2e-3);
}

// ---------------------------------------------------------------------------------------------
// Loopback.StepResponseMatchesInProcessSimulation: master, proxy and their supervisors with ideal
// timing give exactly the integration test's reference of engine and plant alone (each force
// from the state read at the start of its period); with jittered, lossy links (late commands)
// the response stays within 5 % of the travel of it.
std::string LoopbackYaml() {
  return "engine:\n"
         "  coupling: {stiffness: 100.0, damping: 0.35}\n"
         "  admittance: {velocity_scale: 1.0, speed_gain: 5.0, speed_filter_cutoff: 20.0}\n"
         "  switch_ramp_time: 0.1\n"
         "  max_step: 0.01\n"
         "master_plant: {mass: 0.06, damping: 0.5}\n"
         "fixture: {kind: passive, speed_guidance: true}\n"
         "trajectory:\n"
         "  curve: {type: line, start: [-10.0, 0.0, 0.0], end: [10.0, 0.0, 0.0]}\n"
         "  speed: {type: constant, speed: 0.1}\n"
         "  guidance: {correction_gain: 200.0, window_length: 0.0}\n"
         "operator: {type: step, step_force: [0.4, 0.0, 0.0], step_at: 0.5}\n"
         "master: {rate_hz: 1000.0, watchdog_ms: 20.0, fade_ms: 10.0, force_limit: 3.3, "
         "stale_ms: 50.0}\n"
         "proxy: {master_timeout_ms: 50.0}\n"
         "slaves: []\n"
         // As dds_loopback_test: the reference is the plant and the engine alone, with no passivity
         // layer between them (tested over delay in delay_test and delayed_passivity_test).
         "passivity: {enabled: false}\n";
}

/// Engine and plant alone, every command rendered on the next master cycle (the integration
/// test's ReferenceRun).
std::vector<Vec3> ReferenceRun(const config::TeleopConfig& cfg, int samples) {
  auto field = recording::BuildGuidanceField(cfg.trajectory);
  ScriptedOperator hand(cfg.op, field);
  core::MasterPlantState plant;
  plant.position = cfg.initial_master_position;
  core::EngineState engine;
  core::ResetEngine(engine, plant.position, cfg.fixture);
  const double dt = 1.0 / cfg.master.rate_hz;
  core::EngineInput in;
  in.master_position = plant.position;
  in.dt = dt;
  Vec3 force = core::StepEngine(cfg.engine, *field, cfg.fixture, engine, in).force_on_master;
  std::vector<Vec3> x;
  for (int j = 0; j < samples; ++j) {
    x.push_back(plant.position);
    core::StepMasterPlant(cfg.master_plant, plant,
                          force + hand.HandForce({j * dt, plant.position, plant.velocity}), dt);
    in.master_position = plant.position;
    in.master_velocity = plant.velocity;
    force = core::StepEngine(cfg.engine, *field, cfg.fixture, engine, in).force_on_master;
  }
  return x;
}

std::vector<Vec3> SupervisedRun(const config::TeleopConfig& cfg, const SimLinks& links,
                                int samples) {
  SimParams params = config::SimParamsFor(cfg);
  params.links = links;
  LockstepSimulation sim(params, recording::BuildGuidanceField(cfg.trajectory));
  std::vector<Vec3> x;
  for (int j = 0; j < samples; ++j) x.push_back(sim.Step().master_position);
  return x;
}

TEST(Lockstep, StepResponseOfTheSupervisedLoopIsTheReference) {
  const config::TeleopConfig cfg = config::LoadConfigText(LoopbackYaml());
  const int n = 1500;
  const std::vector<Vec3> ref = ReferenceRun(cfg, n);
  // Ideal links: the force rendered over a period comes from the state read at its start, as in
  // the reference.
  const std::vector<Vec3> x = SupervisedRun(cfg, SimLinks{}, n);
  double worst = 0.0, travel = 0.0;
  for (int j = 0; j < n; ++j) {
    worst = std::max(worst, (x[j] - ref[j]).norm());
    travel = std::max(travel, (ref[j] - ref[0]).norm());
  }
  EXPECT_GT(travel, 0.05);
  EXPECT_LT(worst, 1e-12) << "the supervisors change the ideal loop";
}

TEST(Lockstep, StepResponseWithLateAndLostCommandsStaysNearTheReference) {
  // The VM's measured timing (tests/integration/dds_loopback_test.cpp): wake-up jitter of 1-2 ms
  // and up to 5 % of the cycles rendering a late command. Here: each way a delay of 1 period
  // +- 1 ms of jitter (reordered at times) and 5 % loss.
  const config::TeleopConfig cfg = config::LoadConfigText(LoopbackYaml());
  const int n = 1500;
  const std::vector<Vec3> ref = ReferenceRun(cfg, n);
  SimLinks links;
  for (SimLink* l : {&links.master_to_proxy, &links.proxy_to_master}) {
    l->ideal = false;
    l->params.delay = 0.001;
    l->params.jitter = 0.001;
    l->params.loss = 0.05;
  }
  links.proxy_to_master.params.seed = 7;
  const std::vector<Vec3> x = SupervisedRun(cfg, links, n);
  double worst = 0.0, travel = 0.0;
  for (int j = 0; j < n; ++j) {
    worst = std::max(worst, (x[j] - ref[j]).norm());
    travel = std::max(travel, (ref[j] - ref[0]).norm());
  }
  RecordProperty("max_error_m", std::to_string(worst));
  EXPECT_GT(worst, 0.0) << "the links did change the timing";
  EXPECT_LT(worst, 0.05 * travel);
}

// ---------------------------------------------------------------------------------------------
// Clocks that disagree (docs/dds.md "Clocks"): every node its own clock, offsets of +-1000 s. The
// run is the one with a common clock, to the bit (every decision uses ages and differences of
// one clock), and each link's offset is estimated within its stated uncertainty.
SimParams ClockScene(double master, double proxy, double slave1, double slave2) {
  const config::TeleopConfig cfg = config::LoadConfigText(
      SlaveYaml("  - {id: 1}\n  - {id: 2, initial_position: [0.0, 0.1, 0.0]}\n",
                "operator: {type: step, step_force: [0.4, 0.0, 0.0]}\n"));
  SimParams p = config::SimParamsFor(cfg);
  p.master_clock_offset = master;
  p.proxy_clock_offset = proxy;
  p.slaves[0].clock_offset = slave1;
  p.slaves[1].clock_offset = slave2;
  return p;
}

TEST(LockstepClocks, NodesWithClocksThousandSecondsApartRunAsOnOneClock) {
  const SimParams same = ClockScene(0, 0, 0, 0);
  const SimParams apart = ClockScene(1000.0, -1000.0, 500.0, -0.000123);
  const config::TeleopConfig cfg = config::LoadConfigText(SlaveYaml("  - {id: 1}\n", ""));
  const auto field = recording::BuildGuidanceField(cfg.trajectory);
  LockstepSimulation a(same, field), b(apart, field);
  EXPECT_EQ(a.startup_periods(), b.startup_periods());
  for (int k = 0; k < 1500; ++k) {
    const SimSample x = a.Step(), y = b.Step();
    ASSERT_EQ(x.master_position, y.master_position) << k;
    ASSERT_EQ(x.coupling_force, y.coupling_force) << k;
    ASSERT_EQ(x.proxy_position, y.proxy_position) << k;
    ASSERT_EQ(a.slave(0).position, b.slave(0).position) << k;
    ASSERT_EQ(a.slave(1).position, b.slave(1).position) << k;
    ASSERT_EQ(y.master_status, core::MasterSafetyStatus::kCommanded) << k;
  }
  EXPECT_EQ(b.master_safety().counters.stale, 0u);
  EXPECT_EQ(b.proxy().master_stale, 0u);
  EXPECT_EQ(b.proxy().slaves_stale, 0u);
  EXPECT_EQ(b.slave_supervisor(0).counters.stale, 0u);
  EXPECT_EQ(b.proxy().slaves_active, 2);
  // The master's estimate of the proxy's clock: -2000 s; the exchange is within one period here
  // (round trip 0), so it is exact.
  constexpr double kS = 1e9;
  EXPECT_EQ(b.master_safety().clock.filtered_offset_ns, -2000.0 * kS);
  ASSERT_TRUE(b.proxy().master_clock.valid);
  EXPECT_EQ(b.proxy().master_clock.offset_ns, static_cast<std::int64_t>(2000.0 * kS));
  // The proxy's estimates of the slaves' clocks: a slave's state arrives one period later (round
  // trip 1 ms, all of it on the way back), so the estimate errs by 0.5 ms, within its bound.
  const double slave_true[2] = {1500.0 * kS, 1000.0 * kS - 123e3};
  for (int i = 0; i < 2; ++i) {
    const core::ClockSyncState& c = b.proxy().slaves[static_cast<std::size_t>(i)].clock;
    EXPECT_NEAR(c.filtered_offset_ns, slave_true[i] - 0.5e6, 1.0) << i;
    const core::SlaveSupervisorState& s = b.slave_supervisor(i);
    ASSERT_TRUE(s.proxy_clock.valid) << i;
    EXPECT_LE(std::abs(static_cast<double>(s.proxy_clock.offset_ns) + slave_true[i]),
              static_cast<double>(s.proxy_clock.uncertainty_ns))
        << i;
    EXPECT_LE(s.proxy_clock.uncertainty_ns, 510'000) << i;
  }
}

// A command that travels longer than stale_ms is rejected with clocks 2000 s apart, as with one
// clock: over a 60 ms link the master never adopts the proxy; over 40 ms it does.
TEST(LockstepClocks, CommandsOlderThanStaleAreRejectedWithClocksApart) {
  const config::TeleopConfig cfg = config::LoadConfigText(SlaveYaml("  - {id: 1}\n", ""));
  const auto field = recording::BuildGuidanceField(cfg.trajectory);
  for (const double delay : {0.040, 0.060}) {
    SimParams p = ClockScene(1000.0, -1000.0, 0.0, 0.0);
    p.links.proxy_to_master.ideal = false;
    p.links.proxy_to_master.params.delay = delay;
    if (delay > 0.05) {
      EXPECT_THROW(LockstepSimulation(p, field), std::runtime_error);
      continue;
    }
    LockstepSimulation sim(p, field);
    for (int k = 0; k < 200; ++k) sim.Step();
    EXPECT_EQ(sim.master_safety().counters.stale, 0u);
    EXPECT_GT(sim.master_safety().counters.accepted, 150u);
  }
}

TEST(LockstepClocks, OffsetsAreValidatedByKey) {
  SimParams p = ClockScene(0, 0, 0, 0);
  p.master_clock_offset = std::nan("");
  p.proxy_clock_offset = 2e6;
  p.slaves[1].clock_offset = -2e6;
  const auto problems = p.Validate().problems();
  auto has = [&](const std::string& key) {
    return std::any_of(problems.begin(), problems.end(),
                       [&](const std::string& s) { return s.rfind(key, 0) == 0; });
  };
  EXPECT_TRUE(has("master_clock_offset"));
  EXPECT_TRUE(has("proxy_clock_offset"));
  EXPECT_TRUE(has("slaves[1].clock_offset"));
}

}  // namespace
}  // namespace teleop::sim
