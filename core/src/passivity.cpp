#include <teleop/core/passivity.hpp>

#include <algorithm>
#include <cmath>

namespace teleop::core {

ProblemList PassivityParams::Validate() const {
  ProblemList p;
  p.Require(std::isfinite(max_damping) && max_damping >= 0.0, "max_damping",
            "a finite damping >= 0 N s/m (the device's limit)", max_damping);
  p.Require(std::isfinite(min_speed) && min_speed > 0.0, "min_speed", "a speed > 0 m/s", min_speed);
  p.Require(std::isfinite(device_damping) && device_damping >= 0.0, "device_damping",
            "a finite damping >= 0 N s/m (at most the device's own)", device_damping);
  p.Require(std::isfinite(reserve_fraction) && reserve_fraction >= 0.0 && reserve_fraction <= 1.0,
            "reserve_fraction", "a share in [0, 1]", reserve_fraction);
  p.Require(std::isfinite(reserve_capacity) && reserve_capacity >= 0.0, "reserve_capacity",
            "an energy >= 0 J", reserve_capacity);
  p.Require(std::isfinite(reserve_window) && reserve_window >= 0.0, "reserve_window",
            "a time >= 0 s", reserve_window);
  p.Require(
      std::isfinite(proxy_damping_share) && proxy_damping_share >= 0.0 && proxy_damping_share < 1.0,
      "proxy_damping_share", "a share in [0, 1)", proxy_damping_share);
  p.Require(std::isfinite(drift_gain) && drift_gain >= 0.0, "drift_gain", "a rate >= 0 1/s",
            drift_gain);
  p.Require(std::isfinite(max_drift_speed) && max_drift_speed >= 0.0, "max_drift_speed",
            "a speed >= 0 m/s", max_drift_speed);
  return p;
}

ProblemList InstabilityMonitorParams::Validate() const {
  ProblemList p;
  p.Require(std::isfinite(window) && window > 0.0 && window <= 60.0, "window",
            "a time in (0, 60] s", window);
  p.Require(std::isfinite(max_dissipation_rate) && max_dissipation_rate > 0.0,
            "max_dissipation_rate", "a power > 0 W", max_dissipation_rate);
  p.Require(std::isfinite(max_duty) && max_duty > 0.0 && max_duty <= 1.0, "max_duty",
            "a share in (0, 1]", max_duty);
  return p;
}

ProblemList ChannelPassivityParams::Validate() const {
  ProblemList p = controller.Validate();
  p.Append("alarm", alarm.Validate());
  return p;
}

bool StepInstabilityMonitor(const InstabilityMonitorParams& params, InstabilityMonitorState& state,
                            double dissipated, bool active, double dt) noexcept {
  if (!std::isfinite(dt) || dt <= 0.0 || !std::isfinite(dissipated)) return state.alarm;
  const double a = std::min(1.0, dt / params.window);
  state.dissipation_rate += a * (std::max(0.0, dissipated) / dt - state.dissipation_rate);
  state.duty += a * ((active ? 1.0 : 0.0) - state.duty);
  if (!state.alarm &&
      (state.dissipation_rate > params.max_dissipation_rate || state.duty > params.max_duty)) {
    state.alarm = true;
    ++state.alarms;
  } else if (state.alarm && state.dissipation_rate < 0.5 * params.max_dissipation_rate &&
             state.duty < 0.5 * params.max_duty) {
    state.alarm = false;
  }
  return state.alarm;
}

// ---- Energy packets and epochs ----------------------------------------------------------------

void StartEpoch(EnergyLink& link) noexcept {
  link.epoch = std::max(link.epoch, link.max_peer_epoch) + 1;
  link.own = PortEnergy{};
  link.withheld = 0.0;
  link.peer_in = 0.0;
  link.peer_out = 0.0;
  link.awaiting_ack = true;
  ++link.epochs_started;
}

EnergyPacket MakePacket(const EnergyLink& link) noexcept {
  EnergyPacket p;
  p.epoch = link.epoch;
  p.ack_epoch = link.last_peer_epoch;
  p.energy_in = link.own.in - link.withheld;
  p.energy_out = link.own.out;
  return p;
}

PacketVerdict ReceivePacket(EnergyLink& link, const EnergyPacket& packet) noexcept {
  if (!std::isfinite(packet.energy_in) || !std::isfinite(packet.energy_out) ||
      packet.energy_in < 0.0 || packet.energy_out < 0.0) {
    ++link.rejected_invalid;
    return PacketVerdict::kRejectedInvalid;
  }
  link.last_peer_epoch = packet.epoch;
  link.max_peer_epoch = std::max(link.max_peer_epoch, packet.epoch);
  if (packet.epoch == 0) {
    // A fresh peer (started or restarted): it waits for a proposal. Ours may be in flight.
    if (link.epoch != 0 && link.awaiting_ack) {
      ++link.ignored_epoch;
      return PacketVerdict::kIgnored;
    }
    StartEpoch(link);
    return PacketVerdict::kProposed;
  }
  if (packet.epoch == link.epoch) {
    link.awaiting_ack = false;
    const bool decreasing = packet.energy_in < link.peer_in || packet.energy_out < link.peer_out;
    link.peer_in = std::max(link.peer_in, packet.energy_in);
    link.peer_out = std::max(link.peer_out, packet.energy_out);
    if (decreasing) {
      ++link.rejected_decreasing;
      return PacketVerdict::kRejectedDecreasing;
    }
    return PacketVerdict::kCredited;
  }
  if (packet.epoch > link.epoch && packet.ack_epoch == link.epoch) {
    // The peer reset its energies when it proposed this epoch, after seeing ours: adopt it.
    link.epoch = packet.epoch;
    link.own = PortEnergy{};
    link.withheld = 0.0;
    link.peer_in = packet.energy_in;
    link.peer_out = packet.energy_out;
    link.awaiting_ack = false;
    ++link.epochs_started;
    return PacketVerdict::kAdopted;
  }
  ++link.ignored_epoch;
  return PacketVerdict::kIgnored;
}

double Budget(const EnergyLink& link) noexcept {
  return link.peer_in + link.withheld - link.own.out;
}

void BookPortEnergy(const PassivityParams& params, EnergyLink& link,
                    double work_on_channel) noexcept {
  if (work_on_channel > 0.0) {
    if (params.enabled && link.since_output <= params.reserve_window) {
      const double room = std::max(0.0, params.reserve_capacity - Budget(link));
      link.withheld += std::min(params.reserve_fraction * work_on_channel, room);
    }
    link.own.in += work_on_channel;
  } else {
    link.own.out -= work_on_channel;
  }
}

// ---- Impedance port ----------------------------------------------------------------------------

namespace {
// The reserve's gate: how long since the port last had energy to output.
void NoteFlow(EnergyLink& link, double dt, bool wants_output) noexcept {
  link.since_output = wants_output ? 0.0 : link.since_output + dt;
}
}  // namespace

ImpedancePortOutput StepImpedancePort(const PassivityParams& params, EnergyLink& link,
                                      const ImpedancePortInput& input) noexcept {
  ImpedancePortOutput out;
  if (!input.force.allFinite() || !input.velocity.allFinite() || !std::isfinite(input.dt) ||
      std::isnan(input.force_limit) || !std::isfinite(input.device_damping)) {
    out.budget = Budget(link);
    return out;  // valid = false, zero force, nothing booked.
  }
  const double dt = std::max(0.0, input.dt);
  const Vec3& v = input.velocity;
  const double v2 = v.squaredNorm();
  Vec3 f = input.force;
  // What the device's own damper dissipates this step, counted as input of the observed port.
  const double credit = dt * std::max(0.0, input.device_damping) * v2;
  NoteFlow(link, dt, dt * f.dot(v) > credit);
  if (params.enabled && dt > 0.0 && v2 > 0.0) {
    const double budget = Budget(link) + credit;
    const double excess = dt * f.dot(v) - budget;  // J the step would output beyond W.
    if (excess > 0.0) {
      const double floor2 = params.min_speed * params.min_speed;
      out.damping = std::min(excess / (dt * std::max(v2, floor2)), params.max_damping);
      f -= out.damping * v;
      const double remaining = dt * f.dot(v) - budget;
      if (remaining > 0.0 && params.cut_force) {
        const double speed = std::sqrt(v2);
        const double along = f.dot(v) / speed;  // > 0 here whenever W >= 0.
        out.force_cut = std::clamp(remaining / (dt * speed), 0.0, std::max(0.0, along));
        f -= (out.force_cut / speed) * v;
      }
      out.active = out.damping > 0.0 || out.force_cut > 0.0;
    }
  }
  const double norm = f.norm();
  if (norm > input.force_limit) {
    f *= input.force_limit / norm;
    out.saturated = true;
  }
  // Energy the controller took out: the output it prevented (saturation not counted).
  out.dissipated = out.active ? dt * (input.force - f).dot(v) : 0.0;
  const double work = credit - dt * f.dot(v);
  if (work > 0.0 && out.active) {
    // What the damping took from the device beyond the output it cancelled stays here: it
    // clears this port's debt (Ryu & Preusche's E_PC added to W) and is not advertised.
    const double local = std::min(work, out.dissipated);
    link.own.in += local;
    link.withheld += local;
    BookPortEnergy(params, link, work - local);
  } else {
    BookPortEnergy(params, link, work);
  }
  out.force = f;
  out.budget = Budget(link);
  out.valid = true;
  return out;
}

// ---- Admittance port ---------------------------------------------------------------------------

namespace {

/// Largest t in [0, 1] with base + slope t + curvature t^2 <= w, given base <= w and
/// curvature >= 0: the share of a step affordable.
double AffordableShare(double base, double slope, double w, double curvature = 0.0) {
  if (base + slope + curvature <= w) return 1.0;
  const double room = std::max(0.0, w - base);
  double t = 1.0;
  if (curvature > 0.0) {
    // The positive root of curvature t^2 + slope t - room, in the form without cancellation.
    const double root = std::sqrt(slope * slope + 4.0 * curvature * room);
    t = slope > 0.0 ? 2.0 * room / (slope + root) : (root - slope) / (2.0 * curvature);
  } else if (slope > 0.0) {
    t = room / slope;
  }
  // Below the exact share by a rounding margin: the booked cost never exceeds w.
  return std::clamp(t * (1.0 - 1e-12), 0.0, 1.0);
}

/// sum K_i a_i b_i: the spring's quadratic form (K per axis) between two parts of a step.
double Cross(const Vec3& stiffness, const Vec3& a, const Vec3& b) {
  return stiffness.dot(a.cwiseProduct(b));
}

/// Energy the admittance port outputs by moving x_r by dx against the held force F, with the
/// environment's spring K (per axis) at the port: -F.dx + 1/2 sum K_i dx_i^2, J.
double StepCost(const Vec3& force, const Vec3& stiffness, const Vec3& dx) {
  return -force.dot(dx) + 0.5 * Cross(stiffness, dx, dx);
}

}  // namespace

void ResetAdmittancePort(AdmittancePortState& state, const Vec3& position) noexcept {
  state.initialised = true;
  state.position = position;
  state.target = position;
}

AdmittancePortOutput StepAdmittancePort(const PassivityParams& params, EnergyLink& link,
                                        AdmittancePortState& state,
                                        const AdmittancePortInput& input) noexcept {
  AdmittancePortOutput out;
  if (!input.target.allFinite() || !input.port_force.allFinite() || !std::isfinite(input.dt) ||
      !std::isfinite(input.damping_credit) || !input.port_stiffness.allFinite()) {
    out.position = state.position;
    out.offset = state.target - state.position;
    out.drift = out.offset.norm();
    out.budget = Budget(link);
    return out;  // valid = false: x_r held, nothing booked.
  }
  if (!state.initialised) ResetAdmittancePort(state, input.target);
  const Vec3& F = input.port_force;
  const double dt = std::max(0.0, input.dt);
  const Vec3 peer_step = input.target - state.target;
  state.target = input.target;

  const double credit = std::max(0.0, input.damping_credit);
  const Vec3 K = input.port_stiffness.cwiseMax(0.0);
  NoteFlow(link, dt, StepCost(F, K, peer_step) > credit);
  Vec3 step = peer_step;
  if (!params.enabled) {
    step = input.target - state.position;  // The plain channel: x_r = x_md.
  } else {
    const double budget = Budget(link) + credit;
    const double cost = StepCost(F, K, peer_step);
    if (cost > 0.0 && cost > budget) {
      // The held force's work is along F alone; the spring's share (K) is on the whole step.
      // Shrink the part along F; if the part across alone costs more than the budget, that too.
      const double f2 = F.squaredNorm();
      const Vec3 along = f2 > 0.0 ? Vec3((peer_step.dot(F) / f2) * F) : Vec3::Zero();
      const Vec3 across = peer_step - along;
      const double across_cost = StepCost(F, K, across);
      if (across_cost > std::max(0.0, budget)) {
        out.kept = 0.0;
        step = std::sqrt(std::max(0.0, budget) / across_cost) * (1.0 - 1e-12) * across;
      } else if (budget <= 0.0) {
        out.kept = 0.0;
        step = across;  // Costs nothing: K = 0 across it, or no across part.
      } else {
        out.kept = AffordableShare(across_cost, -F.dot(along) + Cross(K, across, along), budget,
                                   0.5 * Cross(K, along, along));
        step = across + out.kept * along;
      }
      out.active = true;
    }
    // Drift compensation from the surplus left after the step.
    const Vec3 gap = input.target - (state.position + step);
    const double gap_norm = gap.norm();
    if (gap_norm > 0.0 && params.drift_gain > 0.0 && params.max_drift_speed > 0.0 && dt > 0.0) {
      const double length =
          std::min({gap_norm, params.drift_gain * dt * gap_norm, params.max_drift_speed * dt});
      const Vec3 drift = gap * (length / gap_norm);
      const double base = StepCost(F, K, step);
      if (base <= budget) {
        const double share = AffordableShare(base, -F.dot(drift) + Cross(K, step, drift), budget,
                                             0.5 * Cross(K, drift, drift));
        step += share * drift;
        out.drift_step = share * length;
      }
    }
  }
  BookPortEnergy(params, link, credit - StepCost(F, K, step));
  state.position += step;
  out.position = state.position;
  out.offset = state.target - state.position;
  out.drift = out.offset.norm();
  out.budget = Budget(link);
  out.valid = true;
  return out;
}

// ---- The proxy's ports --------------------------------------------------------------------------

double ProxyPortCreditDamping(const PassivityParams& params, double proxy_damping,
                              int live_slaves) noexcept {
  if (!(proxy_damping > 0.0) || !std::isfinite(proxy_damping)) return 0.0;
  return params.proxy_damping_share * proxy_damping /
         (1.0 + static_cast<double>(std::max(0, live_slaves)));
}

PassivityParams ProxySlavePortParams(const PassivityParams& params, double proxy_damping) noexcept {
  PassivityParams p = params;
  if (proxy_damping > 0.0 && std::isfinite(proxy_damping)) {
    p.max_damping = std::min(p.max_damping, 0.5 * proxy_damping);
  }
  return p;
}

// ---- Master side ------------------------------------------------------------------------------

MasterPassivityOutput StepMasterPassivity(const ChannelPassivityParams& params,
                                          MasterPassivityState& state,
                                          const MasterPassivityInput& input) noexcept {
  MasterPassivityOutput out;
  if (input.source_id != state.peer_source) {
    // Another proxy commands the device: nothing it sent before counts, nothing of the old one.
    state.peer_source = input.source_id;
    if (input.source_id != 0) StartEpoch(state.link);
  }
  if (state.peer_source != 0 && input.packets != nullptr) {
    for (std::size_t i = 0; i < input.packet_count; ++i) {
      if (input.packets[i].source_id == state.peer_source) {
        ReceivePacket(state.link, input.packets[i].packet);
      }
    }
  }
  ImpedancePortInput port_in;
  port_in.force = input.force;
  port_in.velocity = input.velocity;
  port_in.dt = input.dt;
  port_in.force_limit = input.force_limit;
  port_in.device_damping = params.controller.device_damping;
  // What the step would output beyond the budget: the controller's work when it is on, what it
  // would have to dissipate (the channel being active) when it is off.
  const double would_output =
      input.dt * (input.force.dot(input.velocity) -
                  params.controller.device_damping * input.velocity.squaredNorm());
  const double needed = std::isfinite(would_output)
                            ? std::clamp(would_output - std::max(0.0, Budget(state.link)), 0.0,
                                         std::max(0.0, would_output))
                            : 0.0;
  if (input.force.allFinite() && input.force.isZero(0.0)) {
    // No command (waiting, watchdog zero): exactly zero, as MasterSafety decided. Nothing flows
    // out of the channel; a debt waits for the next command's damping.
    out.port.valid = true;
    out.port.budget = Budget(state.link);
  } else {
    out.port = StepImpedancePort(params.controller, state.link, port_in);
  }
  ++state.steps;
  if (out.port.active) ++state.active_steps;
  const double dissipated = std::max(0.0, out.port.dissipated);
  state.dissipated += dissipated;
  const bool on = params.controller.enabled;
  out.alarm = StepInstabilityMonitor(params.alarm, state.monitor, on ? dissipated : needed,
                                     on ? out.port.active : needed > 0.0, input.dt);
  out.packet = MakePacket(state.link);
  return out;
}

}  // namespace teleop::core
