// MasterSafety (core/master_safety.hpp): every command rule of docs/safety.md "Master command
// rules" and the master-side attacks of issue 11, deterministic, no DDS.
#include <teleop/core/master_safety.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

namespace teleop::core {
namespace {

constexpr std::int64_t kMs = 1'000'000;
constexpr std::uint32_t kProxy = 0x1234u;
constexpr std::uint32_t kFlooder = 0xBADu;

// A master cycling at 1 kHz from t = 1 s, fed by hand-made streams.
struct Master {
  MasterSafetyParams params;
  MasterSafetyState state;
  std::int64_t now = 1000 * kMs;
  MasterSafetyOutput out;
  std::vector<MasterCommand> inbox;

  MasterCommand Make(std::uint32_t source, std::uint64_t seq, const Vec3& f) const {
    MasterCommand c;
    c.force = f;
    c.seq = seq;
    c.stamp_ns = now;
    c.source_id = source;
    c.arrival_ns = now;
    return c;
  }
  void Send(const MasterCommand& c) { inbox.push_back(c); }
  // One cycle at `now` with the inbox, then time advances by 1 ms.
  const MasterSafetyOutput& Cycle() {
    out = StepMasterSafety(params, state, inbox.data(), inbox.size(), now);
    EXPECT_TRUE(std::isfinite(out.force.x()) && std::isfinite(out.force.y()) &&
                std::isfinite(out.force.z()));
    EXPECT_LE(out.force.norm(), params.force_limit + 1e-12);
    inbox.clear();
    now += kMs;
    return out;
  }
};

// A well-behaved proxy: one command per cycle, rising seq, fresh stamp.
struct Stream {
  std::uint32_t source;
  std::uint64_t seq = 0;
  void Send(Master& m, const Vec3& f) { m.Send(m.Make(source, ++seq, f)); }
};

// Runs the proxy stream until it is adopted; returns the cycles it took.
int Adopt(Master& m, Stream& s, const Vec3& f) {
  for (int k = 0; k < 1000; ++k) {
    s.Send(m, f);
    m.Cycle();
    if (m.out.source_id == s.source) return k;
  }
  ADD_FAILURE() << "never adopted";
  return -1;
}

TEST(MasterSafetyParams, DefaultsAreValid) { EXPECT_TRUE(MasterSafetyParams{}.Validate().empty()); }

TEST(MasterSafetyParams, EveryBadValueIsNamed) {
  auto problems = [](auto edit) {
    MasterSafetyParams p;
    edit(p);
    const auto list = p.Validate().problems();
    return list.empty() ? std::string() : list.front();
  };
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(problems([](auto& p) { p.watchdog_ms = 0.0; }).find("watchdog_ms"), std::string::npos);
  EXPECT_NE(problems([](auto& p) { p.watchdog_ms = 1e13; }).find("watchdog_ms"), std::string::npos);
  EXPECT_NE(problems([&](auto& p) { p.fade_ms = nan; }).find("fade_ms"), std::string::npos);
  EXPECT_NE(problems([](auto& p) { p.stale_ms = 1e12; }).find("stale_ms"), std::string::npos);
  EXPECT_NE(problems([](auto& p) { p.adoption_ms = -1.0; }).find("adoption_ms"), std::string::npos);
  EXPECT_NE(problems([](auto& p) { p.resume_ramp_ms = 1e5; }).find("resume_ramp_ms"),
            std::string::npos);
  EXPECT_NE(problems([](auto& p) { p.stall_ms = 0.0; }).find("stall_ms"), std::string::npos);
  EXPECT_NE(problems([](auto& p) { p.force_limit = 0.0; }).find("force_limit"), std::string::npos);
  EXPECT_NE(problems([](auto& p) { p.seq_window = 0; }).find("seq_window"), std::string::npos);
  EXPECT_NE(problems([](auto& p) { p.fade_ms = 0.0; }).find("fade_ms"), 0u);  // 0 is allowed.
}

TEST(MasterSafety, WaitsWithZeroForceUntilASourceIsAdopted) {
  Master m;
  for (int k = 0; k < 10; ++k) {
    m.Cycle();
    EXPECT_EQ(m.out.status, MasterSafetyStatus::kWaitingForCommand);
    EXPECT_EQ(m.out.force, Vec3::Zero());
  }
}

TEST(MasterSafety, AdoptionNeedsAConsistentStreamForAdoptionMsAndIsAnnounced) {
  Master m;
  Stream proxy{kProxy};
  const Vec3 f(0.5, 0.0, 0.0);
  for (int k = 0; k < 100; ++k) {  // 0 .. 99 ms into the trial: not yet.
    proxy.Send(m, f);
    m.Cycle();
    EXPECT_TRUE(m.out.adopting) << k;
    EXPECT_EQ(m.out.candidate_id, kProxy);
    EXPECT_EQ(m.out.source_id, 0u);
    EXPECT_EQ(m.out.force, Vec3::Zero());
    EXPECT_EQ(m.out.status, MasterSafetyStatus::kWaitingForCommand);
  }
  proxy.Send(m, f);
  m.Cycle();  // 100 ms: adopted.
  EXPECT_FALSE(m.out.adopting);
  EXPECT_EQ(m.out.source_id, kProxy);
  EXPECT_EQ(m.out.status, MasterSafetyStatus::kCommanded);
  EXPECT_EQ(m.state.counters.adoptions, 1u);
  EXPECT_EQ(m.out.last_command_seq, proxy.seq);
}

TEST(MasterSafety, ForceComesInThroughTheRampAfterAdoption) {
  Master m;
  Stream proxy{kProxy};
  const Vec3 f(1.5, 0.0, 0.0);
  Adopt(m, proxy, f);
  EXPECT_TRUE(m.out.ramping);
  EXPECT_EQ(m.out.force, Vec3::Zero());  // First cycle: from the rendered force, zero.
  for (int k = 1; k < 30; ++k) {
    proxy.Send(m, f);
    m.Cycle();
    EXPECT_NEAR(m.out.force.x(), 1.5 * k / 30.0, 1e-12) << k;  // Linear over resume_ramp_ms.
  }
  proxy.Send(m, f);
  m.Cycle();
  EXPECT_FALSE(m.out.ramping);
  EXPECT_EQ(m.out.force, f);
}

TEST(MasterSafety, ZeroAdoptionTimeAdoptsAtOnce) {
  Master m;
  m.params.adoption_ms = 0.0;
  m.params.resume_ramp_ms = 0.0;
  Stream proxy{kProxy};
  proxy.Send(m, Vec3(0.2, 0, 0));
  m.Cycle();
  EXPECT_EQ(m.out.source_id, kProxy);
  EXPECT_EQ(m.out.force, Vec3(0.2, 0, 0));
}

TEST(MasterSafety, NonFiniteStaleAndOutOfOrderAreCountedSeparately) {
  Master m;
  Stream proxy{kProxy};
  Adopt(m, proxy, Vec3(0.1, 0, 0));
  const auto before = m.state.counters;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  m.Send(m.Make(kProxy, proxy.seq + 1, Vec3(nan, 0, 0)));
  m.Send(m.Make(kProxy, proxy.seq + 2, Vec3(0, inf, 0)));
  MasterCommand old = m.Make(kProxy, proxy.seq + 3, Vec3(1, 0, 0));
  old.stamp_ns = m.now - 51 * kMs;  // Older than stale_ms.
  m.Send(old);
  MasterCommand future = m.Make(kProxy, proxy.seq + 4, Vec3(1, 0, 0));
  future.stamp_ns = m.now + 51 * kMs;  // From the future: as suspicious.
  m.Send(future);
  MasterCommand extreme = m.Make(kProxy, proxy.seq + 5, Vec3(1, 0, 0));
  extreme.stamp_ns = std::numeric_limits<std::int64_t>::min();  // No overflow in the age.
  m.Send(extreme);
  m.Send(m.Make(kProxy, proxy.seq, Vec3(1, 0, 0)));      // Repeated seq.
  m.Send(m.Make(kProxy, proxy.seq - 1, Vec3(1, 0, 0)));  // Older seq.
  m.Cycle();
  const auto& c = m.state.counters;
  EXPECT_EQ(c.non_finite - before.non_finite, 2u);
  EXPECT_EQ(c.stale - before.stale, 3u);
  EXPECT_EQ(c.out_of_order - before.out_of_order, 2u);
  EXPECT_EQ(c.accepted, before.accepted);
  EXPECT_EQ(m.out.accepted_index, -1);
  // The rejected commands did not refresh the watchdog: still the adopted 0.1 N (ramping).
  EXPECT_EQ(m.state.commanded, Vec3(0.1, 0, 0));
}

TEST(MasterSafety, SaturatesToTheForceLimitAndSurvivesHugeValues) {
  Master m;
  m.params.resume_ramp_ms = 0.0;
  Stream proxy{kProxy};
  Adopt(m, proxy, Vec3(10.0, 0, 0));
  EXPECT_TRUE(m.out.saturated);
  EXPECT_NEAR(m.out.force.norm(), 3.3, 1e-12);
  EXPECT_GT(m.out.force.x(), 0.0);
  proxy.Send(m, Vec3(1e300, -1e300, 1e308));
  m.Cycle();
  EXPECT_NEAR(m.out.force.norm(), 3.3, 1e-9);
  proxy.Send(m, Vec3(3.0, 0, 0));
  m.Cycle();
  EXPECT_FALSE(m.out.saturated);
  EXPECT_EQ(m.out.force, Vec3(3.0, 0, 0));
  EXPECT_EQ(m.state.counters.saturations, 2u);  // The trial cycles rendered nothing: not counted.
}

TEST(MasterSafety, WatchdogFadesLinearlyToZero) {
  Master m;
  m.params.resume_ramp_ms = 0.0;
  Stream proxy{kProxy};
  const Vec3 f(2.0, 0, 0);
  Adopt(m, proxy, f);
  const std::int64_t last = m.now - kMs;  // Time of the last accepted command.
  while (m.now - last <= 20 * kMs) {
    m.Cycle();
    EXPECT_EQ(m.out.status, MasterSafetyStatus::kCommanded);
    EXPECT_EQ(m.out.force, f);  // Held within the watchdog time.
  }
  EXPECT_EQ(m.state.counters.watchdog_trips, 0u);
  // 21 ms after: tripped, 1 ms into the 10 ms fade.
  m.Cycle();
  EXPECT_EQ(m.out.status, MasterSafetyStatus::kWatchdogFading);
  EXPECT_EQ(m.state.counters.watchdog_trips, 1u);
  EXPECT_NEAR(m.out.force.x(), 2.0 * 0.9, 1e-12);
  for (int k = 2; k < 10; ++k) {
    m.Cycle();
    EXPECT_NEAR(m.out.force.x(), 2.0 * (1.0 - k / 10.0), 1e-12);
  }
  m.Cycle();
  EXPECT_EQ(m.out.status, MasterSafetyStatus::kWatchdogZero);
  EXPECT_EQ(m.out.force, Vec3::Zero());
  EXPECT_EQ(m.state.counters.watchdog_trips, 1u);
}

TEST(MasterSafety, ResumptionAfterTheWatchdogRampsFromZero) {
  Master m;
  Stream proxy{kProxy};
  const Vec3 f(2.0, 0, 0);
  Adopt(m, proxy, f);
  for (int k = 0; k < 100; ++k) m.Cycle();  // Silent: faded to zero.
  ASSERT_EQ(m.out.status, MasterSafetyStatus::kWatchdogZero);
  proxy.Send(m, f);  // The same source comes back in order: no new trial, but the ramp.
  m.Cycle();
  EXPECT_EQ(m.out.status, MasterSafetyStatus::kCommanded);
  EXPECT_TRUE(m.out.ramping);
  EXPECT_EQ(m.out.force, Vec3::Zero());
  proxy.Send(m, f);
  m.Cycle();
  EXPECT_NEAR(m.out.force.x(), 2.0 / 30.0, 1e-12);
}

TEST(MasterSafety, AShortStallAlsoComesBackThroughTheRamp) {
  Master m;
  m.params.resume_ramp_ms = 0.0;
  Stream proxy{kProxy};
  Adopt(m, proxy, Vec3(0.5, 0, 0));
  m.params.resume_ramp_ms = 30.0;
  for (int k = 0; k < 10; ++k) m.Cycle();  // 10 ms gap: under the watchdog, over stall_ms.
  ASSERT_EQ(m.out.status, MasterSafetyStatus::kCommanded);
  proxy.Send(m, Vec3(2.0, 0, 0));  // The proxy's command moved on meanwhile.
  m.Cycle();
  EXPECT_TRUE(m.out.ramping);
  EXPECT_NEAR(m.out.force.x(), 0.5, 1e-12);
  proxy.Send(m, Vec3(2.0, 0, 0));
  m.Cycle();
  EXPECT_NEAR(m.out.force.x(), 0.5 + 1.5 / 30.0, 1e-12);
}

// Issue 11: SIGSTOP the proxy for 0.3 s, then SIGCONT: the backlog arrives in one cycle.
TEST(MasterSafetyAttack, StallThenBurstOfQueuedCommandsHasNoStep) {
  Master m;
  Stream proxy{kProxy};
  auto hand = [](std::int64_t t) {  // A guidance force that moves on, about 2 N.
    return Vec3(2.0 + 0.5 * std::sin(static_cast<double>(t) * 1e-9 * 6.0), 0.3, -0.2);
  };
  Adopt(m, proxy, hand(m.now));
  for (int k = 0; k < 200; ++k) {
    proxy.Send(m, hand(m.now));
    m.Cycle();
  }
  for (int k = 0; k < 300; ++k) m.Cycle();  // Stalled.
  ASSERT_EQ(m.out.status, MasterSafetyStatus::kWatchdogZero);
  // The resumed proxy's backlog: 17 commands, the older ones stamped during the stall.
  for (int j = 16; j >= 0; --j) {
    MasterCommand c = m.Make(kProxy, ++proxy.seq, hand(m.now - j * 20 * kMs));
    c.stamp_ns = m.now - j * 20 * kMs;
    m.Send(c);
  }
  const auto before = m.state.counters;
  Vec3 previous = m.state.output;
  double largest_step = 0.0;
  for (int k = 0; k < 50; ++k) {  // 50 ms after the resume.
    if (k > 0) proxy.Send(m, hand(m.now));
    m.Cycle();
    largest_step = std::max(largest_step, (m.out.force - previous).norm());
    previous = m.out.force;
  }
  EXPECT_LT(largest_step, 0.3);
  EXPECT_LT(largest_step, 2.2 / 30.0 + 0.01);             // The ramp's slope: |f| / resume_ramp_ms.
  EXPECT_EQ(m.state.counters.stale - before.stale, 14u);  // >= 60 ms old: stale.
  EXPECT_EQ(m.state.counters.superseded - before.superseded, 2u);  // Only the newest counted.
  EXPECT_EQ(m.out.status, MasterSafetyStatus::kCommanded);
  EXPECT_NEAR((m.out.force - hand(m.now - kMs)).norm(), 0.0, 1e-12);  // Ramp done.
}

// Issue 11: three writers flood with a foreign source id while the proxy is alive.
TEST(MasterSafetyAttack, FloodFromAForeignSourceNeverTakesOver) {
  Master m;
  Stream proxy{kProxy};
  Stream flood[3] = {{kFlooder}, {kFlooder + 1}, {kFlooder + 2}};
  const Vec3 f(0.4, 0, 0);
  Adopt(m, proxy, f);
  for (int k = 0; k < 1000; ++k) {
    for (int j = 0; j < 26; ++j) flood[j % 3].Send(m, Vec3(2.0, 0, 0));
    if (k % 2 == 0) proxy.Send(m, f);  // The proxy even loses half its commands.
    m.Cycle();
    ASSERT_EQ(m.out.source_id, kProxy);
    ASSERT_LE(m.out.force.x(), 0.4 + 1e-12);
  }
  EXPECT_EQ(m.state.counters.foreign, 26'000u);
  EXPECT_EQ(m.state.counters.adoptions, 1u);
  EXPECT_EQ(m.state.counters.watchdog_trips, 0u);
  // The callback's pre-filter drops them before they take ring space.
  const MasterCommand foreign = m.Make(kFlooder, 1, Vec3(2, 0, 0));
  EXPECT_EQ(PrefilterMasterCommand(m.params, m.out.admission, foreign, m.now),
            MasterCommandVerdict::kForeign);
  EXPECT_EQ(PrefilterMasterCommand(m.params, m.out.admission, m.Make(kProxy, 1, f), m.now),
            MasterCommandVerdict::kAccepted);
}

// Issue 11: a silent proxy is not replaced by whoever is loudest.
TEST(MasterSafetyAttack, ALoudStreamIsAdoptedNoFasterThanAQuietOne) {
  Master m;
  Stream proxy{kProxy};
  Stream flood{kFlooder};
  Adopt(m, proxy, Vec3(0.4, 0, 0));
  for (int k = 0; k < 40; ++k) m.Cycle();  // The proxy died: faded to zero.
  ASSERT_EQ(m.out.status, MasterSafetyStatus::kWatchdogZero);
  int cycles = 0;
  for (; cycles < 1000 && m.out.source_id != kFlooder; ++cycles) {
    for (int j = 0; j < 26; ++j) flood.Send(m, Vec3(2.0, 0, 0));
    m.Cycle();
    if (m.out.source_id != kFlooder) {
      EXPECT_TRUE(m.out.adopting);
      EXPECT_EQ(m.out.candidate_id, kFlooder);
      EXPECT_EQ(m.out.force, Vec3::Zero());
    }
  }
  EXPECT_EQ(cycles, 101);  // 100 ms of trial however many commands it sent.
  EXPECT_EQ(m.state.counters.adoptions, 2u);
  // And the adopted stream still comes in through the ramp.
  EXPECT_EQ(m.out.force, Vec3::Zero());
}

// Commands that say which master state they answer (master_node's commands do): a flooder that
// answers each state 26 times is never adopted; a proxy answering each once, in ~100 ms.
TEST(MasterSafetyAttack, AStreamAnsweringAMasterStateTwiceIsNeverAdopted) {
  Master m;
  Stream flood{kFlooder};
  std::uint64_t state_seq = 0;
  for (int k = 0; k < 1000; ++k) {
    ++state_seq;
    for (int j = 0; j < 26; ++j) {
      MasterCommand c = m.Make(kFlooder, ++flood.seq, Vec3(2.0, 0, 0));
      c.answers_seq = state_seq;
      m.Send(c);
    }
    m.Cycle();
    ASSERT_EQ(m.out.source_id, 0u) << k;
    ASSERT_EQ(m.out.force, Vec3::Zero());
  }
  EXPECT_EQ(m.state.counters.adoptions, 0u);
  EXPECT_GT(m.state.counters.adoption_aborts, 900u);
  // An older answer ends a trial too; a stream answering each state once is adopted.
  Stream proxy{kProxy};
  int cycles = 0;
  for (; cycles < 1000 && m.out.source_id != kProxy; ++cycles) {
    MasterCommand c = m.Make(kProxy, ++proxy.seq, Vec3(0.4, 0, 0));
    c.answers_seq = ++state_seq;
    m.Send(c);
    m.Cycle();
  }
  EXPECT_EQ(cycles, 101);
  Master n;
  for (std::uint64_t k = 1; k <= 50; ++k) {
    MasterCommand c = n.Make(kProxy, k, Vec3(0.4, 0, 0));
    c.answers_seq = k % 10 == 0 ? k - 5 : k;  // Every tenth answers an older state.
    n.Send(c);
    n.Cycle();
  }
  EXPECT_EQ(n.state.counters.adoptions, 0u);
  EXPECT_EQ(n.state.counters.adoption_aborts, 5u);
}

// Issue 11: one command with the proxy's own id and seq 2^64-1.
TEST(MasterSafetyAttack, SpoofedMaximalSeqDoesNotLockTheLiveStreamOut) {
  Master m;
  m.params.resume_ramp_ms = 0.0;
  Stream proxy{kProxy};
  Adopt(m, proxy, Vec3(0.3, 0, 0));
  m.Send(m.Make(kProxy, std::numeric_limits<std::uint64_t>::max(), Vec3(3.0, 0, 0)));
  m.Cycle();
  EXPECT_EQ(m.state.counters.seq_jumps, 1u);
  EXPECT_EQ(m.out.force, Vec3(0.3, 0, 0));
  for (int k = 0; k < 1000; ++k) {
    proxy.Send(m, Vec3(0.3 + 1e-4 * k, 0, 0));
    m.Cycle();
    ASSERT_EQ(m.out.accepted_index, 0) << k;
    ASSERT_EQ(m.out.status, MasterSafetyStatus::kCommanded);
  }
  EXPECT_EQ(m.state.counters.out_of_order, 0u);
  EXPECT_EQ(m.state.counters.watchdog_trips, 0u);
  EXPECT_EQ(m.out.last_command_seq, proxy.seq);
  // A jump within the window is a lost burst of packets, not an attack: accepted.
  proxy.seq += 500;
  proxy.Send(m, Vec3(0.2, 0, 0));
  m.Cycle();
  EXPECT_EQ(m.out.accepted_index, 0);
}

TEST(MasterSafety, AStreamThatReallyJumpedIsReAdoptedAfterTheWatchdog) {
  Master m;
  Stream proxy{kProxy};
  Adopt(m, proxy, Vec3(0.3, 0, 0));
  proxy.seq += 1'000'000;  // The sender's seq moved far ahead for good.
  int cycles = 0;
  for (; cycles < 1000 && !(m.out.source_id == kProxy && m.out.last_command_seq == proxy.seq);
       ++cycles) {
    proxy.Send(m, Vec3(0.3, 0, 0));
    m.Cycle();
  }
  // Rejected while the old floor is alive (watchdog 20 ms), then a trial of 100 ms.
  EXPECT_GT(cycles, 100);
  EXPECT_LT(cycles, 140);
  EXPECT_GE(m.state.counters.seq_jumps, 20u);
  EXPECT_EQ(m.state.counters.adoptions, 2u);
}

// Issue 11: a second source tries to take over.
TEST(MasterSafetyAttack, SecondSourceIsForeignWhileTheFirstLivesAndOnTrialAfter) {
  Master m;
  Stream proxy{kProxy};
  Stream second{0x5678u};
  Stream third{0x9999u};
  Adopt(m, proxy, Vec3(0.4, 0, 0));
  for (int k = 0; k < 500; ++k) {
    proxy.Send(m, Vec3(0.4, 0, 0));
    second.Send(m, Vec3(-1.0, 0, 0));
    m.Cycle();
    ASSERT_EQ(m.out.source_id, kProxy);
    ASSERT_FALSE(m.out.adopting);
  }
  EXPECT_EQ(m.state.counters.foreign, 500u);
  // The first proxy dies; the second starts its trial once the watchdog trips; a third is
  // foreign to the trial.
  int adopted_after = -1;
  for (int k = 0; k < 300 && adopted_after < 0; ++k) {
    second.Send(m, Vec3(-1.0, 0, 0));
    third.Send(m, Vec3(1.0, 0, 0));
    m.Cycle();
    EXPECT_NE(m.out.source_id, third.source);
    EXPECT_LE(m.out.force.x(), 0.4 + 1e-12);
    if (m.out.source_id == second.source) adopted_after = k;
  }
  EXPECT_GE(adopted_after, 120);  // 20 ms watchdog + 100 ms trial.
  EXPECT_LE(adopted_after, 122);
  EXPECT_EQ(m.state.counters.adoptions, 2u);
  // During the trial the pre-filter admits the candidate and the old source only.
  EXPECT_EQ(m.out.force, Vec3::Zero());
}

TEST(MasterSafety, TheOldSourceComingBackEndsATrial) {
  Master m;
  Stream proxy{kProxy};
  Stream other{0x5678u};
  Adopt(m, proxy, Vec3(0.4, 0, 0));
  for (int k = 0; k < 30; ++k) m.Cycle();
  for (int k = 0; k < 50; ++k) {
    other.Send(m, Vec3(-1.0, 0, 0));
    m.Cycle();
  }
  ASSERT_TRUE(m.out.adopting);
  EXPECT_EQ(
      PrefilterMasterCommand(m.params, m.out.admission, m.Make(kProxy, 1, Vec3::Zero()), m.now),
      MasterCommandVerdict::kAccepted);
  EXPECT_EQ(PrefilterMasterCommand(m.params, m.out.admission, m.Make(7u, 1, Vec3::Zero()), m.now),
            MasterCommandVerdict::kForeign);
  proxy.Send(m, Vec3(0.4, 0, 0));
  m.Cycle();
  EXPECT_FALSE(m.out.adopting);
  EXPECT_EQ(m.out.source_id, kProxy);
  EXPECT_TRUE(m.out.ramping);
  EXPECT_EQ(m.state.counters.adoption_aborts, 1u);
}

TEST(MasterSafety, AnInconsistentCandidateStartsItsTrialAgain) {
  Master m;
  Stream cand{kProxy};
  for (int k = 0; k < 60; ++k) {
    cand.Send(m, Vec3(0.1, 0, 0));
    m.Cycle();
  }
  m.Send(m.Make(kProxy, ++cand.seq, Vec3(std::nan(""), 0, 0)));  // Broken: trial aborted.
  m.Cycle();
  EXPECT_FALSE(m.out.adopting);
  EXPECT_EQ(m.state.counters.adoption_aborts, 1u);
  int cycles = 0;
  for (; cycles < 1000 && m.out.source_id != kProxy; ++cycles) {
    cand.Send(m, Vec3(0.1, 0, 0));
    m.Cycle();
  }
  EXPECT_EQ(cycles, 101);  // A full trial again.
  // A candidate that pauses for more than the watchdog starts over too.
  Master n;
  Stream late{kProxy};
  for (int k = 0; k < 60; ++k) {
    late.Send(n, Vec3(0.1, 0, 0));
    n.Cycle();
  }
  for (int k = 0; k < 25; ++k) n.Cycle();
  EXPECT_FALSE(n.out.adopting);
  late.Send(n, Vec3(0.1, 0, 0));
  n.Cycle();
  EXPECT_TRUE(n.out.adopting);
  EXPECT_EQ(n.state.candidate_since_ns, n.now - kMs);
}

TEST(MasterSafety, PrefilterDropsNonFiniteStaleAndAdmitsAllWhenNoSourceLives) {
  const MasterSafetyParams p;
  MasterAdmission all;  // Defaults: no source.
  MasterCommand c;
  c.stamp_ns = 5000 * kMs;
  c.force = Vec3(0.1, 0, 0);
  c.source_id = 42;
  EXPECT_EQ(PrefilterMasterCommand(p, all, c, c.stamp_ns), MasterCommandVerdict::kAccepted);
  EXPECT_EQ(PrefilterMasterCommand(p, all, c, c.stamp_ns + 51 * kMs), MasterCommandVerdict::kStale);
  c.force.y() = std::numeric_limits<double>::infinity();
  EXPECT_EQ(PrefilterMasterCommand(p, all, c, c.stamp_ns), MasterCommandVerdict::kNonFinite);
}

// Any sequence of arbitrary commands: the output is finite and within the limit (checked in
// every Cycle), fixed seed.
TEST(MasterSafety, RandomGarbageNeverGivesANonFiniteOrExcessiveForce) {
  Master m;
  std::mt19937_64 rng(20261216);
  const double specials[] = {
      std::nan(""), std::numeric_limits<double>::infinity(), -1e308, 1e300, 0.0, 2.0, -3.0, 5e-324};
  for (int k = 0; k < 20000; ++k) {
    const int n = static_cast<int>(rng() % 4);
    for (int j = 0; j < n; ++j) {
      MasterCommand c;
      for (int a = 0; a < 3; ++a) c.force[a] = specials[rng() % 8];
      c.source_id = static_cast<std::uint32_t>(rng() % 3);
      c.seq = rng() % 4 == 0 ? rng() : static_cast<std::uint64_t>(k + j);
      c.stamp_ns = rng() % 4 == 0 ? static_cast<std::int64_t>(rng()) : m.now;
      m.Send(c);
    }
    m.Cycle();
  }
  EXPECT_EQ(m.state.counters.output_guards, 0u);
}

// ---------------------------------------------------------------------------------------------
// Staleness by age with clocks that disagree (docs/safety.md "Staleness by age"): the proxy's
// clock reads `offset` ahead of the master's. It receives each master state `d_out` after the
// master stamped it, holds it `hold` and its answer takes `d_back` to arrive (now, at the master).
struct ClockedProxy {
  std::int64_t offset;  // Proxy's clock minus the master's, ns.
  std::uint32_t source = kProxy;
  std::uint64_t seq = 0;
  bool echo_receive = true;  // Send t2 (else: no estimate can form).
  MasterCommand Answer(const Master& m, std::int64_t d_out, std::int64_t hold, std::int64_t d_back,
                       const Vec3& f) {
    MasterCommand c;
    c.force = f;
    c.seq = ++seq;
    c.source_id = source;
    c.arrival_ns = m.now;
    c.answers_stamp_ns = m.now - d_back - hold - d_out;  // t1, master's clock.
    c.answers_receive_ns = echo_receive ? c.answers_stamp_ns + d_out + offset : 0;  // t2.
    c.stamp_ns = c.answers_stamp_ns + d_out + hold + offset;  // t3, proxy's clock.
    c.answers_seq = seq;
    return c;
  }
};

constexpr std::int64_t kUs = 1'000;
constexpr std::int64_t kThousandS = 1'000'000 * kMs;

TEST(MasterSafetyClocks, AProxyWhoseClockIsThousandSecondsOffIsAdoptedAndItsOffsetEstimated) {
  for (const std::int64_t offset : {kThousandS, -kThousandS, 3 * kMs}) {
    Master m;
    ClockedProxy p{offset};
    for (int k = 0; k < 300; ++k) {
      m.Send(p.Answer(m, 100 * kUs, 200 * kUs, 100 * kUs, Vec3(0.5, 0, 0)));
      m.Cycle();
    }
    EXPECT_EQ(m.out.status, MasterSafetyStatus::kCommanded) << offset;
    EXPECT_EQ(m.out.source_id, kProxy);
    EXPECT_EQ(m.state.counters.stale, 0u);
    EXPECT_EQ(m.state.counters.accepted, 300u - 100u);  // Adoption trial of 100 ms first.
    ASSERT_TRUE(m.out.clock.valid);
    EXPECT_EQ(m.out.clock_source, kProxy);
    EXPECT_EQ(m.out.clock.offset_ns, offset);  // Symmetric delays: exact.
    EXPECT_EQ(m.out.clock.delay_ns, 100 * kUs);
    EXPECT_LE(m.out.clock.uncertainty_ns, 100 * kUs + 1 * kUs);
  }
  // Without the echoes (no estimate, no echo bound) a stamp 1000 s off is stale: the old rule.
  Master legacy;
  Stream s{kProxy};
  for (int k = 0; k < 50; ++k) {
    MasterCommand c = legacy.Make(kProxy, ++s.seq, Vec3(0.5, 0, 0));
    c.stamp_ns += kThousandS;
    legacy.Send(c);
    legacy.Cycle();
  }
  EXPECT_EQ(legacy.state.counters.stale, 50u);
  EXPECT_EQ(legacy.out.source_id, 0u);
}

TEST(MasterSafetyClocks, ACommandOlderThanStaleIsRejectedWhateverTheOffset) {
  for (const std::int64_t offset : {kThousandS, -kThousandS}) {
    Master m;
    ClockedProxy p{offset};
    for (int k = 0; k < 200; ++k) {
      m.Send(p.Answer(m, 100 * kUs, 200 * kUs, 100 * kUs, Vec3(0.5, 0, 0)));
      m.Cycle();
    }
    ASSERT_EQ(m.out.source_id, kProxy);
    const std::uint64_t last = m.out.last_command_seq;
    // Sent 60 ms ago (its way back took 60 ms): both bounds say > 50 ms.
    m.Send(p.Answer(m, 100 * kUs, 200 * kUs, 60 * kMs, Vec3(1.0, 0, 0)));
    m.Cycle();
    EXPECT_EQ(m.state.counters.stale, 1u) << offset;
    EXPECT_EQ(m.out.last_command_seq, last);
    EXPECT_NEAR(m.out.force.x(), 0.5, 1e-12);
    // Sent 45 ms ago: young enough (the bound is 45 ms + the uncertainty of ~0.1 ms).
    m.Send(p.Answer(m, 100 * kUs, 200 * kUs, 45 * kMs, Vec3(1.0, 0, 0)));
    m.Cycle();
    EXPECT_EQ(m.state.counters.stale, 1u);
    EXPECT_EQ(m.out.last_command_seq, last + 2);
    // Answers a state 70 ms old, but was sent 0.1 ms ago (it held the state): the estimate knows
    // it is young although the echo alone would call it stale.
    m.Send(p.Answer(m, 100 * kUs, 70 * kMs, 100 * kUs, Vec3(1.0, 0, 0)));
    m.Cycle();
    EXPECT_EQ(m.state.counters.stale, 1u);
    EXPECT_EQ(m.out.last_command_seq, last + 3);
  }
}

TEST(MasterSafetyClocks, BeforeAnEstimateTheEchoOfTheMastersOwnStampBoundsTheAge) {
  Master m;
  ClockedProxy p{kThousandS};
  p.echo_receive = false;  // No t2: no estimate ever.
  for (int k = 0; k < 200; ++k) {
    m.Send(p.Answer(m, 100 * kUs, 200 * kUs, 100 * kUs, Vec3(0.5, 0, 0)));
    m.Cycle();
  }
  ASSERT_EQ(m.out.source_id, kProxy);
  EXPECT_FALSE(m.out.clock.valid);
  EXPECT_EQ(m.out.clock_source, 0u);
  EXPECT_EQ(m.state.counters.stale, 0u);
  const std::uint64_t last = m.out.last_command_seq;
  // Answers a state 50.4 ms old: only the echo is known, and it says "maybe older than 50 ms".
  m.Send(p.Answer(m, 100 * kUs, 200 * kUs, 50 * kMs, Vec3(1.0, 0, 0)));
  m.Cycle();
  EXPECT_EQ(m.state.counters.stale, 1u);
  EXPECT_EQ(m.out.last_command_seq, last);
  m.Send(p.Answer(m, 100 * kUs, 200 * kUs, 49 * kMs, Vec3(1.0, 0, 0)));
  m.Cycle();
  EXPECT_EQ(m.out.last_command_seq, last + 2);
}

TEST(MasterSafetyClocks, ACommandFromTheFutureIsStale) {
  Master m;
  ClockedProxy p{-kThousandS};
  for (int k = 0; k < 200; ++k) {
    m.Send(p.Answer(m, 100 * kUs, 200 * kUs, 100 * kUs, Vec3(0.5, 0, 0)));
    m.Cycle();
  }
  ASSERT_TRUE(m.out.clock.valid);
  const std::uint64_t last = m.out.last_command_seq;
  // Stamped 100 ms later than its echoes allow (a broken or spoofed clock): its own exchange has
  // a negative round trip (not taken into the estimate), and the estimate puts it in the future.
  MasterCommand future = p.Answer(m, 100 * kUs, 200 * kUs, 100 * kUs, Vec3(1, 0, 0));
  future.stamp_ns += 100 * kMs;
  m.Send(future);
  m.Cycle();
  EXPECT_EQ(m.state.counters.stale, 1u);
  EXPECT_EQ(m.state.clock.counters.negative_delay, 1u);
  EXPECT_EQ(m.out.last_command_seq, last);
  // An echo of a master stamp after now: not an answer to any state sent.
  MasterCommand echo = p.Answer(m, 100 * kUs, 200 * kUs, 100 * kUs, Vec3(1, 0, 0));
  echo.answers_stamp_ns = m.now + kMs;
  EXPECT_EQ(PrefilterMasterCommand(m.params, m.out.admission, echo, m.now),
            MasterCommandVerdict::kStale);
  m.Send(echo);
  m.Cycle();
  EXPECT_EQ(m.state.counters.stale, 2u);
  // The pre-filter has no estimate: an old echo passes it, the step judges the age.
  MasterCommand old = p.Answer(m, 100 * kUs, 200 * kUs, 80 * kMs, Vec3(1, 0, 0));
  EXPECT_EQ(PrefilterMasterCommand(m.params, m.out.admission, old, m.now),
            MasterCommandVerdict::kAccepted);
  m.Send(old);
  m.Cycle();
  EXPECT_EQ(m.state.counters.stale, 3u);
}

TEST(MasterSafetyClocks, IsStaleCommandCombinesTheBounds) {
  const std::int64_t now = 10'000 * kMs, stale = 50 * kMs;
  MasterCommand c;
  c.stamp_ns = now - 10 * kMs + kThousandS;  // Sender's clock.
  ClockEstimate e;
  e.valid = true;
  e.offset_ns = kThousandS;
  e.uncertainty_ns = 5 * kMs;
  EXPECT_FALSE(IsStaleCommand(c, &e, now, stale));  // 10 ms +- 5 ms.
  c.stamp_ns = now - 46 * kMs + kThousandS;
  EXPECT_TRUE(IsStaleCommand(c, &e, now, stale));  // Up to 51 ms: maybe stale.
  c.answers_stamp_ns = now - 47 * kMs;             // ... but the echo bounds it by 47 ms.
  EXPECT_FALSE(IsStaleCommand(c, &e, now, stale));
  c.answers_stamp_ns = now - 60 * kMs;
  EXPECT_TRUE(IsStaleCommand(c, &e, now, stale));
  EXPECT_FALSE(IsStaleCommand(c, nullptr, now - 15 * kMs, stale));  // Echo alone: 45 ms.
  c.answers_stamp_ns = std::numeric_limits<std::int64_t>::min();    // From the wire: any value.
  EXPECT_TRUE(IsStaleCommand(c, nullptr, now, stale));
}

}  // namespace
}  // namespace teleop::core
