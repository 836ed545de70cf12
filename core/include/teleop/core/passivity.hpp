#pragma once
// Time-domain passivity (TDPA) of a delayed channel between two nodes (docs/passivity.md; the
// active guidance's energy tank is the engine's, core/engine.hpp). Params / State / Step: nothing
// here allocates, every step is noexcept; a node calls take -> Step -> write with these plain
// structs.
//
// References: Hannaford & Ryu, IEEE TRA 18(1) 2002 (observer and controller); Ryu & Preusche,
// ICRA 2007 and Artigas, Ryu, Preusche & Hirzinger, IROS 2011 (split energies over a delayed
// channel); Artigas, Ryu & Preusche, IROS 2010 (drift compensation).
//
// Sign convention: power is positive INTO the observed element, the channel (the network between
// the two ports, its passivity controllers included). At each port, over one step,
//   dE = work done ON the channel at this port, J;
//   E_in += max(dE, 0),  E_out += max(-dE, 0)   (both cumulative, never decreasing).
// Impedance port (the channel outputs a force f on a device moving at v: the master; the proxy
// toward a slave):           dE = -T f . v.
// Admittance port (the channel outputs a position x_r to an environment that pushes on it with
// force F, held from the end of the last step: the proxy's copy of the master; a slave's copy of
// the proxy):                dE = F . dx.
// Both are the first-order observers of Ryu & Preusche (force held over the step times the
// motion). The spring's own K/2 |dx|^2 per step is left out on purpose: a relaxed spring (F = 0)
// could otherwise never be moved, since the peer's input is first order in the force (the
// ZOH's K T / 2 of negative damping it leaves is covered by the device's damping).
// Each side sends its E_in and E_out (an EnergyPacket) and keeps the largest E_in received. The
// channel is passive for any delay, jitter or loss when each side keeps its budget
//   W = E_in(peer, as received) - E_out(own) >= 0            (Ryu & Preusche 2007),
// since a stale, lost or reordered packet can only underestimate the peer's E_in. A port may keep
// part of its own input as a local reserve (it advertises E_in minus what it keeps and adds that
// to its own W): the sum of both outputs still never exceeds the sum of both inputs.

#include <teleop/core/types.hpp>

#include <cstddef>
#include <cstdint>
#include <limits>

namespace teleop::core {

struct PassivityParams {
  /// False: the observers still run (energies, budgets, packets), the controllers never act.
  bool enabled = true;
  /// alpha_max, N s/m: the largest damping the master device renders stably.
  double max_damping = 20.0;
  /// v_min, m/s: alpha = D / (T max(|v|^2, v_min^2)) so alpha stays bounded as v -> 0.
  double min_speed = 1e-3;
  /// What the damping (bounded by max_damping) cannot dissipate is taken from the force's
  /// component along v (never reversing it). False: it stays as debt (W < 0) for later steps.
  bool cut_force = true;
  /// b_d, N s/m: viscous damping the master device is known to have physically (at most its
  /// real damping). The master's observer counts it into the channel: it observes the hand's
  /// port of channel + damper, dE = -T (f.v - b_d |v|^2), which is passive whenever the device
  /// does dissipate b_d |v|^2. 0: the bare channel (Ryu & Preusche 2007). Impedance port only.
  double device_damping = 0.0;
  /// Local reserve (energy reflection): a port keeps this share of the energy entering at it,
  /// instead of advertising it to the peer, until its own budget reaches reserve_capacity. The
  /// channel stays passive (what is withheld is only ever spent at this port) and a port at rest
  /// in contact can absorb the small back-and-forth of its device without cutting the force.
  double reserve_fraction = 0.1;
  double reserve_capacity = 1e-3;  ///< J.
  /// s: the reserve is taken only from inputs within this long after the port last had energy
  /// to output (its flow reverses, as a device at rest in contact does). In a one-way flow (a
  /// push) the port advertises everything: a reserve taken there starves the peer, whose
  /// controller then acts in ~10 % of the steps (docs/passivity.md). 0: no reserve.
  double reserve_window = 0.2;
  /// Share of the proxy's own dissipation, B_p |v_p|^2 (EngineOutput::proxy_damping: its
  /// pseudo-admittance is a damper of 1/k + b N s/m), counted into the observers of its ports:
  /// split equally between the master channel and each live slave channel, in [0, 1). Proxy
  /// only; the rest brings the proxy to rest (docs/passivity.md, "Proxy damping credit").
  double proxy_damping_share = 0.4;
  /// Drift compensation of an admittance port: x_r moves toward x_md at this rate, 1/s ...
  double drift_gain = 5.0;
  /// ... at most this fast, m/s, and only from surplus budget (Artigas et al. 2010).
  double max_drift_speed = 0.02;
  ProblemList Validate() const;
};

/// The instability monitor of a port (issue 13): the controller's dissipated power and the share
/// of cycles it acts, both averaged by a first-order filter of time constant `window`. The alarm
/// rises when either exceeds its limit and falls when both are below half of it: the channel
/// would be active (unstable) without the controller, e.g. a stiff contact behind a long delay.
struct InstabilityMonitorParams {
  double window = 0.5;                ///< s.
  double max_dissipation_rate = 0.5;  ///< W.
  double max_duty = 0.5;              ///< Share of cycles, (0, 1].
  ProblemList Validate() const;
};

struct InstabilityMonitorState {
  double dissipation_rate = 0.0;  ///< W, averaged.
  double duty = 0.0;              ///< Share of cycles with the controller active, averaged.
  bool alarm = false;
  std::uint32_t alarms = 0;  ///< Times raised.
};

/// Books one cycle of `dt` s in which the controller dissipated `dissipated` J (>= 0) and acted
/// (`active`); returns the alarm. Non-finite or non-positive dt: nothing booked.
bool StepInstabilityMonitor(const InstabilityMonitorParams& params, InstabilityMonitorState& state,
                            double dissipated, bool active, double dt) noexcept;

/// What each side sends with its data, each direction (the message fields of issue 13).
struct EnergyPacket {
  std::uint32_t epoch = 0;      ///< Sender's energy epoch; 0: none yet (a fresh node).
  std::uint32_t ack_epoch = 0;  ///< Epoch of the last packet the sender received from its peer.
  /// J, into the channel at the sender's port since the epoch began, less what the sender keeps
  /// as its local reserve (PassivityParams::reserve_fraction).
  double energy_in = 0.0;
  double energy_out = 0.0;  ///< J, out of the channel at the sender's port since then.
};

/// Cumulative energies of one port in the current epoch, J (both >= 0, never decreasing).
struct PortEnergy {
  double in = 0.0;
  double out = 0.0;
};

/// What the receiving side did with a packet.
enum class PacketVerdict {
  kCredited,           ///< Same epoch: the peer's energies taken (the largest kept).
  kAdopted,            ///< The peer proposed a new epoch that acknowledges ours: energies reset.
  kProposed,           ///< The peer is fresh (epoch 0): we proposed a new epoch.
  kIgnored,            ///< Another epoch (stale, in flight or not yet acknowledged): not used.
  kRejectedInvalid,    ///< A non-finite or negative energy: not used.
  kRejectedDecreasing  ///< Same epoch, an energy below one already received (reordered): kept max.
};

/// One side's view of one channel: its epoch, its port's energies, the peer's as received, and
/// counters. Epoch rule (docs/passivity.md): a side resets its energies when it proposes an epoch
/// (StartEpoch: init, clutch, reconnection, fixture switch) or when it adopts a peer's proposal
/// that acknowledges its own current epoch; it credits the peer's energies only from packets of
/// its own current epoch. Between a proposal and the peer's first packet of the new epoch the
/// budget is zero, so a reset never creates budget. A fresh side (epoch 0) never adopts an
/// established epoch (whose energies it never saw): it waits at 0 until the peer proposes.
struct EnergyLink {
  std::uint32_t epoch = 0;            ///< Current epoch; 0: none (fresh).
  bool awaiting_ack = false;          ///< Proposed, no packet of the new epoch from the peer yet.
  std::uint32_t last_peer_epoch = 0;  ///< Epoch of the last peer packet received (sent as ack).
  std::uint32_t max_peer_epoch = 0;   ///< Highest epoch seen from the peer.
  PortEnergy own;                     ///< This side's port since the epoch began, J.
  /// Part of own.in kept as local reserve (not advertised: packets carry own.in - withheld), J.
  double withheld = 0.0;
  double peer_in = 0.0;   ///< Largest E_in of the peer received in this epoch, J.
  double peer_out = 0.0;  ///< Largest E_out of the peer received in this epoch, J.
  /// s since this port's last step that had energy to output (before its controller); infinity:
  /// none yet. Gates the local reserve (PassivityParams::reserve_window).
  double since_output = std::numeric_limits<double>::infinity();
  std::uint64_t rejected_invalid = 0;
  std::uint64_t rejected_decreasing = 0;
  std::uint64_t ignored_epoch = 0;
  std::uint32_t epochs_started = 0;  ///< Resets on this side (proposed or adopted).
};

/// Proposes a new epoch above every epoch seen and resets this side's energies (local cause).
void StartEpoch(EnergyLink& link) noexcept;
/// The packet to send now.
EnergyPacket MakePacket(const EnergyLink& link) noexcept;
/// Takes one received packet (any order, duplicates allowed).
PacketVerdict ReceivePacket(EnergyLink& link, const EnergyPacket& packet) noexcept;
/// W = peer E_in (as received) + withheld - own E_out, J: what this port may still output.
double Budget(const EnergyLink& link) noexcept;
/// Books `work_on_channel` J (dE of the header) at this port; with the controllers enabled,
/// part of an input goes to the local reserve (reserve_fraction, reserve_capacity) when the port
/// had energy to output within reserve_window (link.since_output, kept by the port steps).
void BookPortEnergy(const PassivityParams& params, EnergyLink& link,
                    double work_on_channel) noexcept;

// ---- Impedance port: observer + series (damping) controller ---------------------------------

struct ImpedancePortInput {
  Vec3 force = Vec3::Zero();     ///< f_c: the channel's force on the device, N (before the PC).
  Vec3 velocity = Vec3::Zero();  ///< v: the device's velocity now, m/s.
  double dt = 0.001;             ///< T: how long the force is held, s.
  /// b_d, N s/m: the device's own damping counted into the channel (PassivityParams).
  double device_damping = 0.0;
  /// The device's force limit, N, applied after the controller (the observer books the force
  /// really rendered). Infinity: none.
  double force_limit = std::numeric_limits<double>::infinity();
};

struct ImpedancePortOutput {
  bool valid = false;         ///< False: non-finite input, zero force, nothing booked.
  Vec3 force = Vec3::Zero();  ///< f = f_c - alpha v - cut v/|v|, limited: render this, N.
  double damping = 0.0;       ///< alpha, N s/m, in [0, max_damping].
  double force_cut = 0.0;     ///< N removed along v beyond the damping.
  bool active = false;        ///< The controller changed the force.
  bool saturated = false;     ///< The force limit scaled the force.
  double dissipated = 0.0;    ///< J taken out by the controller this step.
  double budget = 0.0;        ///< W after this step, J (< 0: debt, only with cut_force off).
};

/// One step at an impedance port (Hannaford & Ryu 2002, series PC; the master of Ryu & Preusche
/// 2007): with W the budget and C = T b_d |v|^2 the device damping's share of this step, the
/// step's output T f.v - C is kept <= W by the damping
///   alpha = clip((T f_c.v - C - W) / (T max(|v|^2, v_min^2)), 0, alpha_max),
/// then by cutting f's component along v (cut_force). At v = 0 nothing flows: alpha = 0, any debt
/// stays. Books dE = -T f.v + C.
ImpedancePortOutput StepImpedancePort(const PassivityParams& params, EnergyLink& link,
                                      const ImpedancePortInput& input) noexcept;

// ---- Admittance port: observer + position-form (parallel) controller, drift compensation ----

struct AdmittancePortState {
  bool initialised = false;
  Vec3 position = Vec3::Zero();  ///< x_r: the controller's copy of the peer's position, m.
  Vec3 target = Vec3::Zero();    ///< x_md: the peer's position last received, m.
};

struct AdmittancePortInput {
  Vec3 target = Vec3::Zero();  ///< x_md: the peer's latest position (held through a loss), m.
  /// F: the force the environment exerts on x_r, held from the end of the last step, N (for the
  /// proxy: the last f_cm = K_r (x_p - x_r); for a slave: the last force_on_proxy).
  Vec3 port_force = Vec3::Zero();
  double dt = 0.001;  ///< s.
  /// J (>= 0): what a damper on the environment's side is known to dissipate over this step,
  /// counted as input of the observed port (as ImpedancePortInput::device_damping does).
  double damping_credit = 0.0;
  /// K, N/m per axis: how the environment's force on x_r falls as x_r moves (dF = -K dx, the
  /// spring at the port: K_r for the proxy, force_scale K_s S for a slave). A step dx at the held
  /// F outputs -F.dx + 1/2 sum K_i dx_i^2: the spring's energy beyond the held force's work,
  /// K T / 2 of negative damping per step of period T that the observer would miss otherwise
  /// (docs/passivity.md, "The sampled spring"). Zero: not counted.
  Vec3 port_stiffness = Vec3::Zero();
};

struct AdmittancePortOutput {
  bool valid = false;            ///< False: non-finite input, x_r held, nothing booked.
  Vec3 position = Vec3::Zero();  ///< x_r to give the environment, m.
  double kept = 1.0;             ///< Fraction of the peer's step along F that was kept, [0, 1].
  bool active = false;           ///< The step was shrunk.
  double drift = 0.0;            ///< |x_md - x_r| after the step, m.
  /// x_md - x_r after the step, m. Send the peer the force the environment would exert at x_md,
  /// F - K offset (K: its stiffness at the port; for the proxy f_cm - K_r offset): the operator
  /// then feels the drift and the work done against it pays for its compensation. The peer's
  /// own controller keeps that force passive.
  Vec3 offset = Vec3::Zero();
  double drift_step = 0.0;  ///< Distance moved by drift compensation this step, m.
  double budget = 0.0;      ///< W after this step, J.
};

/// Puts x_r and x_md at `position` (no motion, nothing booked): at start and after a reset of
/// the environment (the proxy put back on the master).
void ResetAdmittancePort(AdmittancePortState& state, const Vec3& position) noexcept;

/// One step at an admittance port (Ryu & Preusche 2007's slave PC in position form): the peer's
/// step dx = x_md(n) - x_md(n-1) would output cost(dx) = -F.dx + 1/2 sum K_i dx_i^2 J
/// (K: port_stiffness). If cost > W, the component of dx along F is shrunk until cost = W (and
/// the part across F too, when its spring share alone exceeds W). Then x_r moves toward x_md
/// (drift_gain, max_drift_speed) by as much as the remaining surplus pays for. Books dE = -cost
/// of the step taken. Disabled: x_r = x_md (observer only).
AdmittancePortOutput StepAdmittancePort(const PassivityParams& params, EnergyLink& link,
                                        AdmittancePortState& state,
                                        const AdmittancePortInput& input) noexcept;

// ---- The proxy's ports: its own damping (docs/passivity.md, "Proxy damping credit") ----------

/// The viscous damping each port of the proxy may count for the proxy's own dissipation, N s/m:
/// proxy_damping_share of B_p (EngineOutput::proxy_damping) split equally between the master
/// channel and the `live_slaves` slave channels. 0 when B_p is not a positive finite damping.
double ProxyPortCreditDamping(const PassivityParams& params, double proxy_damping,
                              int live_slaves) noexcept;
/// The controller parameters of the proxy's impedance port toward a slave: max_damping at most
/// B_p / 2. The proxy answers a force with v = F / B_p and the damping acts on the last step's
/// velocity, an explicit loop of gain alpha / B_p; above 1 it reverses the proxy every step.
PassivityParams ProxySlavePortParams(const PassivityParams& params, double proxy_damping) noexcept;

// ---- The master's side of the master-proxy channel, one cycle ------------------------------

/// An energy packet with the command source that sent it.
struct SourcedPacket {
  std::uint32_t source_id = 0;
  EnergyPacket packet;
};

/// Everything of one side of a channel (config section `passivity`, `passivity.alarm`).
struct ChannelPassivityParams {
  PassivityParams controller;
  InstabilityMonitorParams alarm;
  ProblemList Validate() const;
};

struct MasterPassivityState {
  EnergyLink link;
  std::uint32_t peer_source = 0;  ///< The command source whose packets are credited (0: none).
  InstabilityMonitorState monitor;
  double dissipated = 0.0;  ///< J taken out by the controller since start.
  std::uint64_t steps = 0, active_steps = 0;
};

struct MasterPassivityInput {
  /// The packets of the commands taken this cycle, any source, in arrival order.
  const SourcedPacket* packets = nullptr;
  std::size_t packet_count = 0;
  /// The source MasterSafety renders this cycle (0: none): only its packets are credited, and a
  /// change of source starts a new epoch (no budget of the old proxy carried over).
  std::uint32_t source_id = 0;
  Vec3 force = Vec3::Zero();     ///< MasterSafety's force (watchdog fade and limit applied), N.
  Vec3 velocity = Vec3::Zero();  ///< v_m, m/s.
  double dt = 0.001;             ///< Period, s.
  double force_limit = std::numeric_limits<double>::infinity();  ///< N.
};

struct MasterPassivityOutput {
  ImpedancePortOutput port;  ///< port.force: render this (zero when !port.valid).
  EnergyPacket packet;       ///< Send with this cycle's MasterState.
  bool alarm = false;
};

/// One master cycle, after StepMasterSafety: credit the adopted source's packets, then the
/// impedance port (StepImpedancePort: alpha_M = -W_M/(T v^2) bounded by max_damping, the debt
/// kept), then the monitor. The node renders output.port.force and sends output.packet. With the
/// controller disabled the monitor books what it would have had to dissipate (the energy output
/// beyond the budget), so the alarm also reports an active channel in observer-only runs. A zero
/// force (no command, watchdog zero) is rendered as exactly zero: no damping from a debt then.
MasterPassivityOutput StepMasterPassivity(const ChannelPassivityParams& params,
                                          MasterPassivityState& state,
                                          const MasterPassivityInput& input) noexcept;

}  // namespace teleop::core
