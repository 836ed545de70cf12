// The slave's rules (core/slave_supervisor.hpp), one test per rule, deterministic, no DDS; and a
// lockstep chain (hand -> master -> proxy -> delayed, lossy link -> supervised slave -> wall ->
// delayed link -> proxy) that checks what the multi-process tests can only check on averages.
#include <teleop/core/engine.hpp>
#include <teleop/core/master_plant.hpp>
#include <teleop/core/slave_supervisor.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <deque>
#include <limits>
#include <random>
#include <vector>

namespace teleop::core {
namespace {

constexpr std::int64_t kMs = 1'000'000;

SlaveSupervisorParams Params() {
  SlaveSupervisorParams p;
  p.channel.tremor.enabled = false;  // Targets follow the proxy exactly (filter: slave_test).
  p.channel.limits.max_speed = 100.0;
  p.slave_id = 1;
  // The rules other than 8 are tested on the channel alone: the admittance port observes only
  // (x_r = x_md exactly). Rule 8 has its own tests (SlavePassivity), with the controller on.
  p.passivity.controller.enabled = false;
  return p;
}

// A slave under test: supervisor + filter, stepped at 1 kHz with a slave that stays where the
// target puts it (the plant is the caller's; here the channel alone is under test).
struct Slave {
  explicit Slave(SlaveSupervisorParams p = Params()) : params(p) {
    params.Validate().ThrowIfAny();
    filter = DesignTremorFilter(params.channel.tremor);
    ResetSlaveSupervisor(params, state);
  }
  SlaveSupervisorOutput Step(std::vector<ProxySample> samples) {
    now += kMs;
    for (ProxySample& s : samples) {
      if (s.arrival_ns == 0) s.arrival_ns = now;
    }
    SlaveSupervisorInput in;
    in.samples = samples.data();
    in.sample_count = static_cast<int>(samples.size());
    in.slave_position = position;
    in.now_ns = now;
    in.dt = 1e-3;
    last = StepSlaveSupervisor(params, filter, state, in);
    return last;
  }
  SlaveSupervisorOutput Idle(int steps) {
    for (int i = 0; i < steps; ++i) Step({});
    return last;
  }
  SlaveSupervisorParams params;
  TremorFilterDesign filter;
  SlaveSupervisorState state;
  SlaveSupervisorOutput last;
  Vec3 position = Vec3::Zero();
  std::int64_t now = 1000 * kMs;
};

// A proxy stream: one source, seq rising by one per sample.
struct Proxy {
  std::uint32_t source;
  std::uint64_t seq = 0;
  ProxySample Next(const Vec3& x, bool tracking = true, bool clutch = false) {
    ProxySample s;
    s.position = x;
    s.seq = ++seq;
    s.source_id = source;
    s.tracking = tracking;
    s.clutch = clutch;
    return s;
  }
};

TEST(SlaveSupervisor, WaitsThenFollowsTheFirstProxyHeard) {
  Slave slave;
  EXPECT_EQ(slave.Step({}).mode, SlaveMode::kWaitingForProxy);
  EXPECT_TRUE(slave.last.channel.holding);
  Proxy a{7};
  slave.Step({a.Next(Vec3(0.1, 0, 0))});  // The anchor.
  const SlaveSupervisorOutput out = slave.Step({a.Next(Vec3(0.11, 0, 0))});
  EXPECT_EQ(out.mode, SlaveMode::kFollowing);
  EXPECT_EQ(out.proxy_source, 7u);
  EXPECT_EQ(out.proxy_seq, 2u);
  EXPECT_NEAR(out.channel.target.x(), 0.01, 1e-12);  // S = 1 about the anchor.
  EXPECT_EQ(slave.state.counters.adoptions, 1u);
}

TEST(SlaveSupervisor, AForeignStreamIsIgnoredAndCountedWhileTheLockedOneSpeaks) {
  Slave slave;
  Proxy a{1}, b{2};
  slave.Step({a.Next(Vec3::Zero())});
  for (int i = 1; i <= 200; ++i) {
    // Interleaved, the foreign one louder (two per cycle) and first in the batch, far away.
    const SlaveSupervisorOutput out = slave.Step(
        {b.Next(Vec3(0.5, 0.5, 0)), b.Next(Vec3(0.5, 0.5, 0)), a.Next(Vec3(1e-4 * i, 0, 0))});
    ASSERT_EQ(out.mode, SlaveMode::kFollowing);
    ASSERT_NEAR(out.channel.target.x(), 1e-4 * i, 1e-12);
    ASSERT_EQ(out.channel.target.y(), 0.0);
    ASSERT_TRUE(out.ignored_input);
  }
  EXPECT_EQ(slave.state.counters.foreign, 400u);
  EXPECT_EQ(slave.state.counters.adoptions, 1u);
  EXPECT_EQ(slave.last.proxy_source, 1u);
}

TEST(SlaveSupervisor, ANewProxyIsAdoptedOnlyAfterTheLockedOneWasSilentForTheTimeout) {
  Slave slave;  // proxy_timeout 50 ms.
  Proxy a{1}, b{2};
  slave.Step({a.Next(Vec3::Zero())});
  slave.Step({a.Next(Vec3(0.01, 0, 0))});
  const Vec3 held = slave.last.channel.target;
  const std::int64_t a_last = slave.now;
  // a falls silent; b speaks from elsewhere at once. Ignored until a is 50 ms silent.
  while (slave.now + kMs - a_last <= 50 * kMs) {
    const SlaveSupervisorOutput out = slave.Step({b.Next(Vec3(0.3, 0, 0))});
    ASSERT_EQ(out.proxy_source, 1u);
    ASSERT_EQ(out.mode, SlaveMode::kFollowing) << (slave.now - a_last) / kMs << " ms";
    ASSERT_EQ(out.channel.target, held);
  }
  EXPECT_EQ(slave.state.counters.foreign, 50u);
  // 51 ms: a released, b adopted, held one step (re-anchor on b).
  SlaveSupervisorOutput out = slave.Step({b.Next(Vec3(0.3, 0, 0))});
  EXPECT_EQ(out.proxy_source, 2u);
  EXPECT_EQ(slave.state.counters.adoptions, 2u);
  EXPECT_TRUE(out.channel.holding);
  EXPECT_EQ(out.channel.target, held);
  EXPECT_EQ(out.channel.force_on_proxy, Vec3::Zero());
  // Then it re-anchors on b where it is and follows b's motion: no jump to b's 0.3 m.
  out = slave.Step({b.Next(Vec3(0.301, 0, 0))});
  EXPECT_EQ(out.mode, SlaveMode::kFollowing);
  EXPECT_NEAR((out.channel.target - held).norm(), 0.0, 1e-12);
  out = slave.Step({b.Next(Vec3(0.302, 0, 0))});
  EXPECT_NEAR((out.channel.target - held - Vec3(0.001, 0, 0)).norm(), 0.0, 1e-12);
}

TEST(SlaveSupervisor, ARestartedProxyIsHeldOneStepSoTheChannelReanchors) {
  Slave slave;
  Proxy a{1};
  slave.Step({a.Next(Vec3::Zero())});
  slave.Step({a.Next(Vec3(0.02, 0, 0))});
  const Vec3 before = slave.last.channel.target;
  slave.Idle(60);  // Killed: lost after 50 ms.
  EXPECT_EQ(slave.last.mode, SlaveMode::kProxyLost);
  EXPECT_EQ(slave.state.counters.proxy_losses, 1u);
  Proxy restarted{9};  // Starts elsewhere, seq from 1 again.
  SlaveSupervisorOutput out = slave.Step({restarted.Next(Vec3(-0.2, 0.1, 0))});
  EXPECT_TRUE(out.channel.holding);
  EXPECT_EQ(out.channel.target, before);
  out = slave.Step({restarted.Next(Vec3(-0.2, 0.1, 0.001))});  // The new anchor.
  EXPECT_EQ(out.mode, SlaveMode::kFollowing);
  EXPECT_NEAR((out.channel.target - before).norm(), 0.0, 1e-12);
  out = slave.Step({restarted.Next(Vec3(-0.2, 0.1, 0.003))});
  EXPECT_NEAR((out.channel.target - before - Vec3(0, 0, 0.002)).norm(), 0.0, 1e-12);
}

TEST(SlaveSupervisor, TheLockedProxyIsLostExactlyAfterTheTimeoutOrWhenItStopsTracking) {
  Slave slave;
  Proxy a{1};
  slave.Step({a.Next(Vec3::Zero())});
  const std::int64_t heard = slave.now;
  while (slave.now + kMs - heard <= 50 * kMs) ASSERT_EQ(slave.Step({}).mode, SlaveMode::kFollowing);
  EXPECT_EQ(slave.Step({}).mode, SlaveMode::kProxyLost);  // 51 ms.
  EXPECT_TRUE(slave.last.channel.holding);
  slave.Idle(100);
  EXPECT_EQ(slave.state.counters.proxy_losses, 1u);  // One loss, not one per cycle.
  // The same proxy speaks again (a stall of the proxy): followed again, re-adopted.
  EXPECT_TRUE(slave.Step({a.Next(Vec3::Zero())}).channel.holding);  // Re-adoption: one hold.
  EXPECT_EQ(slave.Step({a.Next(Vec3::Zero())}).mode, SlaveMode::kFollowing);
  // A proxy that lost its master says so: lost at once, though it is heard every cycle.
  EXPECT_EQ(slave.Step({a.Next(Vec3(0.05, 0, 0), false)}).mode, SlaveMode::kProxyLost);
  EXPECT_EQ(slave.state.counters.proxy_losses, 2u);
  for (int i = 0; i < 100; ++i) slave.Step({a.Next(Vec3(0.05, 0, 0), false)});
  EXPECT_EQ(slave.last.mode, SlaveMode::kProxyLost);
  EXPECT_EQ(slave.last.proxy_source, 1u) << "a non-tracking proxy keeps its lock";
  EXPECT_EQ(slave.last.proxy_seq, a.seq);
  EXPECT_EQ(slave.Step({a.Next(Vec3(0.05, 0, 0))}).mode, SlaveMode::kFollowing);
  EXPECT_EQ(slave.state.counters.proxy_losses, 2u);
}

TEST(SlaveSupervisor, OutOfOrderAndDuplicateSamplesAreIgnored) {
  Slave slave;
  Proxy a{1};
  slave.Step({a.Next(Vec3::Zero())});
  const ProxySample s2 = a.Next(Vec3(0.002, 0, 0));
  const ProxySample s3 = a.Next(Vec3(0.003, 0, 0));
  ProxySample old = s2;
  slave.Step({s3});
  EXPECT_NEAR(slave.last.channel.target.x(), 0.003, 1e-12);
  slave.Step({old, s3});  // Late and duplicate.
  EXPECT_NEAR(slave.last.channel.target.x(), 0.003, 1e-12);
  EXPECT_EQ(slave.last.proxy_seq, 3u);
  EXPECT_EQ(slave.state.counters.out_of_order, 2u);
  EXPECT_TRUE(slave.last.ignored_input);
}

TEST(SlaveSupervisor, ASpoofedSeqFarAheadCannotLockOutTheLiveStream) {
  Slave slave;
  Proxy a{1};
  slave.Step({a.Next(Vec3::Zero())});
  ProxySample spoof = a.Next(Vec3(0.4, 0, 0));
  a.seq -= 1;
  spoof.seq = std::numeric_limits<std::uint64_t>::max();
  slave.Step({spoof});
  EXPECT_EQ(slave.state.counters.seq_jumps, 1u);
  for (int i = 1; i <= 100; ++i) {
    const SlaveSupervisorOutput out = slave.Step({a.Next(Vec3(1e-4 * i, 0, 0))});
    ASSERT_EQ(out.mode, SlaveMode::kFollowing);
    ASSERT_NEAR(out.channel.target.x(), 1e-4 * i, 1e-12);
  }
  EXPECT_EQ(slave.state.counters.out_of_order, 0u);
  // Within the lock the accepted advance grows with the silence: 40 ms, +500 (< 64 + 800).
  slave.Idle(40);
  a.seq += 499;
  slave.Step({a.Next(Vec3(0.01, 0, 0))});
  EXPECT_EQ(slave.last.proxy_seq, a.seq);
  EXPECT_EQ(slave.state.counters.seq_jumps, 1u);
  // A real gap is not a jump: after 1 s of silence (the slave or the link stalled) the proxy has
  // counted on by ~1000; that is accepted (re-adopted after the timeout, as a stall).
  slave.Idle(1000);
  a.seq += 1000;
  slave.Step({a.Next(Vec3(0.01, 0, 0))});
  slave.Step({a.Next(Vec3(0.01, 0, 0))});
  EXPECT_EQ(slave.last.mode, SlaveMode::kFollowing);
  EXPECT_EQ(slave.state.counters.seq_jumps, 1u);
  // A jump within a live stream beyond margin + rate x elapsed is refused: 1 ms later, +100.
  a.seq += 99;
  slave.Step({a.Next(Vec3(0.2, 0, 0))});
  EXPECT_EQ(slave.state.counters.seq_jumps, 2u);
}

TEST(SlaveSupervisor, AfterAStallOnlyTheNewestSampleIsUsed) {
  // A backlog of 17 samples in one step gives exactly what the newest alone gives: nothing of
  // the stale ones is replayed through the channel (its filter sees one sample per step).
  SlaveSupervisorParams p = Params();
  p.channel.tremor.enabled = true;
  Slave backlog(p), newest(p);
  Proxy a{1}, b{1};
  backlog.Step({a.Next(Vec3::Zero())});
  newest.Step({b.Next(Vec3::Zero())});
  for (int i = 0; i < 20; ++i) {
    backlog.Step({a.Next(Vec3(1e-4 * i, 0, 0))});
    newest.Step({b.Next(Vec3(1e-4 * i, 0, 0))});
  }
  std::vector<ProxySample> queued;
  for (int i = 0; i < 17; ++i) queued.push_back(a.Next(Vec3(0.01 + 0.001 * i, 0.002 * i, 0)));
  b.seq = a.seq - 1;
  const SlaveSupervisorOutput x = backlog.Step(queued);
  const SlaveSupervisorOutput y = newest.Step({b.Next(queued.back().position)});
  EXPECT_EQ(x.channel.target, y.channel.target);
  EXPECT_EQ(x.channel.coupling_force, y.channel.coupling_force);
  EXPECT_EQ(x.proxy_seq, y.proxy_seq);
  // In reverse order too: the older ones are then out of order and ignored.
  Slave reversed(p);
  Proxy c{1};
  reversed.Step({c.Next(Vec3::Zero())});
  std::vector<ProxySample> backwards;
  for (int i = 0; i < 17; ++i) backwards.push_back(c.Next(Vec3(0.001 * i, 0, 0)));
  std::reverse(backwards.begin(), backwards.end());
  reversed.Step(backwards);
  EXPECT_EQ(reversed.last.proxy_seq, c.seq);
  EXPECT_EQ(reversed.state.counters.out_of_order, 16u);
}

TEST(SlaveSupervisor, NonFiniteSamplesAreRejectedAndDoNotKeepTheProxyAlive) {
  Slave slave;
  Proxy a{1};
  slave.Step({a.Next(Vec3::Zero())});
  slave.Step({a.Next(Vec3(0.001, 0, 0))});
  const Vec3 target = slave.last.channel.target;
  for (int i = 0; i < 100; ++i) {
    ProxySample bad = a.Next(Vec3(NAN, 0, 0));
    if (i % 2) bad.position.z() = std::numeric_limits<double>::infinity();
    const SlaveSupervisorOutput out = slave.Step({bad});
    ASSERT_TRUE(out.non_finite_input);
    ASSERT_TRUE(out.channel.target.allFinite());
    ASSERT_EQ(out.channel.target, target);
  }
  EXPECT_EQ(slave.state.counters.non_finite, 100u);
  EXPECT_EQ(slave.last.mode, SlaveMode::kProxyLost) << "only NaN for 100 ms: the proxy is lost";
  // A non-finite first sample does not take the lock either.
  Slave fresh;
  Proxy f{5};
  fresh.Step({f.Next(Vec3(NAN, NAN, NAN))});
  EXPECT_EQ(fresh.last.proxy_source, 0u);
  EXPECT_EQ(fresh.last.mode, SlaveMode::kWaitingForProxy);
}

TEST(SlaveSupervisor, ClutchHoldsWithoutForceAndReleaseReanchors) {
  Slave slave;
  Proxy a{1};
  slave.Step({a.Next(Vec3::Zero())});
  slave.Step({a.Next(Vec3(0.01, 0, 0))});
  const Vec3 held = slave.last.channel.target;
  slave.position = held - Vec3(0.001, 0, 0);  // The second spring pulls: a force to the proxy.
  for (int i = 0; i < 50; ++i) {
    const SlaveSupervisorOutput out =
        slave.Step({a.Next(Vec3(0.01 + 0.001 * i, 0, 0), true, true)});
    ASSERT_EQ(out.mode, SlaveMode::kClutched);
    ASSERT_EQ(out.channel.target, held);
    ASSERT_EQ(out.channel.force_on_proxy, Vec3::Zero());
    ASSERT_NE(out.channel.coupling_force, Vec3::Zero());
  }
  const SlaveSupervisorOutput out = slave.Step({a.Next(Vec3(0.07, 0, 0))});
  EXPECT_EQ(out.mode, SlaveMode::kFollowing);
  EXPECT_NEAR((out.channel.target - held).norm(), 0.0, 1e-12);
}

TEST(SlaveSupervisor, ScaleCommandsAreValidatedAndTakenWithANewAnchor) {
  Slave slave;
  auto take = [&](std::uint64_t revision, std::uint32_t id, const Vec3& scale) {
    return TakeScaleCommand(slave.params, slave.state, ScaleCommand{revision, id, scale});
  };
  EXPECT_EQ(take(10, 2, Vec3::Constant(3)), ScaleCommandVerdict::kNotForThisSlave);
  EXPECT_EQ(take(10, 1, Vec3(1, 0, 1)), ScaleCommandVerdict::kBadScale);
  EXPECT_EQ(take(11, 1, Vec3(1, -1, 1)), ScaleCommandVerdict::kBadScale);
  EXPECT_EQ(take(12, 0, Vec3(NAN, 1, 1)), ScaleCommandVerdict::kBadScale);
  EXPECT_EQ(take(13, 1, Vec3(1, 1, INFINITY)), ScaleCommandVerdict::kBadScale);
  EXPECT_EQ(slave.state.scale, Vec3::Ones()) << "a rejected command changes nothing";
  EXPECT_EQ(slave.state.counters.commands_rejected, 4u);
  EXPECT_EQ(take(13, 1, Vec3::Constant(2)), ScaleCommandVerdict::kOld);
  EXPECT_EQ(take(5, 0, Vec3::Constant(2)), ScaleCommandVerdict::kOld);
  Proxy a{1};
  slave.Step({a.Next(Vec3::Zero())});
  slave.Step({a.Next(Vec3(0.01, 0, 0))});
  const Vec3 before = slave.last.channel.target;
  EXPECT_EQ(take(14, 0, Vec3(2, 0.5, 1)), ScaleCommandVerdict::kAccepted);  // 0: every slave.
  EXPECT_EQ(slave.state.counters.commands_accepted, 1u);
  // Taken with a new anchor: no jump, then the new scale per axis.
  SlaveSupervisorOutput out = slave.Step({a.Next(Vec3(0.01, 0, 0))});
  EXPECT_NEAR((out.channel.target - before).norm(), 0.0, 1e-12);
  EXPECT_EQ(out.scale, Vec3(2, 0.5, 1));
  out = slave.Step({a.Next(Vec3(0.011, 0.002, 0))});
  EXPECT_NEAR((out.channel.target - before - Vec3(0.002, 0.001, 0)).norm(), 0.0, 1e-12);
  // The configured scale is the start value.
  SlaveSupervisorParams p = Params();
  p.channel.scaling.scale = Vec3(0.2, 0.2, 0.2);
  Slave configured(p);
  EXPECT_EQ(configured.Step({}).scale, Vec3::Constant(0.2));
}

// Rule 6: the slave pulls (it stands 2 mm off its target), the proxy is lost and comes back.
double LargestForceStepAfterReadoption(double ramp) {
  SlaveSupervisorParams p = Params();
  p.force_ramp = ramp;
  Slave slave(p);
  Proxy a{1};
  slave.Step({a.Next(Vec3::Zero())});
  slave.position = Vec3(-0.002, 0, 0);
  for (int i = 0; i < 100; ++i) slave.Step({a.Next(Vec3::Zero())});
  EXPECT_NEAR(slave.last.channel.force_on_proxy.x(), -0.6, 1e-9);  // -1 x 300 N/m x 2 mm.
  slave.Idle(100);                                                 // Lost.
  EXPECT_EQ(slave.last.channel.force_on_proxy, Vec3::Zero());
  double largest = 0.0;
  Vec3 previous = Vec3::Zero();
  for (int i = 0; i < 100; ++i) {
    const Vec3 f = slave.Step({a.Next(Vec3::Zero())}).channel.force_on_proxy;
    largest = std::max(largest, (f - previous).norm());
    previous = f;
  }
  EXPECT_NEAR(previous.x(), -0.6, 1e-9) << "back to the full force";
  return largest;
}

TEST(SlaveSupervisor, ForceOnTheProxyComesBackThroughARampAfterALoss) {
  // 30 ms ramp at 1 kHz: steps of 0.6 N / 30 = 0.02 N; without the ramp, one step of 0.6 N.
  EXPECT_NEAR(LargestForceStepAfterReadoption(0.03), 0.6 / 30, 1e-9);
  EXPECT_NEAR(LargestForceStepAfterReadoption(0.0), 0.6, 1e-9);
  // And monotone over exactly the ramp time after the one-step hold.
  Slave slave;
  Proxy a{1};
  slave.Step({a.Next(Vec3::Zero())});
  slave.position = Vec3(-0.002, 0, 0);
  double previous = 0.0;  // The first step (the anchor) had ramp 1/30 and no force.
  for (int i = 2; i <= 40; ++i) {
    const double f = -slave.Step({a.Next(Vec3::Zero())}).channel.force_on_proxy.x();
    ASSERT_NEAR(slave.last.ramp, std::min(1.0, i / 30.0), 1e-12) << i;
    ASSERT_GE(f, previous);
    previous = f;
  }
  EXPECT_NEAR(previous, 0.6, 1e-9);
}

TEST(SlaveSupervisor, LimitFlagsAreCounted) {
  SlaveSupervisorParams p = Params();
  p.channel.limits.box_max = Vec3::Constant(0.0105);
  p.channel.limits.max_speed = 1.0;
  p.channel.limits.max_force = 1.0;
  Slave slave(p);
  Proxy a{1};
  slave.Step({a.Next(Vec3::Zero())});
  for (int i = 0; i < 20; ++i) slave.Step({a.Next(Vec3(0.1, 0, 0))});  // 0.1 m away at once.
  // 1 mm per step: 10 steps up to 10 mm, then 10 more clamped back into the box at 10.5 mm.
  EXPECT_EQ(slave.state.counters.speed_limited, 20u);
  EXPECT_EQ(slave.state.counters.position_limited, 10u);
  // The slave stays at 0: 300 N/m x 1 mm + 5 N s/m x 1 m/s, then 300 N/m x 10.5 mm, all > 1 N.
  EXPECT_EQ(slave.state.counters.force_limited, 20u);
  EXPECT_TRUE(slave.last.channel.position_limited);
  EXPECT_EQ(slave.state.counters.cycles, 21u);
}

TEST(SlaveSupervisor, RejectsBadParametersNamingTheKey) {
  SlaveSupervisorParams p;
  p.slave_id = 0;
  p.proxy_timeout = NAN;
  p.force_ramp = -0.01;
  p.max_seq_rate = 0;
  p.channel.coupling.force_scale = 0;
  const std::vector<std::string> problems = p.Validate().problems();
  ASSERT_EQ(problems.size(), 5u);
  EXPECT_EQ(problems[0], "channel.coupling.force_scale: expected a finite value > 0, found 0");
  EXPECT_EQ(problems[1], "slave_id: expected an id >= 1, found 0");
  EXPECT_EQ(problems[2], "proxy_timeout: expected a time in (0, 10] s, found nan");
  EXPECT_EQ(problems[3], "force_ramp: expected a time in [0, 1] s, found -0.01");
  EXPECT_EQ(problems[4], "max_seq_rate: expected a rate in (0, 1e6] Hz, found 0");
  EXPECT_TRUE(Params().Validate().empty());
}

// Rule 7: the age of proxy samples in the slave's clock, with the proxy's estimate of it.
TEST(SlaveSupervisor, ProxySamplesAreJudgedByAgeWithTheProxysEstimateOfThisSlave) {
  constexpr std::int64_t kUs = 1'000;
  const std::int64_t offset = 1'000'000 * kMs;  // Slave's clock minus the proxy's: +1000 s.
  Slave slave;
  slave.state.own_source = 0x55u;
  Proxy a{9};
  // A sample sent `age` before the slave's next step, carrying the estimate about `slave_id`.
  auto next = [&](std::int64_t age, std::uint32_t slave_id = 1) {
    ProxySample s = a.Next(Vec3(0.1, 0, 0));
    s.stamp_ns = slave.now + kMs - age - offset;  // Proxy's clock.
    s.clock.valid = true;
    s.clock.offset_ns = offset;
    s.clock.delay_ns = 100 * kUs;
    s.clock.uncertainty_ns = 150 * kUs;
    s.clock_slave_id = slave_id;
    s.clock_source = 0x55u;
    return s;
  };
  for (int k = 0; k < 5; ++k) slave.Step({next(200 * kUs)});
  EXPECT_EQ(slave.last.mode, SlaveMode::kFollowing);
  ASSERT_TRUE(slave.last.clock.valid);
  EXPECT_EQ(slave.last.clock.offset_ns, -offset);  // The proxy's clock minus the slave's.
  EXPECT_EQ(slave.state.counters.stale, 0u);
  const std::uint64_t seq = slave.last.proxy_seq;
  slave.Step({next(50'100 * kUs)});  // At least 49.95 ms: maybe young.
  EXPECT_EQ(slave.last.proxy_seq, seq + 1);
  slave.Step({next(50'300 * kUs)});  // At least 50.15 ms (less the drift): surely stale.
  EXPECT_EQ(slave.state.counters.stale, 1u);
  EXPECT_EQ(slave.last.proxy_seq, seq + 1);
  EXPECT_TRUE(slave.last.ignored_input);
  slave.Step({next(-60 * kMs)});  // From the future.
  EXPECT_EQ(slave.state.counters.stale, 2u);
  // The echo for the proxy's estimate: the last accepted sample's stamp and arrival.
  EXPECT_EQ(slave.last.proxy_stamp_ns, slave.state.echo_stamp_ns);
  EXPECT_NE(slave.last.proxy_receive_ns, 0);
  // An estimate about another slave is not taken; without one the age is not judged.
  Slave other;
  other.state.own_source = 0x55u;
  Proxy b{9};
  a = b;
  for (int k = 0; k < 5; ++k) other.Step({next(80 * kMs, 2)});
  EXPECT_EQ(other.state.counters.stale, 0u);
  EXPECT_FALSE(other.last.clock.valid);
  EXPECT_EQ(other.last.mode, SlaveMode::kFollowing);
}

// ---------------------------------------------------------------------------------------------
// The bilateral chain in lockstep with the supervisor in the slave and a link in each direction
// that delays (fixed or random), drops, and stalls: the in-process counterpart of
// tests/integration/slave_test.cpp's wall test, with exact bounds.
struct Link {
  struct Item {
    long due;
    ProxySample proxy;
    Vec3 force;
  };
  std::deque<Item> queue;
};

struct DelayedChain {
  EngineParams engine;
  MasterPlantParams master_plant;
  SlaveSupervisorParams slave_params = Params();
  SlavePlantParams slave_plant;
  WallParams wall;
  TremorFilterDesign filter;
  GuidanceField field{LineSegment(Vec3(-1, 0, 0), Vec3(1, 0, 0)), ConstantSpeed{0.0},
                      GuidanceParams{}};
  MasterPlantState master;
  EngineState proxy;
  SlaveSupervisorState slave;
  SlavePlantState tool;
  Vec3 slave_force = Vec3::Zero();  // Newest force_on_proxy the proxy received.
  Vec3 force_on_master = Vec3::Zero();
  Link down, up;  // proxy -> slave, slave -> proxy
  std::mt19937 rng{12345};
  int min_delay = 1, max_delay = 1;  // Periods.
  double loss = 0.0;
  long tick = 0;
  long stall_from = -1, stall_to = -1;  // The slave does not run in [from, to).
  std::uint64_t seq = 0;
  long last_up = 0;  // Tick of the last slave force the proxy received.
  std::vector<ProxySample> arrived;
  SlaveSupervisorOutput slave_out;

  DelayedChain() {
    engine.coupling.stiffness = 200.0;
    engine.coupling.damping = 2.0;
    engine.admittance.velocity_scale = 0.1;
    master_plant.damping = 1.0;
    slave_params.channel.coupling.damping = 10.0;
    slave_params.channel.limits.max_speed = 0.5;  // The default.
    wall.enabled = true;
    wall.point = Vec3(0.01, 0, 0);
    wall.normal = Vec3(-1, 0, 0);
  }
  void Prepare() {
    slave_params.Validate().ThrowIfAny();
    filter = DesignTremorFilter(slave_params.channel.tremor);
    ResetSlaveSupervisor(slave_params, slave);
  }
  int Delay() { return std::uniform_int_distribution<int>(min_delay, max_delay)(rng); }
  bool Lost() { return std::uniform_real_distribution<double>(0, 1)(rng) < loss; }
  void Step(const Vec3& hand) {
    ++tick;
    const std::int64_t now = tick * kMs;
    // Proxy: takes the newest slave force that has arrived.
    while (!up.queue.empty() && up.queue.front().due <= tick) {
      slave_force = up.queue.front().force;
      last_up = tick;
      up.queue.pop_front();
    }
    if (tick - last_up > 50) slave_force.setZero();  // proxy.slave_timeout_ms: the slave is lost.
    EngineInput in;
    in.master_position = master.position;
    in.master_velocity = master.velocity;
    in.external_force = slave_force;
    const EngineOutput out = StepEngine(engine, field, {FixtureKind::kFreehand, false}, proxy, in);
    force_on_master = out.force_on_master;
    ProxySample s;
    s.position = proxy.proxy_position;
    s.seq = ++seq;
    s.source_id = 42;
    s.tracking = true;
    if (!Lost()) down.queue.push_back({tick + Delay(), s, Vec3::Zero()});
    // Slave: everything that has arrived (a stall leaves a backlog). Stalled, the whole process
    // stops (SIGSTOP): loop and plant.
    const bool stalled = tick >= stall_from && tick < stall_to;
    if (!stalled) {
      arrived.clear();
      for (auto it = down.queue.begin(); it != down.queue.end();) {
        if (it->due <= tick) {
          ProxySample p = it->proxy;
          p.arrival_ns = now;
          arrived.push_back(p);
          it = down.queue.erase(it);
        } else {
          ++it;
        }
      }
      SlaveSupervisorInput si;
      si.samples = arrived.data();
      si.sample_count = static_cast<int>(arrived.size());
      si.slave_position = tool.position;
      si.slave_velocity = tool.velocity;
      si.now_ns = now;
      si.dt = 1e-3;
      slave_out = StepSlaveSupervisor(slave_params, filter, slave, si);
      StepSlavePlant(slave_plant, wall, tool, slave_out.channel.coupling_force, 1e-3);
      if (!Lost())
        up.queue.push_back({tick + Delay(), ProxySample{}, slave_out.channel.force_on_proxy});
    }
    StepMasterPlant(master_plant, master, out.force_on_master + hand, 1e-3);
  }
};

TEST(SupervisedSlaveChain, WallForceReachesTheMasterTimesTheForceScaleThroughADelayedLink) {
  // Delays of 1-5 periods each way, fixed or random per sample, with 5 % loss: the value
  // relation of docs/slave.md holds in steady state to 0.2 %, the master holds the hand.
  struct Case {
    int min_delay, max_delay;
    double loss;
  };
  for (double force_scale : {0.5, 1.0}) {
    for (const Case c : {Case{1, 1, 0.0}, Case{3, 3, 0.0}, Case{1, 5, 0.05}}) {
      SCOPED_TRACE("force_scale " + std::to_string(force_scale) + " delay " +
                   std::to_string(c.min_delay) + "-" + std::to_string(c.max_delay));
      DelayedChain chain;
      chain.slave_params.channel.coupling.force_scale = force_scale;
      chain.min_delay = c.min_delay;
      chain.max_delay = c.max_delay;
      chain.loss = c.loss;
      chain.Prepare();
      const Vec3 hand(0.4, 0, 0);
      for (int i = 0; i < 20000; ++i) chain.Step(hand);
      const double contact = chain.tool.contact_force.x();
      EXPECT_LT(contact, -0.1) << "the slave presses on the wall";
      EXPECT_NEAR(chain.force_on_master.x(), force_scale * contact, 2e-3 * std::abs(contact));
      EXPECT_NEAR(chain.force_on_master.x(), -0.4, 1e-3);
      EXPECT_EQ(chain.slave_out.mode, SlaveMode::kFollowing);
      EXPECT_EQ(chain.slave.counters.proxy_losses, 0u);
    }
  }
}

// Within 50 ms of the resume after a stall of `stall_s`: the largest per-period step of the force
// on the master, and the largest per-period growth of the slave force the proxy receives, N.
struct ResumeSteps {
  double master = 0.0, slave = 0.0;
};
ResumeSteps StallAndResume(double stall_s, double force_ramp) {
  DelayedChain chain;
  chain.min_delay = 2;  // Fixed: a quiet steady state (random delays jitter the target).
  chain.max_delay = 2;
  chain.slave_params.force_ramp = force_ramp;
  chain.Prepare();
  const Vec3 hand(0.4, 0, 0);
  for (int i = 0; i < 8000; ++i) chain.Step(hand);
  EXPECT_LT(chain.tool.contact_force.x(), -0.3);  // 0.4 N with force_scale 1.
  chain.stall_from = chain.tick + 1;
  chain.stall_to = chain.stall_from + static_cast<long>(stall_s * 1000);
  while (chain.tick < chain.stall_to) chain.Step(hand);
  ResumeSteps steps;
  Vec3 master = chain.force_on_master, slave = chain.slave_force;
  for (int i = 0; i < 50; ++i) {
    chain.Step(hand);
    steps.master = std::max(steps.master, (chain.force_on_master - master).norm());
    steps.slave = std::max(steps.slave, chain.slave_force.norm() - slave.norm());
    master = chain.force_on_master;
    slave = chain.slave_force;
  }
  // Longer than proxy_timeout: seen as a loss at the resume, so it re-anchored.
  EXPECT_EQ(chain.slave.counters.proxy_losses, 1u);
  EXPECT_EQ(chain.slave_out.mode, SlaveMode::kFollowing);
  return steps;
}

TEST(SupervisedSlaveChain, AStalledSlaveResumesWithoutAForceSpikeOnTheMaster) {
  // The slave presses on the wall; then the whole slave process stalls (SIGSTOP) for 0.05-1 s
  // while the proxy goes on (and drops the slave's force after its slave_timeout, 50 ms). On
  // resume the slave takes the newest proxy sample only, re-anchors, and its force comes back
  // through the ramp. Bound (issue 11): the largest step of the master's force within 50 ms of
  // the resume < 0.3 N, measured per period; and the slave force reaching the proxy grows by
  // < 0.1 N per period (1/30 of the coupling force, which itself moves as the tool settles
  // again: 0.03-0.06 N measured), where without the ramp it comes back in one step (> 0.3 N).
  for (double stall_s : {0.05, 0.1, 0.3, 1.0}) {
    SCOPED_TRACE("stall " + std::to_string(stall_s) + " s");
    const ResumeSteps ramped = StallAndResume(stall_s, 0.03);
    RecordProperty("largest_master_force_step_after_" + std::to_string(stall_s) + "s_N",
                   std::to_string(ramped.master));
    EXPECT_LT(ramped.master, 0.3);
    RecordProperty("largest_slave_force_growth_after_" + std::to_string(stall_s) + "s_N",
                   std::to_string(ramped.slave));
    EXPECT_LT(ramped.slave, 0.1);
    const ResumeSteps stepped = StallAndResume(stall_s, 0.0);
    EXPECT_GT(stepped.slave, 0.3) << "the control without the ramp";
  }
}

TEST(SupervisedSlaveChain, TheWallSceneOfTheMultiProcessTestSettlesInItsWindow) {
  // tests/integration/slave_test.cpp, WallForceReachesTheMasterTimesTheForceScale, in lockstep
  // with its parameters (freehand, K_r 100 N/m, k_sv 0.1, S 0.2, K_2 300 N/m, B_2 5 N s/m,
  // force_scale 0.5, tremor filter on, wall 2000 N/m at 4 mm, hand 0.4 N from t = 0) and a link
  // of 1-2 periods each way. What that test checks on a settled window found at run time (a
  // loaded machine shifts it), here holds at the fixed window 2.4-3.4 s, with exact bounds.
  DelayedChain chain;
  chain.engine.coupling.stiffness = 100.0;
  chain.engine.coupling.damping = 0.35;
  chain.engine.admittance.velocity_scale = 0.1;
  chain.master_plant.mass = 0.06;
  chain.master_plant.damping = 0.5;
  chain.slave_params.channel = SlaveChannelParams{};  // Defaults: filter on, max_speed 0.5 m/s.
  chain.slave_params.channel.scaling.scale = Vec3::Constant(0.2);
  chain.slave_params.channel.coupling.force_scale = 0.5;
  chain.wall.point = Vec3(0.004, 0, 0);
  chain.wall.stiffness = 2000.0;
  chain.wall.damping = 5.0;
  chain.min_delay = 1;
  chain.max_delay = 2;
  chain.Prepare();
  const Vec3 hand(0.4, 0, 0);
  double max_depth = -1.0, contact_sum = 0.0, master_sum = 0.0, depth_sum = 0.0;
  double contact_low = 0.0, contact_high = -1e9;
  int n = 0;
  for (int i = 1; i <= 3400; ++i) {
    chain.Step(hand);
    max_depth = std::max(max_depth, chain.tool.position.x() - 0.004);
    if (i < 2400) continue;
    const double c = chain.tool.contact_force.x();
    contact_sum += c;
    master_sum += chain.force_on_master.x();
    depth_sum += chain.tool.position.x() - 0.004;
    contact_low = std::min(contact_low, c);
    contact_high = std::max(contact_high, c);
    ++n;
  }
  const double contact = contact_sum / n, master = master_sum / n, depth = depth_sum / n;
  RecordProperty("contact_force_N", std::to_string(contact));
  RecordProperty("master_force_N", std::to_string(master));
  EXPECT_LT(contact, -0.5);
  EXPECT_NEAR(master, -0.4, 0.002);
  EXPECT_NEAR(master, 0.5 * contact, 0.002 * std::abs(master));  // The old test allowed 3 %.
  EXPECT_GT(max_depth, 0.0);
  EXPECT_LT(max_depth, 1e-3);
  EXPECT_NEAR(depth, -contact / 2000.0, 0.01e-3);
  EXPECT_LT(std::max(contact_high - contact, contact - contact_low), 0.05 * std::abs(contact))
      << "still oscillating";
  EXPECT_EQ(chain.slave.counters.proxy_losses, 0u);
}

}  // namespace
}  // namespace teleop::core

// ---------------------------------------------------------------------------------------------
// Rule 8: the slave's admittance port of the proxy-slave channel (docs/passivity.md).
namespace teleop::core::rule8 {

constexpr std::uint32_t kOwn = 0x5107u;  // This slave's process.

SlaveSupervisorParams PassiveParams() {
  SlaveSupervisorParams p = Params();
  p.passivity.controller.enabled = true;
  return p;
}

struct PassiveSlave : Slave {
  explicit PassiveSlave(SlaveSupervisorParams p = PassiveParams()) : Slave(p) {
    state.own_source = kOwn;
  }
};

// A proxy sample carrying the proxy's packet of this slave's channel.
ProxySample WithEnergy(ProxySample s, std::uint32_t epoch, std::uint32_t ack, double in,
                       std::uint32_t slave_id = 1, std::uint32_t source = kOwn) {
  s.energy.epoch = epoch;
  s.energy.ack_epoch = ack;
  s.energy.energy_in = in;
  s.energy_slave_id = slave_id;
  s.energy_source = source;
  return s;
}

TEST(SlavePassivity, WithoutBudgetTheCopyIsHeldAndTheProxyFeelsTheDrift) {
  // The tool is held at 0 (a stiff environment): the proxy's steps along +x would be done by
  // the channel against the spring's pull, with no energy received to pay for them.
  SlaveSupervisorParams params = PassiveParams();
  params.drift_stiffness_limit = 1e9;  // The drift spring K_2 S itself (the limit: below).
  PassiveSlave slave(params);
  Proxy proxy{42};
  const double K2 = slave.params.channel.coupling.stiffness;
  for (int i = 1; i <= 200; ++i) {
    slave.Step({proxy.Next(Vec3(1e-5 * i, 0, 0))});
    ASSERT_GE(Budget(slave.state.energy), -1e-15) << "step " << i;
  }
  const SlaveSupervisorOutput& out = slave.last;
  EXPECT_TRUE(out.passivity.valid);
  EXPECT_TRUE(out.passivity.active);
  EXPECT_LE(slave.state.energy.own.out, 1e-15) << "nothing output without budget";
  EXPECT_GT(out.passivity.drift, 1.9e-3);  // x_md = 2 mm, x_r held near its start.
  // The force sent is the one at x_md: the port's force minus K_2 S (x_md - x_r).
  EXPECT_NEAR(out.channel.force_on_proxy.x() - slave.state.port_force.x(),
              -K2 * out.passivity.offset.x(), 1e-12);
  EXPECT_NEAR(out.channel.force_on_proxy.x(), -K2 * (2e-3 - 1e-5), 0.02);
  EXPECT_EQ(out.energy.epoch, 0u);  // Fresh: waits for the proxy's proposal.
}

// The drift spring is force_scale K_2 S per axis, at most drift_stiffness_limit (the nodes: the
// proxy-master coupling's stiffness): S = [3, 0.2, 1] and K_2 = 300 N/m give [900, 60, 300] N/m,
// limited to 100 N/m: [100, 60, 100].
TEST(SlavePassivity, TheDriftSpringIsLimitedPerAxis) {
  SlaveSupervisorParams params = PassiveParams();
  params.channel.scaling.scale = Vec3(3.0, 0.2, 1.0);
  params.drift_stiffness_limit = 100.0;
  ASSERT_EQ(params.channel.coupling.stiffness, 300.0);
  PassiveSlave slave(params);
  Proxy proxy{42};
  for (int i = 1; i <= 200; ++i) slave.Step({proxy.Next(Vec3(1e-5 * i, 2e-5 * i, -1e-5 * i))});
  const SlaveSupervisorOutput& out = slave.last;
  ASSERT_TRUE(out.passivity.valid);
  ASSERT_GT(out.passivity.drift, 1e-3);
  ASSERT_EQ(out.ramp, 1.0);
  const Vec3 spring = out.channel.force_on_proxy - slave.state.port_force;
  const Vec3 expected = -Vec3(100.0, 60.0, 100.0).cwiseProduct(out.passivity.offset);
  for (int axis = 0; axis < 3; ++axis) {
    EXPECT_NEAR(spring[axis], expected[axis], 1e-12) << "axis " << axis;
  }
  params.drift_stiffness_limit = 0.0;
  EXPECT_FALSE(params.Validate().empty());
}

// The sampled spring at the slave's port (docs/passivity.md): the second spring's force on x_r
// changes within a step by force_scale S b0 K_2 per metre, b0 the tremor filter's direct gain:
// with the default 4 Hz filter at 1 kHz well below 1 N/m, without the filter K_2 itself. (The
// damper's B_2 / dt is not counted: its share telescopes.)
TEST(SlavePassivity, ThePortsSampledSpringIsTheChannelsSameSampleStiffness) {
  SlaveChannelParams channel = Params().channel;
  channel.tremor.enabled = true;  // The default 4 Hz filter (Params() turns it off).
  channel.scaling.scale = Vec3(3.0, 0.2, 1.0);
  channel.coupling.force_scale = 0.5;
  const double K2 = channel.coupling.stiffness, B2 = channel.coupling.damping, dt = 1e-3;
  const TremorFilterDesign filter = DesignTremorFilter(channel.tremor);
  ASSERT_GT(filter.count, 0);
  const double b0 = filter.DirectGain();
  EXPECT_GT(b0, 0.0);
  EXPECT_LT(b0, 1e-3);  // A 4 Hz low pass lets little of a step through in one sample.
  const Vec3 k = ChannelPortStiffness(channel, filter, channel.scaling.scale);
  for (int axis = 0; axis < 3; ++axis) {
    EXPECT_NEAR(k[axis], 0.5 * b0 * K2 * channel.scaling.scale[axis], 1e-12);
  }
  // Checked against the channel itself: a step of the followed position moves the force on the
  // proxy by that stiffness plus the damper's B_2 / dt in the same sample (the tool held still).
  SlaveChannelState state;
  SlaveChannelInput input;
  input.dt = dt;
  const Vec3 scale = channel.scaling.scale;
  for (int i = 0; i < 50; ++i) StepSlaveChannel(channel, filter, scale, state, input);
  StepSlaveChannel(channel, filter, scale, state, input);
  SlaveChannelState stepped = state;
  SlaveChannelState held = state;
  const Vec3 dx(1e-4, -2e-4, 3e-4);
  SlaveChannelInput moved = input;
  moved.proxy_position += dx;
  const Vec3 f_moved = StepSlaveChannel(channel, filter, scale, stepped, moved).force_on_proxy;
  const Vec3 f_held = StepSlaveChannel(channel, filter, scale, held, input).force_on_proxy;
  for (int axis = 0; axis < 3; ++axis) {
    const double with_damper = k[axis] * (K2 + B2 / dt) / K2;
    EXPECT_NEAR(f_moved[axis] - f_held[axis], -with_damper * dx[axis], 1e-9 * with_damper + 1e-15)
        << "axis " << axis;
  }
  channel.tremor.enabled = false;
  const TremorFilterDesign none = DesignTremorFilter(channel.tremor);
  EXPECT_EQ(none.DirectGain(), 1.0);
  EXPECT_NEAR(ChannelPortStiffness(channel, none, scale).x(), 0.5 * K2 * 3.0, 1e-9);
}

TEST(SlavePassivity, TheProxysBudgetLetsTheCopyFollowExactly) {
  PassiveSlave slave;
  Proxy proxy{42};
  for (int i = 1; i <= 200; ++i) {
    // The proxy proposed epoch 1 on this fresh slave's packets and put 1 J in at its port.
    slave.Step({WithEnergy(proxy.Next(Vec3(1e-5 * i, 0, 0)), 1, 0, 1.0)});
    ASSERT_LT(slave.last.passivity.drift, 1e-12) << "step " << i;
    ASSERT_FALSE(slave.last.passivity.active);
  }
  EXPECT_EQ(slave.state.energy.epoch, 1u);  // Adopted; the first follow proposes none.
  EXPECT_EQ(slave.state.energy.epochs_started, 1u);
  EXPECT_GT(slave.state.energy.own.out, 0.0);
  EXPECT_LE(slave.state.energy.own.out, 1.0);
  EXPECT_EQ(slave.last.energy.epoch, 1u);
  EXPECT_EQ(slave.last.energy.ack_epoch, 1u);
}

TEST(SlavePassivity, ClutchReleaseAndLossProposeANewEpochTheProxyMustAcknowledge) {
  PassiveSlave slave;
  Proxy proxy{42};
  double x = 0.0;
  auto next = [&](bool clutch, std::uint32_t epoch, std::uint32_t ack, double in) {
    x += 1e-5;
    return WithEnergy(proxy.Next(Vec3(x, 0, 0), true, clutch), epoch, ack, in);
  };
  for (int i = 0; i < 50; ++i) slave.Step({next(false, 1, 0, 1.0)});
  ASSERT_EQ(slave.state.energy.epoch, 1u);
  for (int i = 0; i < 10; ++i) slave.Step({next(true, 1, 1, 1.0)});
  EXPECT_EQ(slave.last.mode, SlaveMode::kClutched);
  EXPECT_FALSE(slave.last.passivity.valid);  // Held: the port is not stepped.
  EXPECT_EQ(slave.state.energy.epoch, 1u);
  slave.Step({next(false, 1, 1, 1.0)});  // Released: x_r restarts on the proxy, new epoch.
  EXPECT_EQ(slave.state.energy.epoch, 2u);
  EXPECT_TRUE(slave.state.energy.awaiting_ack);
  EXPECT_NEAR(Budget(slave.state.energy), 0.0, 1e-15);  // No spurious budget after a reset.
  EXPECT_LT(slave.last.passivity.drift, 1e-12);
  slave.Step({next(false, 1, 1, 2.0)});  // In flight: the old epoch is not credited.
  EXPECT_NEAR(Budget(slave.state.energy), 0.0, 1e-15);
  EXPECT_GE(slave.state.energy.ignored_epoch, 1u);
  slave.Step({next(false, 2, 2, 0.5)});  // The proxy adopted it.
  EXPECT_FALSE(slave.state.energy.awaiting_ack);
  EXPECT_NEAR(Budget(slave.state.energy) + slave.state.energy.own.out, 0.5, 1e-12);
  // A loss and the proxy's return: another epoch.
  slave.Idle(60);
  EXPECT_EQ(slave.last.mode, SlaveMode::kProxyLost);
  slave.Step({next(false, 2, 2, 0.5)});  // Re-adopted: held one step (rule 3) ...
  EXPECT_EQ(slave.state.energy.epoch, 2u);
  slave.Step({next(false, 2, 2, 0.5)});  // ... then follows in a new epoch.
  EXPECT_EQ(slave.state.energy.epoch, 3u);
}

TEST(SlavePassivity, OnlyPacketsAboutThisSlavesProcessFromTheLockedProxyAreTaken) {
  PassiveSlave slave;
  Proxy proxy{42}, other{43};
  slave.Step({WithEnergy(proxy.Next(Vec3::Zero()), 1, 0, 1.0, 2)});            // About slave 2.
  slave.Step({WithEnergy(proxy.Next(Vec3::Zero()), 1, 0, 1.0, 1, kOwn + 1)});  // Another process.
  slave.Step({WithEnergy(other.Next(Vec3::Zero()), 1, 0, 1.0)});               // A foreign proxy.
  EXPECT_EQ(slave.state.energy.epoch, 0u);
  EXPECT_EQ(Budget(slave.state.energy), 0.0);
  slave.Step({WithEnergy(proxy.Next(Vec3::Zero()), 1, 0, 1.0)});
  EXPECT_EQ(slave.state.energy.epoch, 1u);
  EXPECT_EQ(slave.state.energy.peer_in, 1.0);
}

TEST(SlavePassivity, NonFiniteAndDecreasingEnergiesAreRejectedAndCounted) {
  PassiveSlave slave;
  Proxy proxy{42};
  slave.Step({WithEnergy(proxy.Next(Vec3::Zero()), 1, 0, 1.0)});
  slave.Step({WithEnergy(proxy.Next(Vec3::Zero()), 1, 1, std::nan(""))});
  slave.Step({WithEnergy(proxy.Next(Vec3::Zero()), 1, 1, 0.5)});
  EXPECT_EQ(slave.state.energy.rejected_invalid, 1u);
  EXPECT_EQ(slave.state.energy.rejected_decreasing, 1u);
  EXPECT_EQ(slave.state.energy.peer_in, 1.0);  // The largest kept.
}

TEST(SlavePassivity, OffTheCopyIsTheProxyAndTheMonitorReportsTheActiveChannel) {
  SlaveSupervisorParams p = PassiveParams();
  p.passivity.controller.enabled = false;
  PassiveSlave slave(p);
  Proxy proxy{42};
  for (int i = 1; i <= 1000; ++i) {
    slave.Step({proxy.Next(Vec3(1e-5 * i, 0, 0))});
    ASSERT_EQ(slave.last.passivity.drift, 0.0);
  }
  EXPECT_TRUE(slave.last.passivity_alarm) << "duty " << slave.state.monitor.duty;
  EXPECT_GT(slave.state.energy.own.out, 0.0);  // Observed: the channel output unpaid energy.
}

}  // namespace teleop::core::rule8
