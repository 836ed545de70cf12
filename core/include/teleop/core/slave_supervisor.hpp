#pragma once
// What a slave decides each cycle (issues 10 and 11), as a Params / State / Step: which proxy it
// follows, when that proxy is lost, clutch, run-time motion scale, and how the force on the proxy
// comes back after a hold. It calls StepSlaveChannel (section IV.A); the caller steps the plant.
// slave_node runs it between take and write; tests run it without DDS (docs/slave.md, "Slave
// rules" in docs/safety.md). Nothing here allocates, logs or blocks.
//
// Rules (each has a unit test in tests/core/slave_supervisor_test.cpp):
//  1. Lock: the first proxy source heard is followed; samples of any other source are ignored
//     and counted (`foreign`) while the locked one was heard within `proxy_timeout`. A source
//     silent for longer is released, and the next source heard (the same one or a restarted
//     proxy) is adopted.
//  2. Order: a sample of the locked source whose seq is not above the last accepted one is
//     ignored (`out_of_order`); one that jumps further ahead than the proxy can count in the time
//     since the last accepted sample is ignored too (`seq_jumps`), so one spoofed seq cannot lock
//     the live stream out. Of several new samples in one step only the newest counts: after a
//     stall the channel resumes from the newest sample, a backlog is not replayed.
//  3. Liveness: no tracking sample of the locked source for `proxy_timeout`, a sample saying the
//     proxy does not track a master, or no locked source at all: proxy lost, the target is held
//     and no force goes to the proxy. A re-adopted source is held one more step, so the channel
//     re-takes its anchor at the new proxy position instead of jumping there; so is a gap of
//     more than `proxy_timeout` between two accepted tracking samples that no step saw as a loss
//     (this slave itself stalled), which also counts as a loss.
//  4. Non-finite positions, or beyond kMaxProxyPosition, are rejected (`non_finite`) before any
//     other rule looks at them.
//  5. Scale commands (TakeScaleCommand): for this slave (or 0: every slave), newer revision than
//     the last one seen, finite factors > 0; the channel takes the new scale with a new anchor.
//  6. Force ramp: after any hold (clutch, loss, adoption, start) the force on the proxy returns
//     as ramp x force, ramp rising linearly from 0 to 1 over `force_ramp`; never a step.
//  7. Age: with the proxy's estimate of this slave's clock (carried in the proxy states, one slave
//     per state in turn), a sample of that proxy surely older than `proxy_timeout` in the slave's
//     clock (the lower bound of its age above it), or surely more than that in the future, is
//     ignored (`stale`): it does not show the proxy alive within the timeout. Before an estimate
//     exists the age is not judged (arrival times guard liveness).
//  8. Passivity of the proxy-slave channel (docs/passivity.md): the slave's side is an
//     admittance port (StepAdmittancePort): its copy x_r of the proxy position, not the proxy
//     position itself, goes to the channel; the proxy's step along the force on x_r is shrunk
//     when the budget (the proxy's E_in received minus this port's E_out) is spent, and drift is
//     compensated from surplus only; the sampled spring's share (ChannelPortStiffness) is part of
//     a step's cost. The force sent to the proxy is the one at x_md (the drift is felt there,
//     through force_scale K_2 S per axis, at most drift_stiffness_limit). Each time the channel
//     leaves a hold x_r restarts on the proxy; after a clutch release, a loss or a re-adoption a
//     new energy epoch is proposed too (the first follow proposes none: the proxy proposes on this
//     slave's first packet, epoch 0). Energy packets are taken only from accepted samples of the
//     locked proxy that address this slave's process.

#include <teleop/core/clock_sync.hpp>
#include <teleop/core/passivity.hpp>
#include <teleop/core/slave.hpp>
#include <teleop/core/types.hpp>

#include <cstdint>

namespace teleop::core {

/// A proxy sample with a position component beyond this (m) is implausible for any tool: rejected
/// like a non-finite one (finite values near 1e308 overflowed the admittance port to NaN), as the
/// proxy rejects masters beyond kMaxMasterPosition.
constexpr double kMaxProxyPosition = 1e3;

/// One proxy state as the slave receives it (converted from the wire at the node's edge).
struct ProxySample {
  Vec3 position = Vec3::Zero();  ///< x_p, m.
  std::uint64_t seq = 0;         ///< The proxy's sequence number (rises by one per step).
  std::int64_t stamp_ns = 0;     ///< The proxy's stamp, ns, in the proxy's clock (rule 7).
  std::uint32_t source_id = 0;   ///< Random per proxy process.
  bool tracking = false;         ///< The proxy tracks a master (ProxyStatus::kTracking).
  bool clutch = false;           ///< Clutch button of the master sample the proxy stepped on.
  std::int64_t arrival_ns = 0;   ///< When the slave received it, on the slave's clock, ns.
  /// The proxy's estimate of slave clock_slave_id's clock (process clock_source): that clock minus
  /// the proxy's, at stamp_ns. Taken when it is about this slave (rule 7).
  ClockEstimate clock;
  std::uint32_t clock_slave_id = 0;
  std::uint32_t clock_source = 0;
  /// The proxy's energy packet of its channel with slave energy_slave_id (process
  /// energy_source), slaves in turn; taken when it is about this slave (rule 8).
  EnergyPacket energy;
  std::uint32_t energy_slave_id = 0;
  std::uint32_t energy_source = 0;
};

/// An estimate received is used for this long after its arrival, s (the proxy sends one per
/// slave every few ms); its uncertainty grows by kSlaveClockDriftRate meanwhile.
constexpr double kSlaveClockHold = 1.0;
constexpr double kSlaveClockDriftRate = 1e-4;  ///< s/s.

/// A run-time motion scale command (SlaveCommand on the wire).
struct ScaleCommand {
  std::uint64_t revision = 0;  ///< Newer revisions replace older ones.
  std::uint32_t slave_id = 0;  ///< Addressed slave id; 0: every slave.
  Vec3 scale = Vec3::Ones();   ///< New motion scale S per axis, finite and > 0.
};

enum class ScaleCommandVerdict : std::uint8_t {
  kAccepted = 0,         ///< Taken: the channel re-anchors with it when it next follows.
  kNotForThisSlave = 1,  ///< Addressed to another slave id: ignored, not counted.
  kOld = 2,              ///< Revision not newer than the last one seen: ignored, not counted.
  kBadScale = 3,         ///< A factor not finite or <= 0: rejected and counted.
};

/// Same codes as dds::SlaveStatus.
enum class SlaveMode : std::uint8_t {
  kWaitingForProxy = 0,  ///< No tracking proxy sample yet: holding the initial position.
  kFollowing = 1,
  kProxyLost = 2,  ///< Holding the target, no force to the proxy.
  kClutched = 3,   ///< Holding the target, no force to the proxy.
};

struct SlaveSupervisorParams {
  SlaveChannelParams channel;   ///< tremor.sample_rate must be the loop rate.
  std::uint32_t slave_id = 1;   ///< This slave's `slaves[].id`, >= 1.
  double proxy_timeout = 0.05;  ///< s (slave.proxy_timeout_ms): loss and release of the lock.
  double force_ramp = 0.03;     ///< s: time of the force ramp after a hold; 0: no ramp.
  /// Fastest rate at which a proxy's seq can rise, Hz (twice the highest loop rate accepted).
  double max_seq_rate = 20000.0;
  /// Seq advance accepted on top of max_seq_rate x elapsed time (bursts of delivery).
  std::uint64_t seq_jump_margin = 64;
  /// The slave's side of its channel with the proxy (config section `passivity`; rule 8).
  ChannelPassivityParams passivity;
  /// Stiffest drift spring felt at the proxy, N/m per axis (rule 8): the nodes take
  /// min(K_r, 0.3 b / (n T)) (config::SlaveSupervisorParamsFor). The drift force reaches the
  /// massless proxy a period or more after the step that made it; with force_scale K_2 S (900 N/m
  /// for S = 3) the three-slave push at 5 ms periods swayed by 1.3 m (docs/passivity.md). > 0.
  double drift_stiffness_limit = 100.0;
  ProblemList Validate() const;
};

/// Counters since start (reported by the node, never reset).
struct SlaveSupervisorCounters {
  std::uint64_t cycles = 0;
  std::uint64_t non_finite = 0;    ///< Proxy samples with a non-finite or implausible position.
  std::uint64_t foreign = 0;       ///< Samples of another source while the lock was alive.
  std::uint64_t out_of_order = 0;  ///< Samples of the locked source, seq not above the last.
  std::uint64_t seq_jumps = 0;     ///< Samples of the locked source, seq implausibly far ahead.
  std::uint64_t adoptions = 0;     ///< Sources locked to (the first one included).
  std::uint64_t proxy_losses = 0;  ///< Transitions into proxy lost.
  std::uint64_t position_limited = 0, speed_limited = 0, force_limited = 0;  ///< Cycles.
  std::uint64_t commands_accepted = 0, commands_rejected = 0;
  std::uint64_t stale = 0;  ///< Samples of the locked source older than proxy_timeout (rule 7).
};

struct SlaveSupervisorState {
  SlaveChannelState channel;
  Vec3 scale = Vec3::Ones();  ///< Motion scale in use, per axis (set from params at Reset).
  bool locked = false;        ///< A source is locked.
  std::uint32_t source_id = 0;
  std::uint64_t last_seq = 0;         ///< Last accepted seq of the locked source.
  std::int64_t last_heard_ns = 0;     ///< Arrival of the last accepted sample, ns.
  std::int64_t last_tracking_ns = 0;  ///< Arrival of the last accepted tracking sample, ns.
  bool had_proxy = false;             ///< A tracking sample was accepted at least once.
  bool tracking = false;              ///< The last accepted sample said tracking.
  bool clutch = false;                ///< Clutch of the last accepted tracking sample.
  bool hold_once = false;             ///< A source was re-adopted: hold this step.
  bool was_lost = false;
  Vec3 proxy_position = Vec3::Zero();  ///< Of the last accepted tracking sample, m.
  std::uint64_t proxy_seq = 0;         ///< Of the last accepted sample (any status), 0: none.
  double ramp = 0.0;                   ///< Force ramp factor in [0, 1].
  std::uint64_t command_revision = 0;  ///< Last scale command revision seen.
  SlaveSupervisorCounters counters;
  /// This slave's source_id (SlaveState.source_id), set by the caller after Reset: an estimate
  /// is taken only when it is about this process.
  std::uint32_t own_source = 0;
  ClockEstimate proxy_clock;             ///< Proxy's clock minus this slave's (inverted estimate).
  std::uint32_t proxy_clock_source = 0;  ///< The proxy process that sent it.
  std::int64_t proxy_clock_arrival_ns = 0;
  /// The last accepted sample of the locked source: its stamp (proxy's clock) and arrival
  /// (slave's clock), echoed in SlaveState for the proxy's clock estimate; 0: none.
  std::int64_t echo_stamp_ns = 0;
  std::int64_t echo_arrival_ns = 0;
  // Time-domain passivity of the proxy-slave channel (rule 8, docs/passivity.md).
  EnergyLink energy;                 ///< This slave's port: its energies, the proxy's received.
  AdmittancePortState port;          ///< x_r, the controlled copy of the proxy position.
  AdmittancePortOutput port_output;  ///< Of the last step (zero while holding).
  Vec3 port_force = Vec3::Zero();    ///< The force on x_r of the last step (force_on_proxy), N.
  bool port_holding = true;          ///< The channel held at the last step.
  InstabilityMonitorState monitor;
  double withheld_energy = 0.0;  ///< J of the proxy's steps not passed on, since start.
  std::uint64_t port_steps = 0, port_active_steps = 0;
};

/// Start state: the motion scale of the configuration, nothing heard.
void ResetSlaveSupervisor(const SlaveSupervisorParams& params,
                          SlaveSupervisorState& state) noexcept;

struct SlaveSupervisorInput {
  const ProxySample* samples = nullptr;  ///< Samples received since the last step, any order.
  int sample_count = 0;
  Vec3 slave_position = Vec3::Zero();  ///< x_s, m.
  Vec3 slave_velocity = Vec3::Zero();  ///< m/s.
  std::int64_t now_ns = 0;             ///< The slave's clock at this step, ns.
  double dt = 0.001;                   ///< s, the loop period.
};

struct SlaveSupervisorOutput {
  SlaveChannelOutput channel;  ///< force_on_proxy already multiplied by the ramp.
  SlaveMode mode = SlaveMode::kWaitingForProxy;
  bool non_finite_input = false;   ///< A sample of this step was rejected as non-finite.
  bool ignored_input = false;      ///< A sample of this step was foreign, out of order or a jump.
  std::uint64_t proxy_seq = 0;     ///< Last accepted proxy seq (any status), 0: none yet.
  std::uint32_t proxy_source = 0;  ///< Locked source id, 0: none.
  Vec3 scale = Vec3::Ones();       ///< Motion scale in use.
  double ramp = 0.0;               ///< Force ramp factor applied, [0, 1].
  /// The estimate in use at now (proxy's clock minus this slave's), invalid: none (SlaveState).
  ClockEstimate clock;
  std::int64_t proxy_stamp_ns = 0;    ///< Echo for the proxy (SlaveState.proxy_stamp_ns), t1.
  std::int64_t proxy_receive_ns = 0;  ///< Its arrival here (SlaveState.proxy_receive_ns), t2.
  /// Rule 8: the slave's energy packet (send with SlaveState) and the port's step.
  EnergyPacket energy;
  AdmittancePortOutput passivity;  ///< Of this step; valid = false while holding.
  bool passivity_alarm = false;
};

/// One cycle: take the samples (rules 1-4), decide the mode, step the admittance port (rule 8),
/// the channel, ramp the force (rule 6), count. Frames: world, like the channel.
/// out.channel.force_on_proxy is the force to send: the ramped -force_scale f_slave minus
/// force_scale K_2 S (x_md - x_r) (the force at the proxy's position as received, rule 8),
/// limited in norm to force_scale max_force.
SlaveSupervisorOutput StepSlaveSupervisor(const SlaveSupervisorParams& params,
                                          const TremorFilterDesign& filter,
                                          SlaveSupervisorState& state,
                                          const SlaveSupervisorInput& input) noexcept;

/// True when every factor of `scale` is finite and > 0 (MotionScalingParams' rule).
bool IsValidMotionScale(const Vec3& scale) noexcept;

/// Rule 5: takes a scale command into the state (used from the next step on).
ScaleCommandVerdict TakeScaleCommand(const SlaveSupervisorParams& params,
                                     SlaveSupervisorState& state,
                                     const ScaleCommand& command) noexcept;

}  // namespace teleop::core
