// The proxy's rules (docs/safety.md, "Proxy rules"), deterministic, without DDS: every time is an
// argument. References are the engine alone (core::StepEngine) fed what the rule says it should
// see, so the comparisons are exact.
#include <teleop/core/proxy_supervisor.hpp>

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <new>
#include <random>

// Counts every heap allocation of this test program.
static std::atomic<long> g_allocations{0};
void* operator new(std::size_t size) {
  ++g_allocations;
  if (void* p = std::malloc(size ? size : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace teleop::core {
namespace {

constexpr std::int64_t kMs = 1'000'000;
constexpr std::uint32_t kMasterA = 0xA0A0A0A0u;
constexpr std::uint32_t kMasterB = 0xB0B0B0B0u;
const FixtureSelection kActive{FixtureKind::kActive, true};

GuidanceField LineField(const Vec3& start, const Vec3& end) {
  return GuidanceField(LineSegment(start, end), ConstantSpeed{0.05}, GuidanceParams{});
}

ProxySupervisorParams Params() {
  ProxySupervisorParams p;
  p.engine.coupling.stiffness = 100.0;  // N/m: forces of a few centinewtons on this path.
  p.master_timeout = 0.05;
  p.slave_timeout = 0.05;
  p.nominal_dt = 0.001;
  // Supervision only: the passivity of the channel is tested in passivity_test.cpp.
  p.passivity.controller.enabled = false;
  return p;
}

/// A master sample stamped at `t_ns`, taken by the proxy 0.2 ms later.
ProxyMasterSample Master(std::uint32_t source, std::uint64_t seq, std::int64_t t_ns,
                         const Vec3& position, const Vec3& velocity = Vec3::Zero()) {
  ProxyMasterSample m;
  m.source_id = source;
  m.seq = seq;
  m.stamp_ns = t_ns;
  m.arrival_ns = t_ns + kMs / 5;
  m.position = position;
  m.velocity = velocity;
  return m;
}

ProxySlaveSample Slave(std::uint32_t id, std::uint32_t source, std::int64_t t_ns, const Vec3& f) {
  ProxySlaveSample s;
  s.slave_id = id;
  s.source_id = source;
  s.arrival_ns = t_ns;
  s.force_on_proxy = f;
  return s;
}

/// A master moving slowly along the line, m.
Vec3 Path(int i) { return Vec3(0.02 + 1e-5 * i, 0.004 * std::sin(0.003 * i), 0.001); }

/// One cycle with one sample: accept, step at its arrival.
ProxySupervisorOutput Cycle(const ProxySupervisorParams& params, const GuidanceField& field,
                            ProxySupervisorState& state, const ProxyMasterSample& m,
                            FixtureSelection selection = kActive) {
  AcceptMasterSample(state, m);
  return StepProxySupervisor(params, field, selection, state, m.arrival_ns);
}

/// The engine alone: reset at `x0` as the supervisor does on a (re)appearance.
struct Reference {
  EngineState engine;
  Vec3 Reset(const ProxySupervisorParams& params, const GuidanceField& field, const Vec3& x0,
             const Vec3& external = Vec3::Zero()) {
    ResetEngine(engine, x0, kActive);
    return Step(params, field, x0, params.nominal_dt, external);
  }
  Vec3 Step(const ProxySupervisorParams& params, const GuidanceField& field, const Vec3& x,
            double dt, const Vec3& external = Vec3::Zero()) {
    EngineInput in;
    in.master_position = x;
    in.dt = dt;
    in.external_force = external;
    return StepEngine(params.engine, field, kActive, engine, in).force_on_master;
  }
};

TEST(ProxySupervisor, FirstSampleInitialisesTheProxyAtTheMaster) {
  const ProxySupervisorParams params = Params();
  const GuidanceField field = LineField(Vec3::Zero(), Vec3(0.2, 0, 0));
  ProxySupervisorState state;
  EXPECT_EQ(state.tracking, ProxyTracking::kWaitingForMaster);
  const Vec3 x0(0.05, 0.01, 0.0);
  const ProxySupervisorOutput out = Cycle(params, field, state, Master(kMasterA, 7, 100 * kMs, x0));
  ASSERT_TRUE(out.command);
  EXPECT_TRUE(out.reinitialised);
  EXPECT_EQ(out.master_seq, 7u);
  EXPECT_EQ(state.tracking, ProxyTracking::kTracking);
  EXPECT_EQ(state.master_source, kMasterA);
  EXPECT_EQ(state.master_resets, 1u);
  Reference ref;
  EXPECT_EQ(out.force_on_master, ref.Reset(params, field, x0));
  // One period after the reset the coupling has barely stretched (v_d dt): no spike.
  EXPECT_LT(out.force_on_master.norm(), 1.5 * 100.0 * 0.05 * 0.001);
}

TEST(ProxySupervisor, StepsEverySampleWithDtFromTheStampsClampedOnceByTheEngine) {
  const ProxySupervisorParams params = Params();
  const GuidanceField field = LineField(Vec3::Zero(), Vec3(0.2, 0, 0));
  ProxySupervisorState state;
  Reference ref;
  const std::int64_t gaps_ms[] = {1, 2, 1, 3, 20, 1, 7, 1, 1, 40};  // 20, 40 ms > max_step 10 ms.
  std::int64_t t = 1000 * kMs;
  Vec3 expected = ref.Reset(params, field, Path(0));
  EXPECT_EQ(Cycle(params, field, state, Master(kMasterA, 1, t, Path(0))).force_on_master, expected);
  double largest = 0.0;
  for (int i = 1; i < 300; ++i) {
    const std::int64_t gap = gaps_ms[i % 10] * kMs;
    t += gap;
    const ProxySupervisorOutput out = Cycle(
        params, field, state, Master(kMasterA, static_cast<std::uint64_t>(i + 1), t, Path(i)));
    ASSERT_TRUE(out.command);
    ASSERT_FALSE(out.reinitialised) << i;
    // The engine given the raw stamp difference (it clamps to max_step itself).
    expected = ref.Step(params, field, Path(i), static_cast<double>(gap) * 1e-9);
    ASSERT_EQ(out.force_on_master, expected) << i;
    largest = std::max(largest, out.force_on_master.norm());
  }
  EXPECT_GT(largest, 0.02);  // The fixture acts: the comparison is not between zeros.
  EXPECT_EQ(state.master_resets, 1u);
  EXPECT_EQ(state.steps, 300u);
}

TEST(ProxySupervisor, RepeatedReorderedAndUnadvancedSamplesAreIgnored) {
  const ProxySupervisorParams params = Params();
  const GuidanceField field = LineField(Vec3::Zero(), Vec3(0.2, 0, 0));
  ProxySupervisorState state;
  for (int i = 1; i <= 3; ++i) {
    EXPECT_TRUE(Cycle(params, field, state, Master(kMasterA, i, i * kMs, Path(i))).command);
  }
  const Vec3 proxy = state.engine.proxy_position;
  EXPECT_FALSE(Cycle(params, field, state, Master(kMasterA, 3, 4 * kMs, Path(9))).command);
  EXPECT_FALSE(Cycle(params, field, state, Master(kMasterA, 2, 5 * kMs, Path(9))).command);
  EXPECT_FALSE(Cycle(params, field, state, Master(kMasterA, 4, 3 * kMs, Path(9))).command);
  EXPECT_EQ(state.master_duplicates, 3u);
  EXPECT_EQ(state.engine.proxy_position, proxy);
  EXPECT_EQ(state.master_seq, 3u);
  const ProxySupervisorOutput out =
      Cycle(params, field, state, Master(kMasterA, 5, 6 * kMs, Path(4)));
  EXPECT_TRUE(out.command);
  EXPECT_FALSE(out.reinitialised);
  EXPECT_EQ(state.master_resets, 1u);
}

// One sample with the followed master's source_id and a seq (and stamp) far ahead makes every real
// sample look old: the real stream is locked out only until the master is declared lost, then it
// re-initialises the proxy (bumpless) and is followed again.
TEST(ProxySupervisor, ASeqFarAheadLocksTheMasterOutForOneTimeoutAtMost) {
  const ProxySupervisorParams params = Params();
  const GuidanceField field = LineField(Vec3::Zero(), Vec3(0.2, 0, 0));
  ProxySupervisorState state;
  int i = 0;
  for (; i < 100; ++i) Cycle(params, field, state, Master(kMasterA, i + 1, i * kMs, Path(i)));
  ProxyMasterSample spoofed = Master(kMasterA, ~std::uint64_t{0}, std::int64_t{1} << 62, Path(i));
  spoofed.arrival_ns = i * kMs + kMs / 5;  // Taken now, by the proxy's clock.
  Cycle(params, field, state, spoofed);
  const std::int64_t spoofed_at = i * kMs;
  std::int64_t followed_again = -1;
  for (++i; i < 300 && followed_again < 0; ++i) {
    const ProxySupervisorOutput out =
        Cycle(params, field, state, Master(kMasterA, i + 1, i * kMs, Path(i)));
    if (out.command) {
      EXPECT_TRUE(out.reinitialised);
      followed_again = i * kMs;
    }
  }
  ASSERT_GT(followed_again, 0);
  EXPECT_LE(followed_again - spoofed_at, 52 * kMs);
  EXPECT_EQ(state.master_source, kMasterA);
  // And it is tracked normally afterwards.
  EXPECT_FALSE(
      Cycle(params, field, state, Master(kMasterA, i + 1, i * kMs, Path(i))).reinitialised);
}

TEST(ProxySupervisor, NonFiniteMasterSamplesAreRejectedAndCounted) {
  const ProxySupervisorParams params = Params();
  const GuidanceField field = LineField(Vec3::Zero(), Vec3(0.2, 0, 0));
  ProxySupervisorState state;
  Cycle(params, field, state, Master(kMasterA, 1, kMs, Path(0)));
  const Vec3 proxy = state.engine.proxy_position;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(AcceptMasterSample(state, Master(kMasterA, 2, 2 * kMs, Vec3(nan, 0, 0))));
  EXPECT_FALSE(AcceptMasterSample(state, Master(kMasterA, 3, 3 * kMs, Path(1), Vec3(0, inf, 0))));
  EXPECT_FALSE(StepProxySupervisor(params, field, kActive, state, 3 * kMs).command);
  EXPECT_EQ(state.master_non_finite, 2u);
  EXPECT_EQ(state.engine.proxy_position, proxy);
  // A NaN from another source is rejected as non-finite too, before anything else.
  EXPECT_FALSE(AcceptMasterSample(state, Master(kMasterB, 1, 4 * kMs, Vec3(nan, nan, nan))));
  EXPECT_EQ(state.master_non_finite, 3u);
  EXPECT_EQ(state.master_foreign, 0u);
}

// Finite but implausible (found by tests/fuzz: 1e300 overflowed the engine to NaN): rejected
// like NaN, under the same counter; values at the bound are still taken.
TEST(ProxySupervisor, ImplausibleMasterSamplesAreRejectedLikeNonFiniteOnes) {
  const ProxySupervisorParams params = Params();
  const GuidanceField field = LineField(Vec3::Zero(), Vec3(0.2, 0, 0));
  ProxySupervisorState state;
  Cycle(params, field, state, Master(kMasterA, 1, kMs, Path(0)));
  EXPECT_FALSE(AcceptMasterSample(state, Master(kMasterA, 2, 2 * kMs, Vec3(1e300, 0, 0))));
  EXPECT_FALSE(AcceptMasterSample(
      state, Master(kMasterA, 3, 3 * kMs, Path(1), Vec3(0, 0, -1.001 * kMaxMasterSpeed))));
  EXPECT_EQ(state.master_non_finite, 2u);
  const ProxySupervisorOutput out = StepProxySupervisor(params, field, kActive, state, 3 * kMs);
  EXPECT_FALSE(out.command);
  EXPECT_TRUE(
      AcceptMasterSample(state, Master(kMasterA, 4, 4 * kMs, Vec3(kMaxMasterPosition, 0, 0))));
  const ProxySupervisorOutput at_bound =
      StepProxySupervisor(params, field, kActive, state, 4 * kMs);
  EXPECT_TRUE(at_bound.command);
  EXPECT_TRUE(at_bound.force_on_master.allFinite());
  EXPECT_TRUE(state.engine.proxy_position.allFinite());
}

TEST(ProxySupervisor, MasterLossZeroesTheForceAndReappearanceReinitialisesAtTheMaster) {
  const ProxySupervisorParams params = Params();
  const GuidanceField field = LineField(Vec3::Zero(), Vec3(0.2, 0, 0));
  ProxySupervisorState state;
  int i = 0;
  for (; i < 200; ++i) {
    ProxyMasterSample m = Master(kMasterA, i + 1, i * kMs, Path(i));
    m.buttons = 1;
    Cycle(params, field, state, m);
  }
  ASSERT_GT(state.force_on_master.norm(), 0.02);
  const std::int64_t last_arrival = state.master_arrival_ns;
  // Silent up to the timeout: still tracking (no commands: nothing to answer).
  ProxySupervisorOutput out =
      StepProxySupervisor(params, field, kActive, state, last_arrival + 50 * kMs);
  EXPECT_FALSE(out.command);
  EXPECT_FALSE(out.master_lost);
  EXPECT_EQ(state.tracking, ProxyTracking::kTracking);
  EXPECT_EQ(state.master_buttons, 1u);
  out = StepProxySupervisor(params, field, kActive, state, last_arrival + 51 * kMs);
  EXPECT_TRUE(out.master_lost);
  EXPECT_FALSE(out.command);
  EXPECT_EQ(state.tracking, ProxyTracking::kMasterLost);
  EXPECT_EQ(state.force_on_master, Vec3::Zero());
  EXPECT_EQ(state.master_buttons, 0u);
  EXPECT_EQ(state.master_losses, 1u);
  // It comes back elsewhere: the proxy starts again at its position, as on a first sample.
  const Vec3 x(0.1, 0.02, 0.0);
  out = Cycle(params, field, state, Master(kMasterA, i + 1, i * kMs + 300 * kMs, x));
  ASSERT_TRUE(out.command);
  EXPECT_TRUE(out.reinitialised);
  EXPECT_EQ(state.master_resets, 2u);
  Reference ref;
  EXPECT_EQ(out.force_on_master, ref.Reset(params, field, x));
}

TEST(ProxySupervisor, ASecondMasterInterleavedNeverReinitialisesAndIsReported) {
  const ProxySupervisorParams params = Params();
  const GuidanceField field = LineField(Vec3::Zero(), Vec3(0.2, 0, 0));
  ProxySupervisorState state, alone;  // `alone` hears master A only.
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> where(-0.1, 0.1);
  const int n = 4000;  // 4 s at 1 kHz each (the attack measured 7,723 resets in 4 s).
  Cycle(params, field, state, Master(kMasterA, 1, 9 * kMs, Path(0)));  // A is followed first.
  Cycle(params, field, alone, Master(kMasterA, 1, 9 * kMs, Path(0)));
  for (int i = 1; i < n; ++i) {
    const std::int64_t t = 10 * kMs + i * kMs;
    const ProxyMasterSample a = Master(kMasterA, i + 1, t, Path(i));
    // A plausible foreign stream: fresh stamps, rising seq far ahead, positions anywhere.
    const ProxyMasterSample b =
        Master(kMasterB, 1'000'000 + i, t + kMs / 2, Vec3(where(rng), where(rng), where(rng)));
    if (i % 3 == 0) {
      AcceptMasterSample(state, b);
      AcceptMasterSample(state, a);
    } else {
      AcceptMasterSample(state, a);
      AcceptMasterSample(state, b);
    }
    const ProxySupervisorOutput out =
        StepProxySupervisor(params, field, kActive, state, b.arrival_ns);
    const ProxySupervisorOutput expected = Cycle(params, field, alone, a);
    ASSERT_TRUE(out.command) << i;
    ASSERT_EQ(out.force_on_master, expected.force_on_master) << i;
    ASSERT_EQ(out.master_seq, a.seq);
    ASSERT_TRUE(state.second_master) << i;
  }
  EXPECT_EQ(state.master_resets, 1u);
  EXPECT_EQ(state.master_foreign, static_cast<std::uint32_t>(n - 1));
  EXPECT_EQ(state.second_master_source, kMasterB);
  EXPECT_EQ(state.master_source, kMasterA);
  // B stops: the report clears once it was silent for master_timeout.
  const std::int64_t b_last = state.second_master_arrival_ns;
  for (int i = n; i < n + 60; ++i) {
    Cycle(params, field, state, Master(kMasterA, i + 1, 10 * kMs + i * kMs, Path(i)));
  }
  EXPECT_GT(state.master_arrival_ns - b_last, 50 * kMs);
  EXPECT_FALSE(state.second_master);
}

TEST(ProxySupervisor, AnotherSourceIsAdoptedOnlyAfterTheFollowedMasterWasSilentForTheTimeout) {
  const ProxySupervisorParams params = Params();
  const GuidanceField field = LineField(Vec3::Zero(), Vec3(0.2, 0, 0));
  ProxySupervisorState state;
  int i = 0;
  for (; i < 100; ++i) Cycle(params, field, state, Master(kMasterA, i + 1, i * kMs, Path(i)));
  const std::int64_t a_last = state.master_arrival_ns;
  // A falls silent; B (a second master_node) goes on every millisecond.
  std::int64_t adopted_at = -1;
  for (int k = 1; k <= 100 && adopted_at < 0; ++k) {
    const ProxyMasterSample b = Master(kMasterB, k, a_last + k * kMs - kMs / 5, Vec3(0.1, 0, 0));
    const ProxySupervisorOutput out = Cycle(params, field, state, b);
    if (out.command) {
      EXPECT_TRUE(out.reinitialised);
      adopted_at = b.arrival_ns;
    }
  }
  ASSERT_GT(adopted_at, 0);
  EXPECT_GT(adopted_at - a_last, 50 * kMs);
  EXPECT_LE(adopted_at - a_last, 52 * kMs);
  EXPECT_EQ(state.master_source, kMasterB);
  EXPECT_EQ(state.master_resets, 2u);
  EXPECT_EQ(state.master_losses, 1u);
  EXPECT_FALSE(state.second_master);  // B is the followed master now, not a second one.
  Reference ref;
  EXPECT_EQ(state.force_on_master, ref.Reset(params, field, Vec3(0.1, 0, 0)));
  // A, back with its old stream, is now the foreign one.
  EXPECT_FALSE(AcceptMasterSample(state, Master(kMasterA, 1000, a_last + 200 * kMs, Path(0))));
  EXPECT_EQ(state.master_source, kMasterB);
}

TEST(ProxySupervisor, AStallWithABacklogStepsFromTheNewestSampleOnly) {
  const ProxySupervisorParams params = Params();
  const GuidanceField field = LineField(Vec3::Zero(), Vec3(0.2, 0, 0));
  ProxySupervisorState state;
  int i = 0;
  for (; i < 200; ++i) Cycle(params, field, state, Master(kMasterA, i + 1, i * kMs, Path(i)));
  const Vec3 before = state.force_on_master;
  ASSERT_GT(before.norm(), 0.02);
  // The proxy is stopped for 0.3 s while the master goes on; on resume the reader holds the
  // newest 16 samples (KEEP_LAST 16), all taken at once.
  const std::int64_t resume = (i + 300) * kMs;
  const int newest = i + 299;
  const Vec3 x = Vec3(0.06, -0.01, 0.0);  // Where the hand is now.
  for (int k = newest - 15; k <= newest; ++k) {
    ProxyMasterSample m = Master(kMasterA, k + 1, k * kMs, k == newest ? x : Path(k));
    m.arrival_ns = resume;
    AcceptMasterSample(state, m);
  }
  ProxySupervisorOutput out = StepProxySupervisor(params, field, kActive, state, resume);
  ASSERT_TRUE(out.command);
  EXPECT_TRUE(out.reinitialised);
  EXPECT_EQ(out.master_seq, static_cast<std::uint64_t>(newest + 1));
  EXPECT_EQ(state.master_backlog_dropped, 15u);
  EXPECT_EQ(state.steps, 201u);  // One step for the whole backlog: nothing replayed.
  Reference ref;
  EXPECT_EQ(out.force_on_master, ref.Reset(params, field, x));  // Starts again at the master.
  EXPECT_LT(out.force_on_master.norm(), 0.5 * before.norm());
  // The next cycle goes on normally.
  out = Cycle(params, field, state, Master(kMasterA, newest + 2, (newest + 1) * kMs, x));
  EXPECT_FALSE(out.reinitialised);
  EXPECT_EQ(out.force_on_master, ref.Step(params, field, x, 0.001));
}

TEST(ProxySupervisor, AShortStallStepsOnceFromTheNewestSampleWithItsStampDifference) {
  const ProxySupervisorParams params = Params();
  const GuidanceField field = LineField(Vec3::Zero(), Vec3(0.2, 0, 0));
  ProxySupervisorState state;
  Reference ref;
  ref.Reset(params, field, Path(0));
  int i = 0;
  for (; i < 100; ++i) {
    Cycle(params, field, state, Master(kMasterA, i + 1, i * kMs, Path(i)));
    if (i > 0) ref.Step(params, field, Path(i), 0.001);
  }
  // 5 ms late (below the timeout): 5 samples at once.
  const std::int64_t resume = (i + 5) * kMs;
  for (int k = i; k < i + 5; ++k) {
    ProxyMasterSample m = Master(kMasterA, k + 1, k * kMs, Path(k));
    m.arrival_ns = resume;
    AcceptMasterSample(state, m);
  }
  const ProxySupervisorOutput out = StepProxySupervisor(params, field, kActive, state, resume);
  ASSERT_TRUE(out.command);
  EXPECT_FALSE(out.reinitialised);
  EXPECT_EQ(state.master_backlog_dropped, 4u);
  EXPECT_EQ(out.force_on_master, ref.Step(params, field, Path(i + 4), 0.005));
}

TEST(ProxySupervisor, AGapInTheMastersStampsLongerThanTheTimeoutReinitialises) {
  const ProxySupervisorParams params = Params();
  const GuidanceField field = LineField(Vec3::Zero(), Vec3(0.2, 0, 0));
  ProxySupervisorState state;
  int i = 0;
  for (; i < 100; ++i) Cycle(params, field, state, Master(kMasterA, i + 1, i * kMs, Path(i)));
  // The master stalled 80 ms but its next sample arrives 1 ms after the previous one (queued).
  ProxyMasterSample m = Master(kMasterA, i + 1, (i + 80) * kMs, Path(i));
  m.arrival_ns = state.master_arrival_ns + kMs;
  const ProxySupervisorOutput out = Cycle(params, field, state, m);
  EXPECT_TRUE(out.reinitialised);
  EXPECT_EQ(state.master_resets, 2u);
}

TEST(ProxySupervisor, LiveSlavesForcesAreSummedAndASilentOneLeavesTheSum) {
  const ProxySupervisorParams params = Params();
  const GuidanceField field = LineField(Vec3::Zero(), Vec3(0.2, 0, 0));
  ProxySupervisorState state;
  Reference ref;
  const Vec3 f1(0.1, 0.0, 0.05), f2(-0.02, 0.03, 0.0);
  ref.Reset(params, field, Path(0), f1 + f2);
  int i = 0;
  for (; i < 100; ++i) {
    const std::int64_t t = i * kMs;
    AcceptSlaveSample(params, state, Slave(1, 11, t, f1));
    AcceptSlaveSample(params, state, Slave(2, 22, t, f2));
    const ProxySupervisorOutput out =
        Cycle(params, field, state, Master(kMasterA, i + 1, t, Path(i)));
    if (i > 0) {
      ASSERT_EQ(out.force_on_master, ref.Step(params, field, Path(i), 0.001, f1 + f2));
    }
    ASSERT_EQ(state.slave_force, f1 + f2);
  }
  EXPECT_EQ(state.slaves_active, 2);
  // Slave 2 falls silent: gone from the sum after slave_timeout, counted once.
  const std::int64_t silent_from = (i - 1) * kMs;
  for (; i < 200; ++i) {
    const std::int64_t t = i * kMs;
    AcceptSlaveSample(params, state, Slave(1, 11, t, f1));
    Cycle(params, field, state, Master(kMasterA, i + 1, t, Path(i)));
    const bool live2 = state.master_arrival_ns - silent_from <= 50 * kMs;
    ASSERT_EQ(state.slave_force, live2 ? Vec3(f1 + f2) : f1) << i;
  }
  EXPECT_EQ(state.slaves_active, 1);
  EXPECT_EQ(state.slaves_lost, 1);
  EXPECT_EQ(state.slave_losses, 1u);
}

TEST(ProxySupervisor, ASecondProcessWithTheSameSlaveIdIsIgnoredWhileTheFirstIsAlive) {
  const ProxySupervisorParams params = Params();
  ProxySupervisorState state;
  const GuidanceField field = LineField(Vec3::Zero(), Vec3(0.2, 0, 0));
  const Vec3 fa(0.1, 0, 0), fb(-0.4, 0.2, 0);
  for (int i = 0; i < 500; ++i) {
    const std::int64_t t = i * kMs;
    EXPECT_TRUE(AcceptSlaveSample(params, state, Slave(3, 0xAAu, t, fa)));
    EXPECT_FALSE(AcceptSlaveSample(params, state, Slave(3, 0xBBu, t + kMs / 2, fb)));
    StepProxySupervisor(params, field, kActive, state, t + kMs / 2);
    ASSERT_EQ(state.slave_force, fa) << i;
  }
  EXPECT_EQ(state.slaves_rejected, 500u);
  EXPECT_EQ(state.slaves_used, 1);
}

TEST(ProxySupervisor, ARestartedSlaveIsAdoptedOnceTheOldProcessIsSilent) {
  const ProxySupervisorParams params = Params();
  ProxySupervisorState state;
  const GuidanceField field = LineField(Vec3::Zero(), Vec3(0.2, 0, 0));
  const Vec3 fa(0.1, 0, 0), fb(0.0, 0.3, 0);
  for (int i = 0; i <= 10; ++i) AcceptSlaveSample(params, state, Slave(1, 0xAAu, i * kMs, fa));
  const std::int64_t last = 10 * kMs;
  EXPECT_FALSE(AcceptSlaveSample(params, state, Slave(1, 0xBBu, last + 50 * kMs, fb)));
  EXPECT_TRUE(AcceptSlaveSample(params, state, Slave(1, 0xBBu, last + 51 * kMs, fb)));
  StepProxySupervisor(params, field, kActive, state, last + 51 * kMs);
  EXPECT_EQ(state.slave_force, fb);
  EXPECT_EQ(state.slaves_used, 1);  // Same id, same slot.
  EXPECT_EQ(state.slaves_active, 1);
  EXPECT_EQ(state.slaves_rejected, 1u);
  // The old process, if it came back, is now the second one.
  EXPECT_FALSE(AcceptSlaveSample(params, state, Slave(1, 0xAAu, last + 52 * kMs, fa)));
}

TEST(ProxySupervisor, AFullTableRejectsFurtherSlaveIds) {
  const ProxySupervisorParams params = Params();
  ProxySupervisorState state;
  const GuidanceField field = LineField(Vec3::Zero(), Vec3(0.2, 0, 0));
  for (int id = 1; id <= kProxySlaveCapacity; ++id) {
    EXPECT_TRUE(AcceptSlaveSample(params, state, Slave(id, 100 + id, kMs, Vec3(0.01, 0, 0))));
  }
  EXPECT_FALSE(AcceptSlaveSample(params, state, Slave(99, 999, kMs, Vec3(5.0, 0, 0))));
  StepProxySupervisor(params, field, kActive, state, kMs);
  EXPECT_EQ(state.slaves_rejected, 1u);
  EXPECT_EQ(state.slaves_active, kProxySlaveCapacity);
  EXPECT_NEAR(state.slave_force.x(), 0.01 * kProxySlaveCapacity, 1e-12);
  // Known ids keep their slots.
  EXPECT_TRUE(AcceptSlaveSample(params, state, Slave(5, 105, 2 * kMs, Vec3(0.01, 0, 0))));
}

TEST(ProxySupervisor, NonFiniteSlaveForceIsRejected) {
  const ProxySupervisorParams params = Params();
  ProxySupervisorState state;
  const GuidanceField field = LineField(Vec3::Zero(), Vec3(0.2, 0, 0));
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_TRUE(AcceptSlaveSample(params, state, Slave(1, 1, kMs, Vec3(0.2, 0, 0))));
  EXPECT_FALSE(AcceptSlaveSample(params, state, Slave(1, 1, 2 * kMs, Vec3(nan, 0, 0))));
  EXPECT_FALSE(AcceptSlaveSample(
      params, state, Slave(2, 2, 2 * kMs, Vec3(0, std::numeric_limits<double>::infinity(), 0))));
  StepProxySupervisor(params, field, kActive, state, 2 * kMs);
  EXPECT_EQ(state.slave_force, Vec3(0.2, 0, 0));
  EXPECT_EQ(state.slaves_rejected, 2u);
  EXPECT_EQ(state.slaves_used, 1);  // The rejected id took no slot.
  // Finite but implausible (1e300 overflowed the engine: tests/fuzz) is rejected alike.
  EXPECT_FALSE(AcceptSlaveSample(params, state, Slave(1, 1, 3 * kMs, Vec3(0, 0, 1e300))));
  EXPECT_FALSE(
      AcceptSlaveSample(params, state, Slave(1, 1, 3 * kMs, Vec3(-1.001 * kMaxSlaveForce, 0, 0))));
  EXPECT_EQ(state.slaves_rejected, 4u);
  EXPECT_TRUE(AcceptSlaveSample(params, state, Slave(1, 1, 3 * kMs, Vec3(kMaxSlaveForce, 0, 0))));
}

// A trajectory change moves the desired force (eq. 13 acts at once); the engine's continuity ramp
// (the only one) fades the step out over switch_ramp_time: without it the force jumps.
TEST(ProxySupervisor, ATrajectoryChangeIsFadedOutByTheEnginesRamp) {
  ProxySupervisorParams params = Params();
  params.engine.switch_ramp_time = 0.1;
  params.engine.active.velocity_gain = 1.0;
  const FixtureSelection direct{FixtureKind::kDirectActive, true};
  const GuidanceField along_x = LineField(Vec3::Zero(), Vec3(0.2, 0, 0));
  const GuidanceField along_y = LineField(Vec3(0.0, -0.1, 0), Vec3(0.0, 0.1, 0));
  struct Run {
    double steady = 0.0, at_change = 0.0;
    Vec3 last = Vec3::Zero();
  };
  auto run = [&](bool fade) {
    Run r;
    ProxySupervisorState state;
    Vec3 previous = Vec3::Zero();
    for (int i = 0; i < 600; ++i) {
      if (i == 300 && fade) OnProxyGuidanceChanged(state);
      const GuidanceField& field = i < 300 ? along_x : along_y;
      const Vec3 f = Cycle(params, field, state, Master(kMasterA, i + 1, i * kMs, Path(i)), direct)
                         .force_on_master;
      const double change = (f - previous).norm();
      if (i == 300)
        r.at_change = change;
      else if (i > 0)
        r.steady = std::max(r.steady, change);
      previous = f;
    }
    r.last = previous;
    return r;
  };
  const Run jump = run(false), faded = run(true);
  EXPECT_GT(jump.at_change, 0.02);                // N: the step the ramp must remove,
  EXPECT_GT(jump.at_change, 10.0 * jump.steady);  // far above the ordinary change.
  EXPECT_LT(faded.at_change, 1e-12);              // The first step keeps the last force,
  EXPECT_LE(faded.steady, jump.at_change * 0.001 / 0.1 + jump.steady + 1e-12);  // then fades,
  EXPECT_LT((faded.last - jump.last).norm(), 1e-12);  // and is gone after the ramp.
}

TEST(ProxySupervisor, ParamsValidationNamesEveryBadKey) {
  ProxySupervisorParams params;
  EXPECT_TRUE(params.Validate().empty());
  params.master_timeout = 0.0;
  params.slave_timeout = std::numeric_limits<double>::quiet_NaN();
  params.nominal_dt = -1.0;
  params.engine.max_step = 0.0;
  const ProblemList problems = params.Validate();
  ASSERT_EQ(problems.problems().size(), 4u);
  std::string all;
  for (const std::string& p : problems.problems()) all += p + "\n";
  EXPECT_NE(all.find("master_timeout: expected a time in (0, 10] s, found 0"), std::string::npos)
      << all;
  EXPECT_NE(all.find("slave_timeout"), std::string::npos) << all;
  EXPECT_NE(all.find("nominal_dt"), std::string::npos) << all;
  EXPECT_NE(all.find("engine.max_step"), std::string::npos) << all;
}

TEST(ProxySupervisor, ACycleAllocatesNothing) {
  const ProxySupervisorParams params = Params();
  const GuidanceField field = LineField(Vec3::Zero(), Vec3(0.2, 0, 0));
  ProxySupervisorState state;
  const long before = g_allocations.load();
  for (int i = 0; i < 3000; ++i) {
    const std::int64_t t = i * kMs;
    for (int id = 1; id <= 4; ++id)
      AcceptSlaveSample(params, state, Slave(id, id, t, Vec3(0.01, 0, 0)));
    AcceptMasterSample(state, Master(kMasterB, i + 1, t, Path(i)));
    AcceptMasterSample(state, Master(kMasterA, i + 1, t, Path(i)));
    if (i % 700 < 100) continue;  // Losses and re-appearances too.
    StepProxySupervisor(params, field, kActive, state, t);
  }
  EXPECT_EQ(g_allocations.load() - before, 0);
  EXPECT_GE(state.master_resets, 1u);
}

// ---------------------------------------------------------------------------------------------
// Staleness by age with clocks that disagree (docs/safety.md "Staleness by age").
constexpr std::int64_t kUs = 1'000;
constexpr std::int64_t kThousandS = 1'000'000 * kMs;
constexpr std::uint32_t kSelf = 0x77u;  // This proxy's source_id.

TEST(ProxySupervisorClocks, MasterSamplesAreJudgedByAgeWithTheMastersEstimateOfThisProxy) {
  const ProxySupervisorParams params = Params();
  const GuidanceField field = LineField(Vec3(0, 0, 0), Vec3(0.1, 0, 0));
  for (const std::int64_t offset : {kThousandS, -kThousandS}) {  // Proxy's clock - master's.
    ProxySupervisorState state;
    state.own_source = kSelf;
    // A master sample stamped t (master's clock) that the proxy takes `late` after it was sent.
    auto sample = [&](std::uint64_t seq, std::int64_t t, std::int64_t late, std::uint32_t about) {
      ProxyMasterSample m = Master(kMasterA, seq, t, Path(static_cast<int>(seq)));
      m.arrival_ns = t + late + offset;
      m.clock.valid = true;
      m.clock.offset_ns = offset;
      m.clock.delay_ns = 100 * kUs;
      m.clock.uncertainty_ns = 150 * kUs;
      m.clock_source = about;
      return m;
    };
    std::int64_t t = 1000 * kMs;
    for (std::uint64_t k = 1; k <= 20; ++k, t += kMs) {
      ASSERT_TRUE(AcceptMasterSample(params, state, sample(k, t, 200 * kUs, kSelf)));
      StepProxySupervisor(params, field, kActive, state, t + 200 * kUs + offset);
    }
    EXPECT_EQ(state.tracking, ProxyTracking::kTracking);
    EXPECT_EQ(state.master_stale, 0u);
    EXPECT_EQ(state.master_clock.offset_ns, -offset);  // The master's clock minus the proxy's.
    // Taken 50.1 ms after it was sent: at least 49.95 ms, maybe young. 50.2 ms: at least 50.05 ms,
    // surely stale.
    EXPECT_TRUE(AcceptMasterSample(params, state, sample(21, t, 50'100 * kUs, kSelf)));
    EXPECT_FALSE(AcceptMasterSample(params, state, sample(22, t + kMs, 50'200 * kUs, kSelf)));
    EXPECT_EQ(state.master_stale, 1u);
    // 50.2 ms in the future of what the estimate allows: stale too.
    EXPECT_FALSE(AcceptMasterSample(params, state, sample(23, t + 2 * kMs, -50'200 * kUs, kSelf)));
    EXPECT_EQ(state.master_stale, 2u);
    // An estimate about another proxy says nothing about this one's clock: not judged.
    EXPECT_TRUE(AcceptMasterSample(params, state, sample(24, t + 3 * kMs, 80 * kMs, kSelf + 1)));
    EXPECT_EQ(state.master_stale, 2u);
  }
}

TEST(ProxySupervisorClocks, SlaveSamplesAreJudgedByAgeAndEachSlavesClockIsEstimated) {
  ProxySupervisorParams params = Params();
  ProxySupervisorState state;
  state.own_source = kSelf;
  const std::int64_t offset = -kThousandS;  // Slave's clock minus the proxy's.
  // The slave received the proxy state stamped tp (proxy's clock) 100 us later, sends its state
  // `hold` later (its clock), which arrives `back` later.
  auto sample = [&](std::uint32_t source, std::int64_t tp, std::int64_t hold, std::int64_t back) {
    ProxySlaveSample x = Slave(1, source, tp + 100 * kUs + hold + back, Vec3(0.1, 0, 0));
    x.proxy_stamp_ns = tp;
    x.proxy_receive_ns = tp + 100 * kUs + offset;
    x.stamp_ns = x.proxy_receive_ns + hold;
    x.proxy_source_id = kSelf;
    return x;
  };
  std::int64_t t = 1000 * kMs;
  for (int k = 0; k < 50; ++k, t += kMs)
    ASSERT_TRUE(AcceptSlaveSample(params, state, sample(5, t, 300 * kUs, 100 * kUs)));
  const SlaveClockReport r = ReportSlaveClock(params, state, 0, t);
  EXPECT_EQ(r.slave_id, 1u);
  EXPECT_EQ(r.source_id, 5u);
  ASSERT_TRUE(r.clock.valid);
  EXPECT_EQ(r.clock.offset_ns, offset);
  EXPECT_EQ(r.clock.delay_ns, 100 * kUs);
  // Sent 60 ms before it arrived (and answering a proxy state 60.4 ms old): stale.
  EXPECT_FALSE(AcceptSlaveSample(params, state, sample(5, t, 300 * kUs, 60 * kMs)));
  EXPECT_EQ(state.slaves_stale, 1u);
  // Answering a proxy state 70 ms old, but sent 0.1 ms ago: the estimate knows it is young.
  EXPECT_TRUE(AcceptSlaveSample(params, state, sample(5, t - 70 * kMs, 70 * kMs, 100 * kUs)));
  EXPECT_EQ(state.slaves_stale, 1u);
  // Before any estimate (a restarted slave, another process) the age is not judged: an old echo
  // only says the sample may be old.
  ProxySupervisorState fresh;
  fresh.own_source = kSelf;
  ProxySlaveSample old = sample(6, t, 300 * kUs, 100 * kUs);
  old.proxy_receive_ns = 0;  // No t2: no estimate.
  old.proxy_stamp_ns = old.arrival_ns - 500 * kMs;
  EXPECT_TRUE(AcceptSlaveSample(params, fresh, old));
  EXPECT_EQ(fresh.slaves_stale, 0u);
  // An echo of another proxy's state: no bound from it, not judged.
  ProxySlaveSample other = sample(7, t, 300 * kUs, 100 * kUs);
  other.proxy_source_id = kSelf + 1;
  other.proxy_stamp_ns = other.arrival_ns - 500 * kMs;
  other.slave_id = 2;
  EXPECT_TRUE(AcceptSlaveSample(params, fresh, other));
  EXPECT_FALSE(ReportSlaveClock(params, fresh, 1, other.arrival_ns).clock.valid);
}

}  // namespace
}  // namespace teleop::core

// ---------------------------------------------------------------------------------------------
// Passivity of the proxy-slave channels at the proxy (docs/passivity.md): an impedance port per
// slave on its force at the proxy's velocity, its energy packet in turn, and the epochs of a
// fixture switch and a clutch release.
namespace teleop::core::slave_passivity {

const FixtureSelection kFree{FixtureKind::kFreehand, false};

ProxySupervisorParams PassiveParams() {
  ProxySupervisorParams p = Params();
  p.passivity.controller.enabled = true;
  return p;
}

ProxySlaveSample SlaveWithEnergy(std::uint32_t source, std::int64_t t, const Vec3& f,
                                 std::uint32_t epoch, std::uint32_t ack, double in) {
  ProxySlaveSample s = Slave(1, source, t, f);
  s.energy.epoch = epoch;
  s.energy.ack_epoch = ack;
  s.energy.energy_in = in;
  return s;
}

/// The master moving along +x at 0.01 m/s (sample i at i ms).
ProxyMasterSample Moving(int i) {
  return Master(kMasterA, static_cast<std::uint64_t>(i), i * kMs, Vec3(0.02 + 1e-5 * i, 0, 0),
                Vec3(0.01, 0, 0));
}

TEST(ProxySlavePassivity, AFreshSlaveIsProposedAnEpochAndTheReportAddressesIt) {
  const ProxySupervisorParams params = PassiveParams();
  ProxySupervisorState state;
  EXPECT_EQ(ReportSlaveEnergy(state, 0).slave_id, 0u);  // No slave: nothing to report.
  ASSERT_TRUE(AcceptSlaveSample(params, state, Slave(1, 55, kMs, Vec3::Zero())));  // Epoch 0.
  const SlaveEnergyReport r = ReportSlaveEnergy(state, 0);
  EXPECT_EQ(r.slave_id, 1u);
  EXPECT_EQ(r.source_id, 55u);
  EXPECT_EQ(r.packet.epoch, 1u);
  EXPECT_EQ(r.packet.ack_epoch, 0u);  // The fresh slave adopts it (it acknowledges epoch 0).
  EXPECT_EQ(r.budget, 0.0);
  // Two slaves: reported in turn, each with its own channel.
  ASSERT_TRUE(AcceptSlaveSample(params, state, Slave(2, 56, kMs, Vec3::Zero())));
  EXPECT_EQ(ReportSlaveEnergy(state, 1).slave_id, 2u);
  EXPECT_EQ(ReportSlaveEnergy(state, 2).slave_id, 1u);
}

TEST(ProxySlavePassivity, WithoutBudgetASlaveForceDrivingTheProxyIsCutAndNothingIsOutput) {
  const ProxySupervisorParams params = PassiveParams();
  const GuidanceField field = LineField(Vec3::Zero(), Vec3(0.2, 0, 0));
  ProxySupervisorState state;
  const Vec3 push(0.5, 0, 0);  // Along the motion: the slave would drive the proxy.
  int active = 0, moving = 0;
  for (int i = 1; i <= 300; ++i) {
    AcceptSlaveSample(params, state, Slave(1, 55, i * kMs, push));
    const Vec3 v = state.engine.proxy_velocity;  // The port's velocity for this step.
    Cycle(params, field, state, Moving(i), kFree);
    const ProxySlaveSlot& slot = state.slaves[0];
    ASSERT_GE(Budget(slot.energy), -1e-12) << "step " << i;
    // Nothing output beyond what the port itself took in (its reserve): the slave sent none.
    ASSERT_LE(slot.energy.own.out, slot.energy.withheld + 1e-15) << "step " << i;
    if (v.x() > 1e-6) {
      ++moving;
      if (slot.port.active) ++active;
    }
  }
  EXPECT_GT(moving, 100);
  EXPECT_GT(active, moving / 2);
  EXPECT_GT(state.slaves[0].dissipated, 0.0);
  EXPECT_EQ(state.slave_force, push);  // As received; the engine got the port's force.
  // The same without the controller: the channel outputs what it never received.
  ProxySupervisorParams off = params;
  off.passivity.controller.enabled = false;
  ProxySupervisorState open;
  for (int i = 1; i <= 300; ++i) {
    AcceptSlaveSample(off, open, Slave(1, 55, i * kMs, push));
    Cycle(off, field, open, Moving(i), kFree);
  }
  EXPECT_GT(open.slaves[0].energy.own.out, open.slaves[0].energy.withheld + 1e-4);
}

TEST(ProxySlavePassivity, TheSlavesBudgetLetsItsForceThroughUnchanged) {
  const ProxySupervisorParams params = PassiveParams();
  const GuidanceField field = LineField(Vec3::Zero(), Vec3(0.2, 0, 0));
  ProxySupervisorState state;
  const Vec3 push(0.5, 0, 0);
  AcceptSlaveSample(params, state, Slave(1, 55, 0, push));  // Epoch 0: the proxy proposes 1.
  for (int i = 1; i <= 300; ++i) {
    // The slave adopted epoch 1 and had 1 J put in at its port.
    AcceptSlaveSample(params, state, SlaveWithEnergy(55, i * kMs, push, 1, 1, 1.0));
    Cycle(params, field, state, Moving(i), kFree);
    ASSERT_FALSE(state.slaves[0].port.active) << "step " << i;
    ASSERT_EQ(state.slave_force_rendered, push);
  }
  EXPECT_GT(state.slaves[0].energy.own.out, 0.0);
  EXPECT_LE(state.slaves[0].energy.own.out, 1.0);
  EXPECT_EQ(ReportSlaveEnergy(state, 0).active_share, 0.0);
}

TEST(ProxySlavePassivity, AFixtureSwitchStartsAnEpochOnEveryChannelUntilAcknowledged) {
  const ProxySupervisorParams params = PassiveParams();
  const GuidanceField field = LineField(Vec3::Zero(), Vec3(0.2, 0, 0));
  ProxySupervisorState state;
  AcceptSlaveSample(params, state, Slave(1, 55, 0, Vec3::Zero()));
  auto master = [](int i, std::uint32_t epoch, std::uint32_t ack, double in) {
    ProxyMasterSample m = Moving(i);
    m.energy.epoch = epoch;
    m.energy.ack_epoch = ack;
    m.energy.energy_in = in;
    return m;
  };
  // Established: both channels in one epoch with 1 J from each peer.
  Cycle(params, field, state, master(1, 0, 0, 0.0), kActive);  // Re-initialisation: an epoch.
  const std::uint32_t e = state.energy.epoch;
  for (int i = 2; i <= 10; ++i) {
    AcceptSlaveSample(params, state, SlaveWithEnergy(55, i * kMs, Vec3::Zero(), 1, 1, 1.0));
    Cycle(params, field, state, master(i, e, e, 1.0), kActive);
  }
  ASSERT_EQ(state.energy.epoch, e);
  ASSERT_EQ(state.slaves[0].energy.epoch, 1u);
  EXPECT_NEAR(Budget(state.energy), 1.0, 0.01);
  EXPECT_NEAR(Budget(state.slaves[0].energy), 1.0, 1e-9);
  // The switch: new epochs, zero budgets (no spurious budget after a reset).
  const FixtureSelection passive{FixtureKind::kPassive, true};
  Cycle(params, field, state, master(11, e, e, 1.0), passive);
  EXPECT_EQ(state.fixture_epochs, 1u);
  EXPECT_EQ(state.energy.epoch, e + 1);
  EXPECT_EQ(state.slaves[0].energy.epoch, 2u);
  EXPECT_TRUE(state.energy.awaiting_ack);
  EXPECT_EQ(state.energy.peer_in, 0.0);  // Only this step's own reserve: nothing of the peer.
  EXPECT_LE(Budget(state.energy), state.energy.withheld);
  EXPECT_EQ(Budget(state.slaves[0].energy), 0.0);
  // Old-epoch packets in flight are not credited; the acknowledging peers' packets are.
  AcceptSlaveSample(params, state, SlaveWithEnergy(55, 12 * kMs, Vec3::Zero(), 1, 1, 2.0));
  Cycle(params, field, state, master(12, e, e, 2.0), passive);
  EXPECT_EQ(Budget(state.slaves[0].energy), 0.0);
  EXPECT_EQ(state.energy.peer_in, 0.0);
  AcceptSlaveSample(params, state, SlaveWithEnergy(55, 13 * kMs, Vec3::Zero(), 2, 2, 0.25));
  Cycle(params, field, state, master(13, e + 1, e + 1, 0.25), passive);
  EXPECT_FALSE(state.energy.awaiting_ack);
  EXPECT_NEAR(Budget(state.slaves[0].energy), 0.25, 1e-12);
  EXPECT_GT(Budget(state.energy), 0.2);
  EXPECT_EQ(state.fixture_epochs, 1u);  // The same selection again: no new epoch.
}

TEST(ProxySlavePassivity, TheClutchsReleaseStartsAMasterChannelEpoch) {
  const ProxySupervisorParams params = PassiveParams();
  const GuidanceField field = LineField(Vec3::Zero(), Vec3(0.2, 0, 0));
  ProxySupervisorState state;
  auto master = [](int i, std::uint32_t buttons) {
    ProxyMasterSample m = Moving(i);
    m.buttons = buttons;
    return m;
  };
  Cycle(params, field, state, master(1, 0), kFree);
  const std::uint32_t epoch = state.energy.epoch;
  for (int i = 2; i <= 5; ++i) Cycle(params, field, state, master(i, 1u), kFree);  // Pressed.
  EXPECT_EQ(state.energy.epoch, epoch);
  EXPECT_EQ(state.clutch_epochs, 0u);
  Cycle(params, field, state, master(6, 0), kFree);  // Released.
  EXPECT_EQ(state.clutch_epochs, 1u);
  EXPECT_EQ(state.energy.epoch, epoch + 1);
  EXPECT_TRUE(state.energy.awaiting_ack);
  Cycle(params, field, state, master(7, 0), kFree);
  EXPECT_EQ(state.clutch_epochs, 1u);
}

TEST(ProxySlavePassivity, ARestartedSlaveStartsFromANewEpochAndAForeignProxysPacketIsNotTaken) {
  ProxySupervisorParams params = PassiveParams();
  ProxySupervisorState state;
  state.own_source = 0x77u;
  ProxySlaveSample first = SlaveWithEnergy(55, 0, Vec3::Zero(), 0, 0, 0.0);
  first.proxy_source_id = 0x77u;
  AcceptSlaveSample(params, state, first);
  ProxySlaveSample credited = SlaveWithEnergy(55, kMs, Vec3::Zero(), 1, 1, 1.0);
  credited.proxy_source_id = 0x77u;
  AcceptSlaveSample(params, state, credited);
  ASSERT_EQ(Budget(state.slaves[0].energy), 1.0);
  // The same slave's packet about its channel with another proxy: not ours, not credited.
  ProxySlaveSample other = SlaveWithEnergy(55, 2 * kMs, Vec3::Zero(), 1, 1, 5.0);
  other.proxy_source_id = 0x99u;
  ASSERT_TRUE(AcceptSlaveSample(params, state, other));
  EXPECT_EQ(Budget(state.slaves[0].energy), 1.0);
  // A new process with id 1 after the old one's timeout: nothing of the old budget remains.
  ProxySlaveSample restarted = SlaveWithEnergy(66, 100 * kMs, Vec3::Zero(), 0, 0, 0.0);
  restarted.proxy_source_id = 0x77u;
  ASSERT_TRUE(AcceptSlaveSample(params, state, restarted));
  EXPECT_EQ(Budget(state.slaves[0].energy), 0.0);
  EXPECT_GT(state.slaves[0].energy.epoch, 1u);
  const SlaveEnergyReport r = ReportSlaveEnergy(state, 0);
  EXPECT_EQ(r.source_id, 66u);
  EXPECT_EQ(r.packet.ack_epoch, 0u);  // Acknowledges the fresh process: it adopts this epoch.
  // Bad energies are rejected and counted (core::ReceivePacket).
  ProxySlaveSample bad = SlaveWithEnergy(66, 101 * kMs, Vec3::Zero(), r.packet.epoch, 0,
                                         std::numeric_limits<double>::quiet_NaN());
  bad.proxy_source_id = 0x77u;
  AcceptSlaveSample(params, state, bad);
  EXPECT_EQ(state.slaves[0].energy.rejected_invalid, 1u);
}

}  // namespace teleop::core::slave_passivity
