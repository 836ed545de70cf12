#include <teleop/core/slave_supervisor.hpp>

#include <algorithm>
#include <cmath>

namespace teleop::core {

ProblemList SlaveSupervisorParams::Validate() const {
  ProblemList p;
  p.Append("channel", channel.Validate());
  p.Require(slave_id >= 1, "slave_id", "an id >= 1", static_cast<double>(slave_id));
  p.Require(std::isfinite(proxy_timeout) && proxy_timeout > 0 && proxy_timeout <= 10.0,
            "proxy_timeout", "a time in (0, 10] s", proxy_timeout);
  p.Require(std::isfinite(force_ramp) && force_ramp >= 0 && force_ramp <= 1.0, "force_ramp",
            "a time in [0, 1] s", force_ramp);
  p.Require(std::isfinite(max_seq_rate) && max_seq_rate > 0 && max_seq_rate <= 1e6, "max_seq_rate",
            "a rate in (0, 1e6] Hz", max_seq_rate);
  p.Append("passivity", passivity.Validate());
  p.Require(std::isfinite(drift_stiffness_limit) && drift_stiffness_limit > 0,
            "drift_stiffness_limit", "a stiffness > 0 N/m", drift_stiffness_limit);
  return p;
}

void ResetSlaveSupervisor(const SlaveSupervisorParams& params,
                          SlaveSupervisorState& state) noexcept {
  const std::uint32_t own_source = state.own_source;  // The caller's process: kept.
  state = SlaveSupervisorState{};
  state.own_source = own_source;
  state.scale = params.channel.scaling.scale;
}

bool IsValidMotionScale(const Vec3& scale) noexcept {
  return scale.allFinite() && scale.minCoeff() > 0;
}

namespace {

bool PlausiblePosition(const Vec3& x) {
  return x.allFinite() && x.cwiseAbs().maxCoeff() <= kMaxProxyPosition;
}

// Rule 8: the proxy's packet of its channel with this slave's process (from an accepted sample
// of the locked proxy only; ReceivePacket rejects bad or decreasing energies and counts them).
void TakeEnergy(const SlaveSupervisorParams& params, SlaveSupervisorState& state,
                const ProxySample& s) noexcept {
  if (s.energy_slave_id != params.slave_id || s.energy_source != state.own_source) return;
  ReceivePacket(state.energy, s.energy);
}

// Rule 2 for a sample of the locked source: accept it into the state, or count why not.
void TakeLockedSample(const SlaveSupervisorParams& params, std::int64_t timeout_ns,
                      SlaveSupervisorState& state, const ProxySample& s,
                      SlaveSupervisorOutput& out) noexcept {
  if (s.seq <= state.last_seq) {
    ++state.counters.out_of_order;
    out.ignored_input = true;
    return;
  }
  const double elapsed =
      std::max(0.0, static_cast<double>(s.arrival_ns - state.last_heard_ns) * 1e-9);
  const double allowed =
      static_cast<double>(params.seq_jump_margin) + params.max_seq_rate * elapsed;
  if (static_cast<double>(s.seq - state.last_seq) > allowed) {
    ++state.counters.seq_jumps;
    out.ignored_input = true;
    return;
  }
  state.last_seq = s.seq;
  state.last_heard_ns = std::max(state.last_heard_ns, s.arrival_ns);
  state.proxy_seq = s.seq;
  state.echo_stamp_ns = s.stamp_ns;
  state.echo_arrival_ns = s.arrival_ns;
  state.tracking = s.tracking;
  TakeEnergy(params, state, s);
  if (s.tracking) {
    if (state.had_proxy && s.arrival_ns - state.last_tracking_ns > timeout_ns) {
      // Rule 3 seen late: the stream was interrupted for longer than the timeout without a step
      // noticing it (this slave stalled). Resume as after a loss: re-anchor, ramp.
      state.hold_once = true;
      if (!state.was_lost) ++state.counters.proxy_losses;
    }
    state.proxy_position = s.position;
    state.clutch = s.clutch;
    state.last_tracking_ns = std::max(state.last_tracking_ns, s.arrival_ns);
    state.had_proxy = true;
  }
}

// Rule 7: the estimate of this slave's clock a sample carries, and the estimate in use at now.
void TakeClock(const SlaveSupervisorParams& params, SlaveSupervisorState& state,
               const ProxySample& s) noexcept {
  if (!s.clock.valid || s.clock_slave_id != params.slave_id || s.clock_source != state.own_source) {
    return;
  }
  state.proxy_clock = Inverted(s.clock);
  state.proxy_clock_source = s.source_id;
  state.proxy_clock_arrival_ns = s.arrival_ns;
}

ClockEstimate ClockAt(const SlaveSupervisorState& state, std::uint32_t source,
                      std::int64_t now_ns) noexcept {
  ClockEstimate e = state.proxy_clock;
  const double held = static_cast<double>(now_ns - state.proxy_clock_arrival_ns) * 1e-9;
  if (!e.valid || source != state.proxy_clock_source || held > kSlaveClockHold) return {};
  e.uncertainty_ns +=
      static_cast<std::int64_t>(std::ceil(kSlaveClockDriftRate * std::max(0.0, held) * 1e9));
  return e;
}

bool StaleByAge(const SlaveSupervisorState& state, const ProxySample& s, std::int64_t now_ns,
                std::int64_t timeout_ns) noexcept {
  const ClockEstimate e = ClockAt(state, s.source_id, now_ns);
  if (!e.valid) return false;  // Not judged.
  const AgeBounds age = PeerStampAge(e, s.stamp_ns, now_ns);
  return age.lower_ns > timeout_ns || age.upper_ns < -timeout_ns;  // Surely (see rule 7).
}

// Rule 1: lock to the source of `s` (its first sample is accepted as it is).
void Adopt(const SlaveSupervisorParams& params, SlaveSupervisorState& state,
           const ProxySample& s) noexcept {
  state.hold_once = state.counters.adoptions > 0;  // Re-adoption: re-anchor, do not jump.
  ++state.counters.adoptions;
  state.locked = true;
  state.source_id = s.source_id;
  state.last_seq = s.seq;
  state.last_heard_ns = s.arrival_ns;
  state.proxy_seq = s.seq;
  state.echo_stamp_ns = s.stamp_ns;
  state.echo_arrival_ns = s.arrival_ns;
  state.tracking = s.tracking;
  TakeEnergy(params, state, s);
  if (s.tracking) {
    state.proxy_position = s.position;
    state.clutch = s.clutch;
    state.last_tracking_ns = s.arrival_ns;
    state.had_proxy = true;
  }
}

}  // namespace

SlaveSupervisorOutput StepSlaveSupervisor(const SlaveSupervisorParams& params,
                                          const TremorFilterDesign& filter,
                                          SlaveSupervisorState& state,
                                          const SlaveSupervisorInput& input) noexcept {
  SlaveSupervisorOutput out;
  ++state.counters.cycles;
  const std::int64_t timeout_ns =
      static_cast<std::int64_t>(std::llround(params.proxy_timeout * 1e9));
  const int n = input.samples != nullptr ? std::max(0, input.sample_count) : 0;
  // Rule 4, then rule 2 for the locked source first (so that a foreign sample in the same batch
  // cannot take over a source that is still speaking).
  for (int i = 0; i < n; ++i) {
    const ProxySample& s = input.samples[i];
    if (!PlausiblePosition(s.position)) continue;
    if (state.locked && s.source_id == state.source_id) {
      TakeClock(params, state, s);
      if (StaleByAge(state, s, input.now_ns, timeout_ns)) {
        ++state.counters.stale;
        out.ignored_input = true;
        continue;
      }
      TakeLockedSample(params, timeout_ns, state, s, out);
    }
  }
  // Rule 1: a locked source silent for the timeout is released.
  if (state.locked && input.now_ns - state.last_heard_ns > timeout_ns) state.locked = false;
  const bool kept = state.locked;  // Its samples were taken in the first pass.
  for (int i = 0; i < n; ++i) {
    const ProxySample& s = input.samples[i];
    if (!PlausiblePosition(s.position)) {
      ++state.counters.non_finite;
      out.non_finite_input = true;
      continue;
    }
    if (kept && s.source_id == state.source_id) continue;
    if (!state.locked || s.source_id == state.source_id) {  // Not a foreign source's.
      TakeClock(params, state, s);
      if (StaleByAge(state, s, input.now_ns, timeout_ns)) {
        ++state.counters.stale;
        out.ignored_input = true;
        continue;
      }
    }
    if (!state.locked) {
      Adopt(params, state, s);
      continue;
    }
    if (s.source_id == state.source_id) {  // Adopted in this very step: later samples in order.
      TakeLockedSample(params, timeout_ns, state, s, out);
      continue;
    }
    ++state.counters.foreign;
    out.ignored_input = true;
  }

  // Rule 3.
  const bool lost = state.had_proxy && (!state.locked || !state.tracking ||
                                        input.now_ns - state.last_tracking_ns > timeout_ns);
  if (lost && !state.was_lost) ++state.counters.proxy_losses;
  state.was_lost = lost;
  if (!state.had_proxy) {
    out.mode = SlaveMode::kWaitingForProxy;
  } else if (lost) {
    out.mode = SlaveMode::kProxyLost;
  } else {
    out.mode = state.clutch ? SlaveMode::kClutched : SlaveMode::kFollowing;
  }

  SlaveChannelInput channel_input;
  channel_input.proxy_position = state.proxy_position;
  channel_input.proxy_alive = state.had_proxy && !lost && !state.hold_once;
  channel_input.clutch = state.clutch;
  channel_input.slave_position = input.slave_position;
  channel_input.slave_velocity = input.slave_velocity;
  channel_input.dt = input.dt;
  state.hold_once = false;

  // Rule 8: the admittance port between the proxy's position as received and the channel.
  const bool hold = !channel_input.proxy_alive || channel_input.clutch;
  const bool on = params.passivity.controller.enabled;
  double withheld = 0.0, needed = 0.0;
  bool active = false;
  state.port_output = AdmittancePortOutput{};
  if (!hold) {
    if (state.port_holding || !state.port.initialised) {
      // Leaving a hold: x_r restarts on the proxy (the channel re-anchors there) and so do the
      // energies. The first follow proposes nothing: the proxy proposes on this slave's first
      // packet (epoch 0), and a slave that adopted that proposal keeps it.
      const bool first = !state.port.initialised;
      ResetAdmittancePort(state.port, state.proxy_position);
      if (!first && state.energy.epoch != 0) StartEpoch(state.energy);
      state.port_force.setZero();
    }
    const Vec3 copy_before = state.port.position;
    const Vec3 peer_step = state.proxy_position - state.port.target;
    AdmittancePortInput port_in;
    port_in.target = state.proxy_position;
    port_in.port_force = state.port_force;
    port_in.dt = input.dt;
    // The sampled spring (docs/passivity.md): how much the force on x_r changes within a step.
    port_in.port_stiffness = ChannelPortStiffness(params.channel, filter, state.scale);
    const double would_cost = -state.port_force.dot(peer_step);
    needed = std::isfinite(would_cost)
                 ? std::max(0.0, would_cost - std::max(0.0, Budget(state.energy)))
                 : 0.0;
    state.port_output =
        StepAdmittancePort(params.passivity.controller, state.energy, state.port, port_in);
    if (state.port_output.valid) {
      channel_input.proxy_position = state.port_output.position;
      withheld = std::max(
          0.0, state.port_force.dot((state.port_output.position - copy_before) - peer_step));
      active = state.port_output.active;
      ++state.port_steps;
      if (active) ++state.port_active_steps;
    }
  }
  state.withheld_energy += withheld;
  out.passivity_alarm =
      StepInstabilityMonitor(params.passivity.alarm, state.monitor, on ? withheld : needed,
                             on ? active : needed > 0.0, input.dt);
  state.port_holding = hold;

  out.channel = StepSlaveChannel(params.channel, filter, state.scale, state.channel, channel_input);

  // Rule 6.
  if (out.channel.holding) {
    state.ramp = 0.0;
  } else if (params.force_ramp > 0 && input.dt > 0) {
    state.ramp = std::min(1.0, state.ramp + input.dt / params.force_ramp);
  } else {
    state.ramp = 1.0;
  }
  out.channel.force_on_proxy *= state.ramp;
  // Rule 8: the port's force is the one acting on x_r; the proxy gets the force at x_md.
  state.port_force = hold ? Vec3::Zero() : out.channel.force_on_proxy;
  if (!hold && state.port_output.valid) {
    const SlaveCouplingParams& c = params.channel.coupling;
    // The drift spring: the coupling's own stiffness at the proxy, at most drift_stiffness_limit
    // (an explicit spring fed back to the massless proxy a period or more late).
    const Vec3 drift_stiffness =
        ((state.ramp * c.force_scale * c.stiffness) * state.scale.cwiseAbs())
            .cwiseMin(params.drift_stiffness_limit);
    out.channel.force_on_proxy -= drift_stiffness.cwiseProduct(state.port_output.offset);
    // Never more than the channel's own limit on the proxy (force_scale max_force): the proxy's
    // port observes the force it renders, so limiting it here keeps the channel passive.
    const double limit = c.force_scale * params.channel.limits.max_force;
    const double norm = out.channel.force_on_proxy.norm();
    if (norm > limit) out.channel.force_on_proxy *= limit / norm;
  }
  out.passivity = state.port_output;
  out.energy = MakePacket(state.energy);

  if (out.channel.position_limited) ++state.counters.position_limited;
  if (out.channel.speed_limited) ++state.counters.speed_limited;
  if (out.channel.force_limited) ++state.counters.force_limited;
  out.proxy_seq = state.proxy_seq;
  out.proxy_source = state.locked ? state.source_id : 0;
  out.scale = state.scale;
  out.ramp = state.ramp;
  out.clock = ClockAt(state, state.source_id, input.now_ns);
  if (!state.locked) out.clock = ClockEstimate{};
  out.proxy_stamp_ns = state.echo_stamp_ns;
  out.proxy_receive_ns = state.echo_arrival_ns;
  return out;
}

ScaleCommandVerdict TakeScaleCommand(const SlaveSupervisorParams& params,
                                     SlaveSupervisorState& state,
                                     const ScaleCommand& command) noexcept {
  if (command.slave_id != 0 && command.slave_id != params.slave_id) {
    return ScaleCommandVerdict::kNotForThisSlave;
  }
  if (command.revision <= state.command_revision) return ScaleCommandVerdict::kOld;
  state.command_revision = command.revision;
  if (!IsValidMotionScale(command.scale)) {
    ++state.counters.commands_rejected;
    return ScaleCommandVerdict::kBadScale;
  }
  state.scale = command.scale;
  ++state.counters.commands_accepted;
  return ScaleCommandVerdict::kAccepted;
}

}  // namespace teleop::core
