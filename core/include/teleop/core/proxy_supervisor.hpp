#pragma once
// What the proxy decides around the engine (docs/safety.md, "Proxy rules"): which master it
// follows, when that master is lost or re-appears, which slave samples count, and the sum of the
// live slaves' forces; then one core::StepEngine per master sample. Params / State / Step, pure:
// no DDS, no clock (times are arguments), no allocation, no I/O. The proxy node and the lockstep
// simulator run this same code.
//
// One cycle: AcceptMasterSample for every master sample taken since the last cycle, in arrival
// order; AcceptSlaveSample for every slave sample likewise; then StepProxySupervisor once. Only the
// newest acceptable master sample of a cycle is stepped (a backlog after a stall is dropped, not
// replayed).

#include <teleop/core/clock_sync.hpp>
#include <teleop/core/engine.hpp>
#include <teleop/core/passivity.hpp>

#include <array>
#include <cstdint>

namespace teleop::core {

/// Slots of the slave table (one per slave id).
constexpr int kProxySlaveCapacity = 16;
/// A master sample with a position component beyond this (m) or a velocity component beyond
/// kMaxMasterSpeed (m/s) is implausible for any device: rejected like a non-finite one (finite
/// values near 1e300 overflowed the engine to NaN).
constexpr double kMaxMasterPosition = 1e3;
constexpr double kMaxMasterSpeed = 1e3;
/// A slave force component beyond this (N) is rejected like a non-finite one.
constexpr double kMaxSlaveForce = 1e3;

/// One master sample as the proxy received it.
struct ProxyMasterSample {
  Vec3 position = Vec3::Zero();  ///< x_m, m.
  Vec3 velocity = Vec3::Zero();  ///< xdot_m, m/s.
  std::uint64_t seq = 0;         ///< Master's sequence number (+1 per sample of a source).
  std::int64_t stamp_ns = 0;     ///< Master's source time, ns, in the master's clock.
  std::uint32_t source_id = 0;   ///< Random per master process.
  std::uint32_t buttons = 0;     ///< Bit 0: clutch.
  std::int64_t arrival_ns = 0;   ///< When the proxy took it, ns, in the proxy's clock.
  EnergyPacket energy;           ///< The master's energy packet (time-domain passivity).
  /// The master's estimate of its command source's clock (that clock minus the master's), at
  /// stamp_ns; it is about this proxy when clock_source is ProxySupervisorState::own_source.
  ClockEstimate clock;
  std::uint32_t clock_source = 0;
};

/// One slave sample as the proxy received it.
struct ProxySlaveSample {
  std::uint32_t slave_id = 0;          ///< `slaves[].id`.
  std::uint32_t source_id = 0;         ///< Random per slave process.
  Vec3 force_on_proxy = Vec3::Zero();  ///< -force_scale f_slave, N.
  std::int64_t arrival_ns = 0;         ///< When the proxy received it, ns, proxy's clock (t4).
  std::int64_t stamp_ns = 0;           ///< The slave's send stamp, slave's clock, ns (t3).
  /// The proxy state the slave echoes: its stamp (proxy's clock, t1) and when the slave received
  /// it (slave's clock, t2), ns; 0: none yet.
  std::int64_t proxy_stamp_ns = 0;
  std::int64_t proxy_receive_ns = 0;
  /// The proxy the slave follows: the echo counts only when it is this proxy (own_source).
  std::uint32_t proxy_source_id = 0;
  /// The slave's energy packet of its channel with the proxy it follows (credited only when that
  /// is this proxy, like the echo; docs/passivity.md).
  EnergyPacket energy;
};

struct ProxySupervisorParams {
  EngineParams engine;
  /// No sample of the followed master for this long (arrival), or a gap this long between the
  /// stamps of two of its samples: the master is lost; its next sample re-initialises the proxy at
  /// its position. Another source is adopted only after the followed one was silent this long. s.
  double master_timeout = 0.05;
  /// A slave silent for this long leaves the sum; another process with its id is adopted. s.
  double slave_timeout = 0.05;
  /// dt of the first step after a (re)initialisation: the master's nominal period, s.
  double nominal_dt = 0.001;
  /// The proxy's side of the master-proxy channel (docs/passivity.md): the admittance-type
  /// controller between the master's position and the engine, and its instability monitor. The
  /// same parameters serve the proxy's side of each proxy-slave channel: an impedance-type port
  /// per slave on its force at the proxy's velocity (device_damping not credited there).
  ChannelPassivityParams passivity;
  /// The estimators of each slave's clock offset (four timestamps per slave sample).
  ClockSyncParams clock;
  ProblemList Validate() const;
};

/// Numeric codes are those of the wire (dds::ProxyStatus).
enum class ProxyTracking : std::uint8_t {
  kWaitingForMaster = 0,
  kTracking = 1,    ///< Stepping the engine on the followed master's samples.
  kMasterLost = 2,  ///< The followed master is silent: no commands.
};

/// One slot of the slave table.
struct ProxySlaveSlot {
  std::uint32_t slave_id = 0;
  std::uint32_t source_id = 0;         ///< Process currently owning the id.
  std::int64_t arrival_ns = 0;         ///< Its last accepted sample, ns.
  Vec3 force_on_proxy = Vec3::Zero();  ///< N.
  bool live = false;                   ///< Heard within slave_timeout at the last step.
  ClockSyncState clock;                ///< Of the owning process's clock (reset with the owner).
  /// The proxy's port of this slave's channel (docs/passivity.md): its energies, the slave's
  /// received; a new owner starts a new epoch (nothing of the old process carries over).
  EnergyLink energy;
  ImpedancePortOutput port;  ///< Of the last engine step (invalid: not live, nothing booked).
  double dissipated = 0.0;   ///< J taken out by this port's controller since start.
  std::uint64_t port_steps = 0, port_active_steps = 0;
};

struct ProxySupervisorState {
  EngineState engine;
  /// This proxy's source_id (ForceCommand.source_id): the master's clock estimate counts when it
  /// is about this source. Set by the caller; 0 matches an estimate about source 0 only.
  std::uint32_t own_source = 0;
  ProxyTracking tracking = ProxyTracking::kWaitingForMaster;

  // The followed master (source_id 0: none yet).
  std::uint32_t master_source = 0;
  std::uint64_t master_seq = 0;        ///< Last stepped sample.
  std::int64_t master_stamp_ns = 0;    ///< Its stamp.
  std::int64_t master_arrival_ns = 0;  ///< Its arrival.
  std::uint32_t master_buttons = 0;    ///< Of the last stepped sample; 0 once lost.
  /// The newest acceptable sample of this cycle, not stepped yet.
  bool pending = false;
  ProxyMasterSample pending_sample;

  // Another source on the master topic while the followed one is alive (ignored).
  std::uint32_t second_master_source = 0;     ///< The last one heard (0: none ever).
  std::int64_t second_master_arrival_ns = 0;  ///< Its last sample, ns.
  bool second_master = false;  ///< One was heard within master_timeout (as of the last step).

  // Slaves.
  std::array<ProxySlaveSlot, kProxySlaveCapacity> slaves{};
  int slaves_used = 0;
  /// Sum of the live slaves' force_on_proxy as received, N (the engine gets the sum of each
  /// slave's impedance port output, slave_force_rendered).
  Vec3 slave_force = Vec3::Zero();
  Vec3 slave_force_rendered = Vec3::Zero();  ///< Of the last engine step, N.
  InstabilityMonitorState slave_monitor;     ///< Of the slave channels' ports, together.
  std::uint8_t slaves_active = 0;            ///< Heard within slave_timeout.
  std::uint8_t slaves_lost = 0;              ///< Heard before, silent longer.

  // Time-domain passivity of the master channel (docs/passivity.md).
  EnergyLink energy;                 ///< The proxy's port: its energies, the master's received.
  AdmittancePortState port;          ///< x_r, the controlled copy of the master's position.
  AdmittancePortOutput port_output;  ///< Of the last step.
  Vec3 port_force = Vec3::Zero();    ///< f_cm of the last step (the force on x_r), N.
  InstabilityMonitorState monitor;
  double withheld_energy = 0.0;  ///< J of master steps not passed on, since start.
  /// B_p of the last engine step, N s/m (EngineOutput::proxy_damping; 0 after a reset): with
  /// passivity.proxy_damping_share it sets the ports' damping credit for the proxy's motion.
  double proxy_damping = 0.0;
  // Epochs of local causes (docs/passivity.md "Epochs"): the fixture in use at the last step,
  // and counts of the epochs proposed for a fixture switch (every channel) and on the clutch's
  // release (the master channel; each slave proposes its own).
  bool selection_known = false;
  FixtureSelection selection;
  std::uint32_t fixture_epochs = 0;
  std::uint32_t clutch_epochs = 0;

  // Last step, for reports between steps.
  EngineOutput last_output;
  /// Last force commanded, N (f_cm - K_r (x_md - x_r): the drift is felt); zero once lost.
  Vec3 force_on_master = Vec3::Zero();

  // Counters since start.
  std::uint64_t steps = 0;
  std::uint32_t master_resets = 0;  ///< (Re)initialisations at a master's position.
  std::uint32_t master_losses = 0;
  std::uint32_t master_non_finite =
      0;  ///< Samples with a non-finite or implausible position or velocity.
  std::uint32_t master_foreign = 0;          ///< Samples of another source, ignored.
  std::uint32_t master_duplicates = 0;       ///< Repeated, reordered or unstamped-forward samples.
  std::uint32_t master_backlog_dropped = 0;  ///< Superseded by a newer one in the same cycle.
  std::uint32_t slaves_rejected =
      0;  ///< Non-finite or implausible force, table full, second process per id.
  std::uint32_t slave_losses = 0;  ///< Times a live slave went silent.
  std::uint32_t master_stale = 0;  ///< Master samples older than master_timeout (by age).
  std::uint32_t slaves_stale = 0;  ///< Slave samples older than slave_timeout (by age).
  /// The master's estimate of this proxy's clock of the newest master sample that had one for it
  /// (inverted: the master's clock minus the proxy's), and when it arrived (proxy's clock).
  ClockEstimate master_clock;
  std::int64_t master_clock_arrival_ns = 0;
};

struct ProxySupervisorOutput {
  /// True: a master sample was stepped; send force_on_master as the answer to it.
  bool command = false;
  Vec3 force_on_master = Vec3::Zero();  ///< f_cm, N.
  std::uint64_t master_seq = 0;         ///< The sample answered.
  std::int64_t master_stamp_ns = 0;     ///< Its stamp, master's clock (echoed: t1).
  std::int64_t master_arrival_ns = 0;   ///< Its arrival, proxy's clock (ForceCommand: t2).
  EnergyPacket energy;                  ///< The proxy's energy packet: send with the command.
  bool reinitialised = false;           ///< This step re-initialised the proxy at the master.
  bool master_lost = false;             ///< The followed master was declared lost in this step.
};

/// Classifies one master sample: rejected (non-finite or beyond kMaxMasterPosition /
/// kMaxMasterSpeed, counted in master_non_finite), ignored (another source while the
/// followed master is tracked; a repeated or older seq of it), or kept as the cycle's newest
/// (a sample it supersedes counts as backlog dropped). Returns true if kept; the energy packet of
/// a kept sample is credited (core::ReceivePacket: the largest energies kept, bad ones counted).
/// Age rule (docs/safety.md "Staleness by age"): with the master's estimate of this proxy's clock
/// a sample surely older than master_timeout (the lower bound of its age above it), or surely
/// more than that in the future, is ignored (master_stale). Before an estimate exists the age is
/// not judged (the master's own, conservative rule guards the device; arrivals guard liveness).
bool AcceptMasterSample(const ProxySupervisorParams& params, ProxySupervisorState& state,
                        const ProxyMasterSample& sample) noexcept;
/// The same without the age rule (callers with every node on one clock and no estimate).
bool AcceptMasterSample(ProxySupervisorState& state, const ProxyMasterSample& sample) noexcept;

/// Enters one slave sample into the table: rejected if its force is non-finite or a component
/// exceeds kMaxSlaveForce, if the table is
/// full, or if another process with the same id was heard within slave_timeout (a restarted slave
/// is adopted once the old process is silent). Its four timestamps feed the slot's clock
/// estimator; then the age rule: surely older than slave_timeout by the estimate of the slave's
/// clock (lower bound), or surely more than that in the future, is rejected (slaves_stale).
/// Without an estimate, not judged.
/// Returns true if accepted.
bool AcceptSlaveSample(const ProxySupervisorParams& params, ProxySupervisorState& state,
                       const ProxySlaveSample& sample) noexcept;

/// The cycle's step at time `now_ns`: updates slave liveness and the sum; steps the engine on the
/// pending master sample, re-initialising at the master (ResetEngine) when it is the first, comes
/// from a newly adopted source, or follows a gap > master_timeout (a stall); dt is the stamp
/// difference (clamped once, by the engine's max_step). Without a pending sample: declares the
/// master lost after master_timeout (force zero, no command).
/// Passivity: the master's position goes through the admittance port (StepAdmittancePort: the
/// step along f_cm shrunk when the budget is spent, drift compensated from surplus) before the
/// engine; a re-initialisation resets the port at the master and starts a new energy epoch.
ProxySupervisorOutput StepProxySupervisor(const ProxySupervisorParams& params,
                                          const GuidanceField& field, FixtureSelection selection,
                                          ProxySupervisorState& state,
                                          std::int64_t now_ns) noexcept;
/// Passivity of the slave channels: each live slave's force goes through its own impedance port
/// (StepImpedancePort at the proxy's velocity before the step; the budget is the slave's E_in
/// received minus this port's E_out) and the engine gets the sum of the ports' forces.
/// Epochs: a change of `selection` starts a new epoch on the master channel and on every slave
/// channel; the clutch's release (bit 0 of the stepped sample's buttons falling) one on the
/// master channel. The peers adopt them (their packets acknowledge the old epoch); until then
/// the budgets are zero.
/// The same, reusing `workspace` (core::EngineWorkspace) for the engine step: identical results,
/// without the saved work redone each step. Keep one workspace per supervisor.
ProxySupervisorOutput StepProxySupervisor(const ProxySupervisorParams& params,
                                          const GuidanceField& field, FixtureSelection selection,
                                          ProxySupervisorState& state, std::int64_t now_ns,
                                          EngineWorkspace& workspace) noexcept;

/// After the guidance field was replaced: global re-match, and the force step it causes is faded
/// out by the engine over switch_ramp_time (core::OnGuidanceChanged).
void OnProxyGuidanceChanged(ProxySupervisorState& state) noexcept;

/// One slave's clock estimate for ProxyState (one slave per state, in turn).
struct SlaveClockReport {
  std::uint32_t slave_id = 0;   ///< 0: no slave in the table.
  std::uint32_t source_id = 0;  ///< The process the estimate is about.
  ClockEstimate clock;          ///< Its clock minus the proxy's, at now.
};
/// The report of slot `turn` % slaves_used at `now_ns` (the caller counts turns).
SlaveClockReport ReportSlaveClock(const ProxySupervisorParams& params,
                                  const ProxySupervisorState& state, std::uint64_t turn,
                                  std::int64_t now_ns) noexcept;

/// One slave channel's energy packet and observer for ProxyState (one slave per state, in turn,
/// like the clock estimate).
struct SlaveEnergyReport {
  std::uint32_t slave_id = 0;   ///< 0: no slave in the table.
  std::uint32_t source_id = 0;  ///< The slave process the packet is about.
  EnergyPacket packet;          ///< The proxy's packet of this channel: send it.
  double budget = 0.0;          ///< W of the proxy's port, J.
  double damping = 0.0;         ///< alpha of the last step, N s/m.
  bool active = false;          ///< The port's controller acted at the last step.
  double dissipated = 0.0;      ///< J since start.
  double active_share = 0.0;    ///< Share of this port's steps with the controller active.
};
/// The report of slot `turn` % slaves_used (the same turn as ReportSlaveClock).
SlaveEnergyReport ReportSlaveEnergy(const ProxySupervisorState& state, std::uint64_t turn) noexcept;

}  // namespace teleop::core
