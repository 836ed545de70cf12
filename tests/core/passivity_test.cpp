// Time-domain passivity core (core/passivity.hpp): packets, epochs and the two controllers,
// against analytic values and the passivity invariants (the guidance tank: guidance_tank_test).
#include <teleop/core/passivity.hpp>
#include <teleop/core/proxy_supervisor.hpp>

#include <array>

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <new>
#include <random>
#include <string>

// Counts heap allocations, to show that the steps allocate nothing.
namespace {
std::atomic<long> g_allocations{0};
}
void* operator new(std::size_t size) {
  ++g_allocations;
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace teleop::core {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

bool Mentions(const ProblemList& p, const std::string& key) {
  for (const std::string& s : p.problems()) {
    if (s.rfind(key + ":", 0) == 0) return true;
  }
  return false;
}

TEST(PassivityParams, EachBadValueIsNamed) {
  EXPECT_TRUE(PassivityParams{}.Validate().empty());
  PassivityParams p;
  p.max_damping = -1.0;
  p.min_speed = 0.0;
  p.drift_gain = kNaN;
  p.max_drift_speed = -0.1;
  p.reserve_fraction = 1.5;
  p.reserve_capacity = -1.0;
  p.reserve_window = kNaN;
  const ProblemList problems = p.Validate();
  for (const char* key : {"max_damping", "min_speed", "drift_gain", "max_drift_speed",
                          "reserve_fraction", "reserve_capacity", "reserve_window"}) {
    EXPECT_TRUE(Mentions(problems, key)) << key;
  }
}

// Two links joined by a perfect exchange until both are in the same epoch.
void Handshake(EnergyLink& a, EnergyLink& b) {
  for (int i = 0; i < 4; ++i) {
    ReceivePacket(b, MakePacket(a));
    ReceivePacket(a, MakePacket(b));
  }
}

TEST(EnergyLink, FreshSidesAgreeOnAnEpochWithZeroBudget) {
  EnergyLink a, b;
  Handshake(a, b);
  EXPECT_NE(a.epoch, 0u);
  EXPECT_EQ(a.epoch, b.epoch);
  EXPECT_EQ(Budget(a), 0.0);
  EXPECT_EQ(Budget(b), 0.0);
}

TEST(EnergyLink, KeepsTheLargestEnergyAndRejectsDecreasingAndInvalidOnes) {
  EnergyLink a, b;
  Handshake(a, b);
  EnergyPacket p = MakePacket(b);
  p.energy_in = 2.0;
  EXPECT_EQ(ReceivePacket(a, p), PacketVerdict::kCredited);
  EXPECT_EQ(Budget(a), 2.0);
  p.energy_in = 1.5;  // Reordered: an older, smaller value.
  EXPECT_EQ(ReceivePacket(a, p), PacketVerdict::kRejectedDecreasing);
  EXPECT_EQ(Budget(a), 2.0);
  EXPECT_EQ(a.rejected_decreasing, 1u);
  for (double bad : {kNaN, std::numeric_limits<double>::infinity(), -1.0}) {
    p.energy_in = bad;
    EXPECT_EQ(ReceivePacket(a, p), PacketVerdict::kRejectedInvalid);
  }
  p.energy_in = 3.0;
  p.energy_out = kNaN;
  EXPECT_EQ(ReceivePacket(a, p), PacketVerdict::kRejectedInvalid);
  EXPECT_EQ(a.rejected_invalid, 4u);
  EXPECT_EQ(Budget(a), 2.0);
}

TEST(EnergyLink, AReorderedStreamOnlyUnderestimates) {
  EnergyLink a, b;
  Handshake(a, b);
  // b's E_in grows 0.01 J per packet; a receives them in a scrambled order.
  const int order[] = {3, 1, 2, 7, 5, 4, 6, 9, 8, 10};
  double seen_max = 0.0;
  for (int k : order) {
    EnergyPacket p = MakePacket(b);
    p.energy_in = 0.01 * k;
    ReceivePacket(a, p);
    seen_max = std::max(seen_max, p.energy_in);
    EXPECT_DOUBLE_EQ(Budget(a), seen_max);  // Never above the truth, never decreasing.
  }
}

TEST(EnergyLink, AResetGivesNoBudgetUntilThePeerAcknowledges) {
  EnergyLink a, b;
  Handshake(a, b);
  BookPortEnergy(PassivityParams{}, b, 5.0);  // b received 5 J at its port ...
  ReceivePacket(a, MakePacket(b));
  const double before = Budget(a);
  EXPECT_GT(before, 0.0);
  StartEpoch(a);  // ... then a resets (clutch, fixture switch).
  EXPECT_EQ(Budget(a), 0.0);
  EXPECT_TRUE(a.awaiting_ack);
  // b's packets of the old epoch, still in flight, are not credited.
  EXPECT_EQ(ReceivePacket(a, MakePacket(b)), PacketVerdict::kIgnored);
  EXPECT_EQ(Budget(a), 0.0);
  // b adopts the new epoch (it acknowledges b's epoch) and resets its own energies.
  EXPECT_EQ(ReceivePacket(b, MakePacket(a)), PacketVerdict::kAdopted);
  EXPECT_EQ(b.epoch, a.epoch);
  EXPECT_EQ(b.own.in, 0.0);
  EXPECT_EQ(ReceivePacket(a, MakePacket(b)), PacketVerdict::kCredited);
  EXPECT_FALSE(a.awaiting_ack);
  EXPECT_EQ(Budget(a), 0.0);  // Nothing of the old 5 J.
}

TEST(EnergyLink, ARestartedPeerNeverCreditsTheOldEpoch) {
  EnergyLink a, b;
  Handshake(a, b);
  BookPortEnergy(PassivityParams{}, a, 10.0);
  ReceivePacket(b, MakePacket(a));
  EXPECT_GT(Budget(b), 0.0);
  const std::uint32_t old_epoch = a.epoch;
  EnergyLink fresh;  // b restarts: nothing survives.
  // a's packets of the established epoch reach the fresh b first: ignored.
  EXPECT_EQ(ReceivePacket(fresh, MakePacket(a)), PacketVerdict::kIgnored);
  EXPECT_EQ(Budget(fresh), 0.0);
  // a sees the fresh peer and proposes a new epoch; the fresh b adopts it.
  EXPECT_EQ(ReceivePacket(a, MakePacket(fresh)), PacketVerdict::kProposed);
  EXPECT_GT(a.epoch, old_epoch);
  EXPECT_EQ(Budget(a), 0.0);
  EXPECT_EQ(ReceivePacket(fresh, MakePacket(a)), PacketVerdict::kAdopted);
  EXPECT_EQ(Budget(fresh), 0.0);  // Not the old 10 J.
  // While a waits for the acknowledgement, more epoch-0 packets do not start more epochs.
  EnergyLink stale_copy;
  EXPECT_EQ(ReceivePacket(a, MakePacket(stale_copy)), PacketVerdict::kIgnored);
}

// ---- Impedance port ---------------------------------------------------------------------------

TEST(ImpedancePort, WithoutBudgetTheOutputIsCutToZeroNeverReversed) {
  PassivityParams p;
  EnergyLink link;  // W = 0.
  ImpedancePortInput in;
  in.force = Vec3(1.0, 0.5, 0.0);     // N, pushing along +x ...
  in.velocity = Vec3(0.1, 0.0, 0.0);  // ... while the device moves along +x: output.
  const ImpedancePortOutput out = StepImpedancePort(p, link, in);
  ASSERT_TRUE(out.valid);
  EXPECT_TRUE(out.active);
  EXPECT_NEAR(out.force.dot(in.velocity), 0.0, 1e-15);  // Exactly the budget: nothing out.
  EXPECT_NEAR(out.force.y(), 0.5, 1e-15);               // Across v: untouched.
  EXPECT_LE(out.damping, p.max_damping);
  EXPECT_GE(out.budget, -1e-15);
  EXPECT_NEAR(out.dissipated, 1e-3 * 0.1, 1e-15);  // T f_c . v.
}

TEST(ImpedancePort, DampingMatchesTheAnalyticAlphaWhenWithinTheLimit) {
  PassivityParams p;
  EnergyLink link;
  link.peer_in = 1e-5;  // J of budget.
  ImpedancePortInput in;
  in.force = Vec3(0.5, 0.0, 0.0);
  in.velocity = Vec3(0.2, 0.0, 0.0);
  in.dt = 1e-3;
  // alpha = (T f.v - W) / (T v^2) = (1e-4 - 1e-5) / (1e-3 0.04) = 2.25 N s/m.
  const ImpedancePortOutput out = StepImpedancePort(p, link, in);
  EXPECT_NEAR(out.damping, 2.25, 1e-12);
  EXPECT_LT(out.force_cut, 1e-12);
  EXPECT_NEAR(out.budget, 0.0, 1e-18);
  EXPECT_NEAR(out.force.x(), 0.5 - 2.25 * 0.2, 1e-12);
}

TEST(ImpedancePort, TheDeviceDampingIsCountedIntoTheBudget) {
  PassivityParams p;
  EnergyLink link;
  link.peer_in = 1e-5;  // J of budget.
  ImpedancePortInput in;
  in.force = Vec3(0.5, 0.0, 0.0);
  in.velocity = Vec3(0.2, 0.0, 0.0);
  in.dt = 1e-3;
  in.device_damping = 0.5;  // N s/m: the damper dissipates T b v^2 = 2e-5 J this step.
  // alpha = (T f.v - T b v^2 - W) / (T v^2) = (1e-4 - 2e-5 - 1e-5) / 4e-5 = 1.75 N s/m.
  const ImpedancePortOutput out = StepImpedancePort(p, link, in);
  EXPECT_NEAR(out.damping, 1.75, 1e-12);
  EXPECT_NEAR(out.budget, 0.0, 1e-18);
  EXPECT_NEAR(out.force.x(), 0.5 - 1.75 * 0.2, 1e-12);
  // Within the damper's share nothing is controlled: f.v T = 1.6e-5 J <= 2e-5 J.
  EnergyLink empty;
  in.force = Vec3(0.08, 0.0, 0.0);
  const ImpedancePortOutput free = StepImpedancePort(p, empty, in);
  EXPECT_FALSE(free.active);
  EXPECT_EQ(free.force, in.force);
  EXPECT_NEAR(empty.own.in - empty.own.out, 2e-5 - 1.6e-5, 1e-18);
}

TEST(ImpedancePort, ChannelPlusDamperNeverDeliversNetEnergy) {
  // Random forces and velocities (fixed seed), no energy from the peer: the composite of the
  // channel and the device's damper, seen from the hand, delivers sum T (f.v - b |v|^2) <= 0 at
  // every step, summed here from the rendered forces, independently of the port's books.
  PassivityParams p;
  p.reserve_fraction = 0.3;
  std::mt19937 rng(7);
  std::normal_distribution<double> force(0.0, 1.0), speed(0.0, 0.05);
  EnergyLink link;
  const double b = 0.4, dt = 1e-3;
  double delivered = 0.0;
  int active = 0;
  for (int k = 0; k < 20000; ++k) {
    ImpedancePortInput in;
    in.force = Vec3(force(rng), force(rng), force(rng));
    in.velocity = Vec3(speed(rng), speed(rng), speed(rng));
    in.dt = dt;
    in.device_damping = b;
    const ImpedancePortOutput out = StepImpedancePort(p, link, in);
    ASSERT_TRUE(out.valid);
    active += out.active ? 1 : 0;
    delivered += dt * (out.force.dot(in.velocity) - b * in.velocity.squaredNorm());
    ASSERT_LE(delivered, 1e-15) << "step " << k;
    ASSERT_GE(out.budget, -1e-15) << "step " << k;
  }
  EXPECT_GT(active, 1000);  // The controller had work to do.
}

TEST(ImpedancePort, EnergyIntoTheChannelNeedsNoControl) {
  EnergyLink link;
  ImpedancePortInput in;
  in.force = Vec3(-1.0, 0.0, 0.0);  // Opposes the motion: the device feeds the channel.
  in.velocity = Vec3(0.1, 0.0, 0.0);
  const ImpedancePortOutput out = StepImpedancePort(PassivityParams{}, link, in);
  EXPECT_FALSE(out.active);
  EXPECT_EQ(out.force, in.force);
  EXPECT_NEAR(link.own.in, 1e-4, 1e-15);  // -T f . v.
}

TEST(ImpedancePort, AtRestWithDebtNothingBlowsUp) {
  PassivityParams p;
  p.cut_force = false;
  EnergyLink link;
  link.own.out = 1e-3;  // 1 mJ of debt.
  ImpedancePortInput in;
  in.force = Vec3(1.0, 0.0, 0.0);
  in.velocity = Vec3::Zero();
  const ImpedancePortOutput out = StepImpedancePort(p, link, in);
  EXPECT_TRUE(out.valid);
  EXPECT_EQ(out.damping, 0.0);
  EXPECT_EQ(out.force, in.force);  // Nothing flows at v = 0.
  EXPECT_DOUBLE_EQ(out.budget, -1e-3);
  // Creeping along the force: the damping stays at its bound (no blow-up as v -> 0) and what it
  // cannot dissipate stays as debt.
  in.velocity = Vec3(1e-6, 0.0, 0.0);
  const ImpedancePortOutput slow = StepImpedancePort(p, link, in);
  EXPECT_DOUBLE_EQ(slow.damping, p.max_damping);
  EXPECT_NEAR(slow.budget, -1e-3 - 1e-3 * (1.0 - p.max_damping * 1e-6) * 1e-6, 1e-18);
}

TEST(ImpedancePort, DebtIsDissipatedByLaterMotion) {
  PassivityParams p;
  p.cut_force = false;
  EnergyLink link;
  link.own.out = 1e-4;  // J.
  ImpedancePortInput in;
  in.force = Vec3::Zero();
  in.velocity = Vec3(0.1, 0.0, 0.0);
  int steps = 0;
  while (Budget(link) < -1e-12 && steps < 1000) {
    const ImpedancePortOutput out = StepImpedancePort(p, link, in);
    EXPECT_LE(out.damping, p.max_damping);
    ++steps;
  }
  // alpha_max v^2 T = 20 * 0.01 * 1e-3 = 2e-4 J per step at most: a single step here.
  EXPECT_EQ(steps, 1);
}

TEST(ImpedancePort, NonFiniteInputGivesZeroForceAndBooksNothing) {
  EnergyLink link;
  ImpedancePortInput in;
  in.force = Vec3(kNaN, 0.0, 0.0);
  const ImpedancePortOutput out = StepImpedancePort(PassivityParams{}, link, in);
  EXPECT_FALSE(out.valid);
  EXPECT_EQ(out.force, Vec3::Zero());
  EXPECT_EQ(link.own.in + link.own.out, 0.0);
}

TEST(ImpedancePort, DisabledObservesOnly) {
  PassivityParams p;
  p.enabled = false;
  EnergyLink link;
  ImpedancePortInput in;
  in.force = Vec3(1.0, 0.0, 0.0);
  in.velocity = Vec3(0.1, 0.0, 0.0);
  const ImpedancePortOutput out = StepImpedancePort(p, link, in);
  EXPECT_EQ(out.force, in.force);
  EXPECT_NEAR(out.budget, -1e-4, 1e-15);  // The observer shows the channel went active.
}

TEST(ImpedancePort, TheForceLimitIsAppliedAndBooked) {
  EnergyLink link;
  ImpedancePortInput in;
  in.force = Vec3(-10.0, 0.0, 0.0);
  in.velocity = Vec3(0.1, 0.0, 0.0);
  in.force_limit = 3.3;
  const ImpedancePortOutput out = StepImpedancePort(PassivityParams{}, link, in);
  EXPECT_TRUE(out.saturated);
  EXPECT_NEAR(out.force.norm(), 3.3, 1e-12);
  EXPECT_NEAR(link.own.in, 3.3e-4, 1e-15);
}

// ---- Admittance port --------------------------------------------------------------------------

TEST(AdmittancePort, ShrinksOnlyTheStepAlongTheForce) {
  PassivityParams p;
  p.drift_gain = 0.0;
  EnergyLink link;
  link.peer_in = 1e-4;  // J.
  AdmittancePortState state;
  ResetAdmittancePort(state, Vec3::Zero());
  AdmittancePortInput in;
  in.target =
      Vec3(-0.01, 0.01, 0.0);  // Against F along x (costs 1 N * 0.01 m = 10 mJ), across in y.
  in.port_force = Vec3(1.0, 0.0, 0.0);
  const AdmittancePortOutput out = StepAdmittancePort(p, link, state, in);
  ASSERT_TRUE(out.valid);
  EXPECT_TRUE(out.active);
  EXPECT_NEAR(out.position.y(), 0.01, 1e-15);   // Across F: free.
  EXPECT_NEAR(out.position.x(), -1e-4, 1e-12);  // Along F: what 0.1 mJ pays for.
  EXPECT_NEAR(out.kept, 0.01, 1e-9);
  EXPECT_GE(out.budget, 0.0);
  EXPECT_LT(out.budget, 1e-15);
}

// The sampled spring (docs/passivity.md, "The sampled spring"): a step dx of x_r against a
// spring K whose force F was read before the step changes the spring's energy by
// -F.dx + K |dx|^2 / 2, exactly (the force falls linearly over the step).
TEST(AdmittancePort, TheSampledSpringsShareIsBookedAndAffordedExactly) {
  PassivityParams p;
  p.drift_gain = 0.0;
  const double K = 200.0;
  // Towards the spring's anchor with budget to spare: the step is taken and its exact spring
  // energy booked (F = K (x_p - x_r), x_p = 10 mm ahead).
  {
    EnergyLink link;
    link.peer_in = 1.0;
    AdmittancePortState state;
    ResetAdmittancePort(state, Vec3::Zero());
    AdmittancePortInput in;
    in.port_force = Vec3(K * 0.01, 0.0, 0.0);
    in.port_stiffness = Vec3::Constant(K);
    in.target = Vec3(0.004, 0.0, 0.0);
    const AdmittancePortOutput out = StepAdmittancePort(p, link, state, in);
    ASSERT_TRUE(out.valid);
    EXPECT_FALSE(out.active);
    const double before = 0.5 * K * 0.01 * 0.01, after = 0.5 * K * 0.006 * 0.006;
    // The port output what the spring lost, negatively: it took energy back.
    EXPECT_NEAR(link.own.out - link.own.in, after - before, 1e-15);
  }
  // No force yet (F = 0), a budget of 1 uJ: the step across the spring costs K |dx|^2 / 2, and is
  // cut to the length that pays: |dx| = sqrt(2 W / K) = 0.1 mm, in the step's direction.
  {
    EnergyLink link;
    link.peer_in = 1e-6;
    AdmittancePortState state;
    ResetAdmittancePort(state, Vec3::Zero());
    AdmittancePortInput in;
    in.port_stiffness = Vec3::Constant(K);
    in.target = Vec3(0.0, 0.003, 0.004);
    const AdmittancePortOutput out = StepAdmittancePort(p, link, state, in);
    ASSERT_TRUE(out.valid);
    EXPECT_TRUE(out.active);
    EXPECT_NEAR(out.position.norm(), std::sqrt(2e-6 / K), 1e-12);
    EXPECT_NEAR(out.position.normalized().dot(in.target.normalized()), 1.0, 1e-12);
    EXPECT_GE(out.budget, 0.0);
    EXPECT_LT(out.budget, 1e-15);
  }
  // Against F with a budget: the kept share solves -F.dx + K |dx|^2 / 2 = W (a quadratic),
  // against the linear share W / (F.dx) of a port that leaves the spring out.
  {
    EnergyLink link;
    link.peer_in = 1e-4;
    AdmittancePortState state;
    ResetAdmittancePort(state, Vec3::Zero());
    AdmittancePortInput in;
    in.port_force = Vec3(1.0, 0.0, 0.0);
    in.port_stiffness = Vec3::Constant(K);
    in.target = Vec3(-0.01, 0.0, 0.0);
    const AdmittancePortOutput out = StepAdmittancePort(p, link, state, in);
    const double dx = -out.position.x();
    EXPECT_NEAR(1.0 * dx + 0.5 * K * dx * dx, 1e-4, 1e-15);
    EXPECT_LT(dx, 1e-4);  // The linear share would be 0.1 mm.
    EXPECT_GE(out.budget, 0.0);
    EXPECT_LT(out.budget, 1e-15);
  }
}

TEST(AdmittancePort, DriftIsCompensatedFromSurplusOnly) {
  PassivityParams p;
  EnergyLink link;  // No budget.
  AdmittancePortState state;
  ResetAdmittancePort(state, Vec3::Zero());
  AdmittancePortInput in;
  in.target = Vec3(-0.01, 0.0, 0.0);
  in.port_force = Vec3(1.0, 0.0, 0.0);
  AdmittancePortOutput out;
  for (int i = 0; i < 100; ++i) out = StepAdmittancePort(p, link, state, in);
  EXPECT_NEAR(out.drift, 0.01, 1e-12);  // Stuck: no surplus, no compensation.
  EXPECT_GE(out.budget, 0.0);
  // With surplus the copy closes in at most max_drift_speed.
  link.peer_in = 1.0;
  out = StepAdmittancePort(p, link, state, in);
  EXPECT_NEAR(out.drift_step, std::min(p.drift_gain * 1e-3 * 0.01, p.max_drift_speed * 1e-3),
              1e-15);
  for (int i = 0; i < 5000; ++i) out = StepAdmittancePort(p, link, state, in);
  EXPECT_LT(out.drift, 1e-4);
  EXPECT_GE(out.budget, 0.0);
}

TEST(AdmittancePort, DisabledFollowsThePeerAndObserves) {
  PassivityParams p;
  p.enabled = false;
  EnergyLink link;
  AdmittancePortState state;
  ResetAdmittancePort(state, Vec3::Zero());
  AdmittancePortInput in;
  in.target = Vec3(-0.01, 0.0, 0.0);
  in.port_force = Vec3(1.0, 0.0, 0.0);
  const AdmittancePortOutput out = StepAdmittancePort(p, link, state, in);
  EXPECT_EQ(out.position, in.target);
  EXPECT_NEAR(out.budget, -0.01, 1e-15);
}

TEST(AdmittancePort, NonFiniteInputHoldsTheCopy) {
  EnergyLink link;
  AdmittancePortState state;
  ResetAdmittancePort(state, Vec3(0.1, 0.0, 0.0));
  AdmittancePortInput in;
  in.target = Vec3(kNaN, 0.0, 0.0);
  const AdmittancePortOutput out = StepAdmittancePort(PassivityParams{}, link, state, in);
  EXPECT_FALSE(out.valid);
  EXPECT_EQ(out.position, Vec3(0.1, 0.0, 0.0));
}

// ---- Local reserve ----------------------------------------------------------------------------

TEST(LocalReserve, WithheldEnergyIsSpentOnlyHereAndTheSumStaysPassive) {
  PassivityParams p;
  p.reserve_fraction = 0.5;  // Capacity 1 mJ (the default).
  EnergyLink a, b;
  Handshake(a, b);
  a.since_output = 0.0;        // a's flow just reversed (the reserve's gate is open).
  BookPortEnergy(p, a, 1e-3);  // 1 mJ in at a.
  EXPECT_NEAR(a.withheld, 5e-4, 1e-18);
  EXPECT_NEAR(MakePacket(a).energy_in, 5e-4, 1e-18);  // Only the rest is advertised.
  EXPECT_NEAR(Budget(a), 5e-4, 1e-18);
  ReceivePacket(b, MakePacket(a));
  // Both spend all they may: the total out equals the total in.
  EXPECT_NEAR(Budget(a) + Budget(b), 1e-3, 1e-18);
  // The reserve stops growing at its capacity.
  BookPortEnergy(p, a, 1.0);
  EXPECT_NEAR(Budget(a), p.reserve_capacity, 1e-15);
}

TEST(LocalReserve, AOneWayFlowIsAdvertisedWholeAndAReversalOpensTheReserve) {
  PassivityParams p;  // reserve_fraction 0.1.
  p.reserve_window = 0.1;
  EnergyLink link;
  StartEpoch(link);
  AdmittancePortState port;
  ResetAdmittancePort(port, Vec3::Zero());
  // The environment pushes x_r along its motion: every step is an input (a one-way flow).
  AdmittancePortInput in;
  in.port_force = Vec3(1.0, 0.0, 0.0);  // N.
  in.dt = 1e-3;
  for (int i = 1; i <= 200; ++i) {
    in.target = Vec3(1e-4 * i, 0.0, 0.0);
    StepAdmittancePort(p, link, port, in);
  }
  EXPECT_NEAR(link.own.in, 0.02, 1e-15);  // 200 steps of 1 N x 0.1 mm.
  EXPECT_EQ(link.withheld, 0.0);          // Nothing kept back: the peer may spend it all.
  EXPECT_EQ(MakePacket(link).energy_in, link.own.in);
  // One step that would output (the motion reverses against the force), then inputs again:
  // for reserve_window s they feed the reserve.
  in.target = Vec3(0.0199, 0.0, 0.0);
  StepAdmittancePort(p, link, port, in);
  EXPECT_EQ(link.since_output, 0.0);
  const double in_before = link.own.in;
  for (int i = 1; i <= 50; ++i) {  // 50 ms, inside the window.
    in.target = Vec3(0.0199 + 1e-5 * i, 0.0, 0.0);
    StepAdmittancePort(p, link, port, in);
  }
  EXPECT_NEAR(link.withheld, 0.1 * (link.own.in - in_before), 1e-15);
  const double withheld = link.withheld;
  for (int i = 51; i <= 200; ++i) {  // Past the window: advertised whole again.
    in.target = Vec3(0.0199 + 1e-5 * i, 0.0, 0.0);
    StepAdmittancePort(p, link, port, in);
  }
  EXPECT_GT(link.withheld, withheld);  // Up to 0.1 s after the reversal ...
  const double at_window = link.withheld;
  for (int i = 201; i <= 300; ++i) {
    in.target = Vec3(0.0199 + 1e-5 * i, 0.0, 0.0);
    StepAdmittancePort(p, link, port, in);
  }
  EXPECT_EQ(link.withheld, at_window);  // ... and no longer.
  // reserve_window 0: never a reserve.
  p.reserve_window = 0.0;
  EnergyLink none;
  StartEpoch(none);
  none.since_output = 1e-3;
  BookPortEnergy(p, none, 1e-3);
  EXPECT_EQ(none.withheld, 0.0);
}

TEST(PassivitySteps, AllocateNothing) {
  PassivityParams p;
  EnergyLink a, b;
  AdmittancePortState port;
  ImpedancePortInput imp;
  AdmittancePortInput adm;
  const long before = g_allocations.load();
  for (int i = 0; i < 1000; ++i) {
    imp.force = Vec3(std::sin(0.01 * i), 0.2, 0.0);
    imp.velocity = Vec3(std::cos(0.013 * i), 0.0, 0.1);
    StepImpedancePort(p, a, imp);
    adm.target = Vec3(0.01 * std::sin(0.02 * i), 0.0, 0.0);
    adm.port_force = Vec3(-std::sin(0.02 * i), 0.1, 0.0);
    StepAdmittancePort(p, b, port, adm);
    ReceivePacket(a, MakePacket(b));
    ReceivePacket(b, MakePacket(a));
    if (i % 300 == 0) StartEpoch(a);
  }
  EXPECT_EQ(g_allocations.load() - before, 0);
}

// ---- Instability monitor -------------------------------------------------------------------

TEST(InstabilityMonitor, DutyFollowsAFirstOrderFilterAndTheAlarmHasHysteresis) {
  InstabilityMonitorParams p;  // window 0.5 s, max_duty 0.5.
  InstabilityMonitorState s;
  const double dt = 1e-3;
  int n = 0;
  for (; n < 500; ++n) StepInstabilityMonitor(p, s, 0.0, true, dt);  // One time constant.
  EXPECT_NEAR(s.duty, 1.0 - std::pow(1.0 - dt / p.window, 500), 1e-12);
  EXPECT_NEAR(s.duty, 1.0 - std::exp(-1.0), 2e-3);
  EXPECT_TRUE(s.alarm);  // 0.632 > 0.5.
  EXPECT_EQ(s.alarms, 1u);
  // Idle: the alarm stays until the duty is below half the limit (0.25), then clears once.
  bool cleared_above = false;
  while (s.alarm) {
    StepInstabilityMonitor(p, s, 0.0, false, dt);
    if (!s.alarm && s.duty >= 0.25) cleared_above = true;
  }
  EXPECT_FALSE(cleared_above);
  EXPECT_LT(s.duty, 0.25);
  EXPECT_EQ(s.alarms, 1u);
}

TEST(InstabilityMonitor, DissipatedPowerRaisesTheAlarmAndBadInputIsIgnored) {
  InstabilityMonitorParams p;
  p.max_dissipation_rate = 0.1;  // W.
  InstabilityMonitorState s;
  // 1 mJ per ms is 1 W; the rate passes 0.1 W after ln(1/0.9) window = 53 ms.
  int n = 0;
  while (!StepInstabilityMonitor(p, s, 1e-3, false, 1e-3)) ++n;
  EXPECT_NEAR(n, 0.5 * std::log(1.0 / 0.9) / 1e-3, 2.0);
  const InstabilityMonitorState before = s;
  StepInstabilityMonitor(p, s, kNaN, true, 1e-3);
  StepInstabilityMonitor(p, s, 1.0, true, 0.0);
  EXPECT_EQ(s.duty, before.duty);
  EXPECT_EQ(s.dissipation_rate, before.dissipation_rate);
  InstabilityMonitorParams bad;
  bad.window = 0.0;
  bad.max_dissipation_rate = kNaN;
  bad.max_duty = 1.5;
  for (const char* key : {"window", "max_dissipation_rate", "max_duty"}) {
    EXPECT_TRUE(Mentions(bad.Validate(), key)) << key;
  }
  ChannelPassivityParams channel;
  channel.alarm = bad;
  EXPECT_TRUE(Mentions(channel.Validate(), "alarm.window"));
}

// ---- The master's cycle --------------------------------------------------------------------

constexpr std::uint32_t kProxyA = 0xA1u, kProxyB = 0xB2u;

// A proxy link that proposed epoch `epoch` to a master and got its acknowledgement.
SourcedPacket ProxyPacket(std::uint32_t source, const EnergyLink& proxy) {
  SourcedPacket p;
  p.source_id = source;
  p.packet = MakePacket(proxy);
  return p;
}

TEST(MasterPassivity, OnlyTheRenderedSourceIsCreditedAndTheDampingStaysBounded) {
  ChannelPassivityParams params;
  params.controller.max_damping = 5.0;  // N s/m.
  params.controller.cut_force = false;  // Keep the debt visible.
  MasterPassivityState master;
  EnergyLink proxy;
  MasterPassivityInput in;
  in.velocity = Vec3(0.1, 0.0, 0.0);
  in.dt = 1e-3;
  // The handshake with proxy A (zero force meanwhile).
  for (int i = 0; i < 4; ++i) {
    const SourcedPacket p = ProxyPacket(kProxyA, proxy);
    in.packets = &p;
    in.packet_count = 1;
    in.source_id = kProxyA;
    const MasterPassivityOutput out = StepMasterPassivity(params, master, in);
    ReceivePacket(proxy, out.packet);
  }
  ASSERT_EQ(master.link.epoch, proxy.epoch);
  ASSERT_NE(proxy.epoch, 0u);
  // The proxy took 1 mJ in at its port; a foreign source claims 1 kJ in the same epoch.
  proxy.own.in = 1e-3;
  std::array<SourcedPacket, 2> packets = {ProxyPacket(kProxyB, proxy), ProxyPacket(kProxyA, proxy)};
  packets[0].packet.energy_in = 1e3;
  in.packets = packets.data();
  in.packet_count = packets.size();
  // A force pushing the device along v: it would output T f.v = 1e-3 * 2 * 0.1 = 0.2 mJ a cycle.
  in.force = Vec3(2.0, 0.0, 0.0);
  double output = 0.0;
  for (int i = 0; i < 20; ++i) {
    const MasterPassivityOutput out = StepMasterPassivity(params, master, in);
    ASSERT_TRUE(out.port.valid);
    EXPECT_LE(out.port.damping, params.controller.max_damping);
    output += in.dt * out.port.force.dot(in.velocity);
  }
  // Credited: proxy A's 1 mJ only (B's claim ignored). The first 5 cycles are free (1 mJ), then
  // the damping at its bound takes 5 * 0.1 = 0.5 N of the 2 N: 0.15 mJ a cycle more.
  EXPECT_DOUBLE_EQ(master.link.peer_in, 1e-3);
  EXPECT_GT(master.active_steps, 0u);
  EXPECT_NEAR(output, 1e-3 + 15 * 1e-3 * 1.5 * 0.1, 1e-9);
  EXPECT_LT(Budget(master.link), 0.0);  // The debt is kept.
  // NaN energies: rejected and counted, the budget unchanged.
  const double budget = Budget(master.link);
  packets[1].packet.energy_in = kNaN;
  in.force = Vec3::Zero();
  in.velocity = Vec3::Zero();  // Nothing flows, so the budget can only change by a credit.
  StepMasterPassivity(params, master, in);
  EXPECT_EQ(master.link.rejected_invalid, 1u);
  EXPECT_DOUBLE_EQ(Budget(master.link), budget);
  // No command (MasterSafety's zero force) while moving with a debt: exactly zero, no damping.
  in.velocity = Vec3(0.1, 0.0, 0.0);
  in.packet_count = 0;
  const MasterPassivityOutput idle = StepMasterPassivity(params, master, in);
  EXPECT_TRUE(idle.port.valid);
  EXPECT_EQ(idle.port.force, Vec3::Zero());
  EXPECT_EQ(idle.port.damping, 0.0);
  EXPECT_DOUBLE_EQ(Budget(master.link), budget);
  // The next command's damping clears the debt: with f = 0.1 N along v, alpha takes it all.
  in.force = Vec3(1e-3, 0.0, 0.0);
  const MasterPassivityOutput next = StepMasterPassivity(params, master, in);
  EXPECT_GT(next.port.damping, 0.0);
  EXPECT_GT(Budget(master.link), budget);
}

TEST(MasterPassivity, ANewSourceStartsAnEpochWithNoBudget) {
  ChannelPassivityParams params;
  MasterPassivityState master;
  EnergyLink proxy;
  MasterPassivityInput in;
  in.dt = 1e-3;
  in.source_id = kProxyA;
  for (int i = 0; i < 4; ++i) {
    const SourcedPacket p = ProxyPacket(kProxyA, proxy);
    in.packets = &p;
    in.packet_count = 1;
    ReceivePacket(proxy, StepMasterPassivity(params, master, in).packet);
  }
  proxy.own.in = 0.5;
  const SourcedPacket rich = ProxyPacket(kProxyA, proxy);
  in.packets = &rich;
  StepMasterPassivity(params, master, in);
  ASSERT_GE(Budget(master.link), 0.5);
  const std::uint32_t old_epoch = master.link.epoch;
  // Proxy B is adopted by MasterSafety: A's budget must not carry over, even if A's packets of
  // the old epoch are still in flight.
  in.source_id = kProxyB;
  const MasterPassivityOutput out = StepMasterPassivity(params, master, in);
  EXPECT_GT(master.link.epoch, old_epoch);
  EXPECT_LE(Budget(master.link), 0.0 + 1e-15);
  EXPECT_EQ(out.packet.epoch, master.link.epoch);
  // Zero velocity with a force: nothing flows, nothing is booked, no damping.
  in.force = Vec3(1.0, 0.0, 0.0);
  in.packet_count = 0;
  const MasterPassivityOutput still = StepMasterPassivity(params, master, in);
  EXPECT_EQ(still.port.damping, 0.0);
  EXPECT_EQ(still.port.force, in.force);
}

// ---- The proxy's side, inside ProxySupervisor ---------------------------------------------

ProxyMasterSample MasterAt(std::uint64_t seq, const Vec3& x, const EnergyLink& master) {
  ProxyMasterSample m;
  m.source_id = 0x77u;
  m.seq = seq;
  m.stamp_ns = static_cast<std::int64_t>(seq) * 1'000'000;
  m.arrival_ns = m.stamp_ns + 100'000;
  m.position = x;
  m.energy = MakePacket(master);
  return m;
}

TEST(ProxyPassivity, TheMastersStepIntoTheSpringWaitsForItsEnergyAndTheDriftIsFelt) {
  ProxySupervisorParams params;
  params.engine.coupling.stiffness = 100.0;
  params.passivity.controller.reserve_fraction = 0.0;  // Exact bookkeeping.
  params.passivity.controller.proxy_damping_share = 0.0;
  params.passivity.controller.drift_gain = 0.0;
  const GuidanceField field(LineSegment(Vec3(-1, 0, 0), Vec3(1, 0, 0)), ConstantSpeed{0.05},
                            GuidanceParams{});
  const FixtureSelection passive{FixtureKind::kPassive, false};
  ProxySupervisorState proxy;
  EnergyLink master;  // The master's link, driven by hand here.
  std::uint64_t seq = 0;
  Vec3 x = Vec3::Zero();
  auto cycle = [&](const Vec3& position) {
    AcceptMasterSample(proxy, MasterAt(++seq, position, master));
    const ProxySupervisorOutput out =
        StepProxySupervisor(params, field, passive, proxy, proxy.pending_sample.arrival_ns);
    ReceivePacket(master, out.energy);
    return out;
  };
  for (int i = 0; i < 4; ++i) cycle(x);  // Handshake at rest.
  ASSERT_EQ(master.epoch, proxy.energy.epoch);
  // The master moves 1 mm a cycle along x; the proxy lags (admittance), so the spring pulls
  // x_r back and each step costs energy the master has not sent: x_r stops.
  double out_energy = 0.0;
  for (int i = 0; i < 50; ++i) {
    x.x() += 1e-3;
    const Vec3 before = proxy.port.position;
    const Vec3 f = proxy.port_force;
    const ProxySupervisorOutput out = cycle(x);
    out_energy += -f.dot(proxy.port.position - before);
    EXPECT_LE(out_energy, master.own.in + 1e-12);  // Never more than the master's (zero) input.
    // The force sent includes the drift: f_cm - K (x_md - x_r).
    EXPECT_TRUE(out.force_on_master.isApprox(
        proxy.last_output.force_on_master - 100.0 * (x - proxy.port.position), 1e-9));
  }
  EXPECT_GT(proxy.port_output.drift, 1e-3);
  EXPECT_TRUE(proxy.port_output.active);
  EXPECT_LT(proxy.port_output.kept, 1.0);
  // The master's port takes energy in (the operator pushed against that force): the proxy now
  // follows, spending no more than it received.
  master.own.in = 1.0;
  cycle(x);
  const Vec3 held = proxy.port.position;
  for (int i = 0; i < 20; ++i) {
    x.x() += 1e-3;
    cycle(x);
    EXPECT_FALSE(proxy.port_output.active);
  }
  EXPECT_NEAR(proxy.port.position.x() - held.x(), 0.02, 1e-12);  // Every step taken.
  EXPECT_LE(proxy.energy.own.out, 1.0 + 1e-12);
  // A re-initialisation (master lost, back): a new epoch, the old budget gone.
  const std::uint32_t epoch = proxy.energy.epoch;
  seq += 200;  // 200 ms of silence.
  cycle(x);
  EXPECT_GT(proxy.energy.epoch, epoch);
  EXPECT_LE(Budget(proxy.energy), 1e-15);
  EXPECT_EQ(proxy.port.position, x);
}

TEST(ProxyPassivity, TheProxysDampingCreditIsAShareOfWhatTheProxyDissipatesNeverMore) {
  // The scene above with the credit on: the proxy's admittance port may now output, beyond the
  // master's input, at most proxy_damping_share of B_p |v_p|^2 T per step (no slave: the
  // master channel gets the whole share), which is below what the proxy's damper dissipates
  // (B_p = 1 / k + b; the law's exact step dissipates at least B_p |dx|^2 / T).
  ProxySupervisorParams params;
  params.engine.coupling.stiffness = 100.0;
  params.passivity.controller.reserve_fraction = 0.0;
  params.passivity.controller.drift_gain = 0.0;
  const double share = params.passivity.controller.proxy_damping_share;
  ASSERT_GT(share, 0.0);
  const GuidanceField field(LineSegment(Vec3(-1, 0, 0), Vec3(1, 0, 0)), ConstantSpeed{0.05},
                            GuidanceParams{});
  const FixtureSelection freehand{FixtureKind::kFreehand, false};
  const double damping = 1.0 / params.engine.admittance.velocity_scale +
                         params.engine.coupling.damping;  // B_p of the freehand law, N s/m.
  ProxySupervisorState proxy;
  EnergyLink master;
  std::uint64_t seq = 0;
  Vec3 x = Vec3::Zero();
  auto cycle = [&](const Vec3& position) {
    AcceptMasterSample(proxy, MasterAt(++seq, position, master));
    StepProxySupervisor(params, field, freehand, proxy, proxy.pending_sample.arrival_ns);
    ReceivePacket(master, MakePacket(proxy.energy));
  };
  for (int i = 0; i < 4; ++i) cycle(x);
  ASSERT_EQ(master.epoch, proxy.energy.epoch);
  // 10 nJ from the master start the proxy: from rest the credit is zero and the first step's
  // sampled-spring share (K |dx|^2 / 2 = 0.5 nJ) has to be paid (docs/passivity.md).
  const double seed = 1e-8;
  master.own.in = seed;
  double out_energy = 0.0, allowed = 0.0, dissipated = 0.0;
  for (int i = 0; i < 200; ++i) {
    x.x() += 1e-4;  // 0.1 m/s.
    const Vec3 before = proxy.port.position;
    const Vec3 f = proxy.port_force;
    const double v2 = proxy.engine.proxy_velocity.squaredNorm();
    EXPECT_TRUE(proxy.proxy_damping == 0.0 || std::abs(proxy.proxy_damping - damping) < 1e-9)
        << proxy.proxy_damping;
    allowed += share * proxy.proxy_damping * v2 * 1e-3;
    dissipated += damping * v2 * 1e-3;
    cycle(x);
    // The held force's work and the sampled spring's share (AdmittancePortInput::port_stiffness).
    const Vec3 dx = proxy.port.position - before;
    out_energy += -f.dot(dx) + 0.5 * params.engine.coupling.stiffness * dx.squaredNorm();
    EXPECT_LE(out_energy, master.own.in + allowed + 1e-12);
  }
  EXPECT_LT(allowed, dissipated);
  EXPECT_EQ(master.own.in, seed);
  // Spent from the credit beyond the master's seed. Slowly: the proxy starts only as fast as the
  // credit, which grows with |v_p|^2 T, pays for the spring's share, which grows with |dx|^2.
  EXPECT_GT(out_energy, 1.5 * seed);
  RecordProperty("credit_spent_J", std::to_string(out_energy));
  RecordProperty("credit_allowed_J", std::to_string(allowed));
}

TEST(ProxyPassivity, TheCreditIsSplitBetweenTheChannelsAndTheSlavePortsDampingIsHalfTheProxys) {
  PassivityParams p;
  p.proxy_damping_share = 0.4;
  EXPECT_DOUBLE_EQ(ProxyPortCreditDamping(p, 20.0, 0), 8.0);  // The master channel alone.
  EXPECT_DOUBLE_EQ(ProxyPortCreditDamping(p, 20.0, 3), 2.0);  // Four channels.
  EXPECT_EQ(ProxyPortCreditDamping(p, 0.0, 1), 0.0);          // Eq. 13: no proxy.
  EXPECT_EQ(ProxyPortCreditDamping(p, kNaN, 1), 0.0);
  EXPECT_EQ(ProxyPortCreditDamping(p, std::numeric_limits<double>::infinity(), 1), 0.0);
  p.max_damping = 20.0;
  EXPECT_EQ(ProxySlavePortParams(p, 1.35).max_damping, 0.675);
  EXPECT_EQ(ProxySlavePortParams(p, 100.0).max_damping, 20.0);  // The device's limit stays.
  EXPECT_EQ(ProxySlavePortParams(p, 0.0).max_damping, 20.0);
  EXPECT_EQ(ProxySlavePortParams(p, kNaN).max_damping, 20.0);
}

TEST(ProxyPassivity, TheDampingOnASlavesForceStaysBelowHalfTheProxysOwnDamping) {
  // k_sv = 1: the freehand proxy is a damper of B_p = 1/k + b = 1.35 N s/m, far below the
  // device's 20 N s/m. A slave pulls the moving proxy along its motion with no budget to pay
  // for it: its port must damp, by at most B_p / 2.
  ProxySupervisorParams params;
  params.engine.coupling.stiffness = 100.0;
  params.engine.admittance.velocity_scale = 1.0;
  params.master_timeout = 0.05;
  params.slave_timeout = 0.05;
  const double proxy_damping = 1.0 / 1.0 + params.engine.coupling.damping;
  ASSERT_LT(0.5 * proxy_damping, params.passivity.controller.max_damping);
  const GuidanceField field(LineSegment(Vec3(-1, 0, 0), Vec3(1, 0, 0)), ConstantSpeed{0.05},
                            GuidanceParams{});
  const FixtureSelection freehand{FixtureKind::kFreehand, false};
  ProxySupervisorState proxy;
  EnergyLink master;
  Vec3 x = Vec3::Zero();
  int active = 0;
  double most = 0.0;
  for (std::uint64_t seq = 1; seq <= 200; ++seq) {
    ProxySlaveSample slave;
    slave.slave_id = 1;
    slave.source_id = 0x55u;
    slave.arrival_ns = static_cast<std::int64_t>(seq) * 1'000'000;
    slave.force_on_proxy = Vec3(0.5, 0.0, 0.0);  // N, along the motion.
    AcceptSlaveSample(params, proxy, slave);
    x.x() += 1e-4;  // 0.1 m/s.
    AcceptMasterSample(proxy, MasterAt(seq, x, master));
    StepProxySupervisor(params, field, freehand, proxy, proxy.pending_sample.arrival_ns);
    ReceivePacket(master, MakePacket(proxy.energy));
    const ImpedancePortOutput& port = proxy.slaves[0].port;
    if (port.active) ++active;
    most = std::max(most, port.damping);
  }
  EXPECT_NEAR(proxy.proxy_damping, proxy_damping, 1e-12);
  EXPECT_GT(active, 100);
  // Reached, never above (unbounded, the step would have asked ~4.7 N s/m here). What the
  // damping cannot remove is cut from the force (cut_force); that alternates with the step's
  // velocity in a 3-step cycle here, the spring drawing back a proxy the unpaid pull had put
  // ahead of the master (docs/passivity.md).
  EXPECT_NEAR(most, 0.5 * proxy_damping, 1e-12);
}

TEST(ProxyPassivity, DisabledTheCopyIsTheMastersPosition) {
  ProxySupervisorParams params;
  params.passivity.controller.enabled = false;
  const GuidanceField field(LineSegment(Vec3(-1, 0, 0), Vec3(1, 0, 0)), ConstantSpeed{0.05},
                            GuidanceParams{});
  ProxySupervisorState proxy;
  EnergyLink master;
  Vec3 x = Vec3::Zero();
  for (std::uint64_t seq = 1; seq < 100; ++seq) {
    x.x() += 1e-3;
    AcceptMasterSample(proxy, MasterAt(seq, x, master));
    StepProxySupervisor(params, field, FixtureSelection{FixtureKind::kPassive, false}, proxy,
                        proxy.pending_sample.arrival_ns);
    ASSERT_EQ(proxy.port.position, x);
  }
  EXPECT_GT(proxy.energy.own.out, 0.0);  // The observer still runs.
}

}  // namespace
}  // namespace teleop::core
