#include <teleop/core/proxy_supervisor.hpp>

#include <algorithm>
#include <cmath>

namespace teleop::core {

namespace {
std::int64_t ToNs(double seconds) noexcept { return static_cast<std::int64_t>(seconds * 1e9); }
bool FiniteTime(double t) { return std::isfinite(t) && t > 0.0 && t <= 10.0; }
}  // namespace

ProblemList ProxySupervisorParams::Validate() const {
  ProblemList problems;
  problems.Append("engine", engine.Validate());
  problems.Require(FiniteTime(master_timeout), "master_timeout", "a time in (0, 10] s",
                   master_timeout);
  problems.Require(FiniteTime(slave_timeout), "slave_timeout", "a time in (0, 10] s",
                   slave_timeout);
  problems.Require(std::isfinite(nominal_dt) && nominal_dt > 0.0 && nominal_dt <= 1.0, "nominal_dt",
                   "a time in (0, 1] s", nominal_dt);
  problems.Append("passivity", passivity.Validate());
  problems.Append("clock", clock.Validate());
  return problems;
}

namespace {
// Surely older than `limit` (its age's lower bound above it), or surely more than that in the
// future, by the estimate of the sender's clock; false without an estimate (not judged). Surely,
// not maybe: such a sample does not show its sender alive within the timeout, while one that may
// be that old (a long round trip widens the bounds) still does; the device is guarded by the
// master's conservative rule.
bool SurelyStale(const ClockEstimate& peer, std::int64_t stamp_ns, std::int64_t now_ns,
                 std::int64_t limit) noexcept {
  if (!peer.valid) return false;
  const AgeBounds age = PeerStampAge(peer, stamp_ns, now_ns);
  return age.lower_ns > limit || age.upper_ns < -limit;
}
}  // namespace

bool AcceptMasterSample(const ProxySupervisorParams& params, ProxySupervisorState& state,
                        const ProxyMasterSample& sample) noexcept {
  if (sample.clock.valid && sample.clock_source == state.own_source) {
    state.master_clock = Inverted(sample.clock);  // The master's clock minus the proxy's.
    state.master_clock_arrival_ns = sample.arrival_ns;
    if (SurelyStale(state.master_clock, sample.stamp_ns, sample.arrival_ns,
                    ToNs(params.master_timeout))) {
      ++state.master_stale;
      return false;
    }
  }
  return AcceptMasterSample(state, sample);
}

bool AcceptMasterSample(ProxySupervisorState& state, const ProxyMasterSample& sample) noexcept {
  // NaN/Inf, or finite but beyond any device (1e300 overflowed the engine to NaN: wire fuzzing).
  if (!sample.position.allFinite() || !sample.velocity.allFinite() ||
      sample.position.lpNorm<Eigen::Infinity>() > kMaxMasterPosition ||
      sample.velocity.lpNorm<Eigen::Infinity>() > kMaxMasterSpeed) {
    ++state.master_non_finite;
    return false;
  }
  // The source this cycle follows: the tracked master, else the first candidate of the cycle.
  const bool tracking = state.tracking == ProxyTracking::kTracking;
  std::uint32_t followed = 0;
  if (tracking) {
    followed = state.master_source;
  } else if (state.pending) {
    followed = state.pending_sample.source_id;
  }
  if (followed != 0 && sample.source_id != followed) {
    // A second master (or a foreign stream) on the topic: never re-initialises the proxy while
    // the followed master is tracked; it is adopted only once that one was lost.
    ++state.master_foreign;
    state.second_master_source = sample.source_id;
    state.second_master_arrival_ns = sample.arrival_ns;
    return false;
  }
  // Order within one source: seq must rise and the stamp must advance. Against the last stepped
  // sample only while tracking: once lost, the followed source starts afresh, so a spoofed seq or
  // stamp far ahead locks the real stream out for one timeout at most.
  bool have_reference = false;
  std::uint64_t reference_seq = 0;
  std::int64_t reference_stamp = 0;
  if (state.pending) {
    have_reference = true;
    reference_seq = state.pending_sample.seq;
    reference_stamp = state.pending_sample.stamp_ns;
  } else if (tracking) {
    have_reference = true;
    reference_seq = state.master_seq;
    reference_stamp = state.master_stamp_ns;
  }
  if (have_reference && (sample.seq <= reference_seq || sample.stamp_ns <= reference_stamp)) {
    ++state.master_duplicates;
    return false;
  }
  if (state.pending) ++state.master_backlog_dropped;  // Newest only: stale samples not replayed.
  ReceivePacket(state.energy, sample.energy);
  state.pending_sample = sample;
  state.pending = true;
  return true;
}

bool AcceptSlaveSample(const ProxySupervisorParams& params, ProxySupervisorState& state,
                       const ProxySlaveSample& sample) noexcept {
  if (!sample.force_on_proxy.allFinite() ||
      sample.force_on_proxy.lpNorm<Eigen::Infinity>() > kMaxSlaveForce) {
    ++state.slaves_rejected;
    return false;
  }
  int slot = -1;
  for (int i = 0; i < state.slaves_used; ++i) {
    if (state.slaves[static_cast<std::size_t>(i)].slave_id == sample.slave_id) slot = i;
  }
  if (slot < 0) {
    if (state.slaves_used >= kProxySlaveCapacity) {
      ++state.slaves_rejected;  // Table full.
      return false;
    }
    slot = state.slaves_used++;
    ProxySlaveSlot& fresh = state.slaves[static_cast<std::size_t>(slot)];
    fresh.slave_id = sample.slave_id;
    fresh.source_id = 0;
    fresh.arrival_ns = 0;
    fresh.force_on_proxy.setZero();
    fresh.live = false;
    ResetClockSync(fresh.clock);
    fresh.energy = EnergyLink{};
    fresh.port = ImpedancePortOutput{};
    fresh.dissipated = 0.0;
    fresh.port_steps = 0;
    fresh.port_active_steps = 0;
  }
  ProxySlaveSlot& s = state.slaves[static_cast<std::size_t>(slot)];
  // Two processes with one id: the second is ignored while the first is alive (their forces would
  // alternate in the sum); a restarted slave is adopted once the old process is silent.
  if (s.source_id != 0 && sample.source_id != s.source_id &&
      sample.arrival_ns - s.arrival_ns <= ToNs(params.slave_timeout)) {
    ++state.slaves_rejected;
    return false;
  }
  if (sample.source_id != s.source_id) {
    ResetClockSync(s.clock);  // Another process's clock.
    // Nothing the old process sent counts; the new one (epoch 0) adopts this proposal.
    if (s.source_id != 0) StartEpoch(s.energy);
  }
  // An echo of another proxy's state (the slave follows another one) is no exchange with us.
  const bool ours = sample.proxy_source_id == state.own_source;
  const std::int64_t echo = ours ? sample.proxy_stamp_ns : 0;
  StepClockSync(params.clock, s.clock,
                {echo, ours ? sample.proxy_receive_ns : 0, sample.stamp_ns, sample.arrival_ns});
  if (SurelyStale(EstimateClock(params.clock, s.clock, sample.arrival_ns), sample.stamp_ns,
                  sample.arrival_ns, ToNs(params.slave_timeout))) {
    s.source_id = sample.source_id;  // Its clock is learnt, its force not taken.
    ++state.slaves_stale;
    return false;
  }
  s.source_id = sample.source_id;
  s.arrival_ns = sample.arrival_ns;
  s.force_on_proxy = sample.force_on_proxy;
  // Its energy packet is about its channel with the proxy it follows: credited when that is us.
  if (ours) ReceivePacket(s.energy, sample.energy);
  return true;
}

namespace {
// Sum of -force_scale f_slave over the slaves heard within slave_timeout (docs/slave.md).
void CombineSlaves(const ProxySupervisorParams& params, ProxySupervisorState& state,
                   std::int64_t now_ns) noexcept {
  const std::int64_t timeout_ns = ToNs(params.slave_timeout);
  state.slave_force.setZero();
  state.slaves_active = 0;
  state.slaves_lost = 0;
  for (int i = 0; i < state.slaves_used; ++i) {
    ProxySlaveSlot& s = state.slaves[static_cast<std::size_t>(i)];
    const bool live = now_ns - s.arrival_ns <= timeout_ns;
    if (live) {
      state.slave_force += s.force_on_proxy;
      ++state.slaves_active;
    } else {
      ++state.slaves_lost;
      if (s.live) ++state.slave_losses;
    }
    s.live = live;
  }
}

// The proxy's side of each slave channel: one impedance port per live slave on its force at
// the proxy's velocity over the coming step of `dt` s; returns the sum the engine gets, N.
Vec3 StepSlavePorts(const ProxySupervisorParams& params, ProxySupervisorState& state,
                    double dt) noexcept {
  const PassivityParams pc = ProxySlavePortParams(params.passivity.controller, state.proxy_damping);
  const double credit =
      ProxyPortCreditDamping(params.passivity.controller, state.proxy_damping, state.slaves_active);
  const Vec3& v = state.engine.proxy_velocity;
  Vec3 sum = Vec3::Zero();
  double dissipated = 0.0, needed = 0.0;
  bool active = false;
  for (int i = 0; i < state.slaves_used; ++i) {
    ProxySlaveSlot& s = state.slaves[static_cast<std::size_t>(i)];
    s.port = ImpedancePortOutput{};
    if (!s.live) continue;
    const double would_output = dt * s.force_on_proxy.dot(v);
    if (std::isfinite(would_output) && would_output > 0.0) {
      needed += std::clamp(would_output - std::max(0.0, Budget(s.energy)), 0.0, would_output);
    }
    ImpedancePortInput in;
    in.force = s.force_on_proxy;
    in.velocity = v;
    in.dt = dt;
    in.device_damping = credit;
    s.port = StepImpedancePort(pc, s.energy, in);
    if (!s.port.valid) continue;
    sum += s.port.force;
    ++s.port_steps;
    if (s.port.active) ++s.port_active_steps;
    s.dissipated += std::max(0.0, s.port.dissipated);
    dissipated += std::max(0.0, s.port.dissipated);
    active = active || s.port.active;
  }
  const bool on = pc.enabled;
  StepInstabilityMonitor(params.passivity.alarm, state.slave_monitor, on ? dissipated : needed,
                         on ? active : needed > 0.0, dt);
  state.slave_force_rendered = sum;
  return sum;
}

// Epochs of local causes: a fixture switch (every channel).
void FixtureEpochs(ProxySupervisorState& state, FixtureSelection selection) noexcept {
  const bool changed = state.selection_known && selection != state.selection;
  state.selection = selection;
  state.selection_known = true;
  if (!changed) return;
  ++state.fixture_epochs;
  if (state.energy.epoch != 0) StartEpoch(state.energy);
  for (int i = 0; i < state.slaves_used; ++i) {
    EnergyLink& link = state.slaves[static_cast<std::size_t>(i)].energy;
    if (link.epoch != 0) StartEpoch(link);  // A fresh channel waits for its slave's packet.
  }
}
}  // namespace

ProxySupervisorOutput StepProxySupervisor(const ProxySupervisorParams& params,
                                          const GuidanceField& field, FixtureSelection selection,
                                          ProxySupervisorState& state,
                                          std::int64_t now_ns) noexcept {
  EngineWorkspace workspace;
  return StepProxySupervisor(params, field, selection, state, now_ns, workspace);
}

ProxySupervisorOutput StepProxySupervisor(const ProxySupervisorParams& params,
                                          const GuidanceField& field, FixtureSelection selection,
                                          ProxySupervisorState& state, std::int64_t now_ns,
                                          EngineWorkspace& workspace) noexcept {
  ProxySupervisorOutput output;
  const std::int64_t master_timeout_ns = ToNs(params.master_timeout);
  CombineSlaves(params, state, now_ns);
  FixtureEpochs(state, selection);
  state.second_master = state.second_master_source != 0 &&
                        now_ns - state.second_master_arrival_ns <= master_timeout_ns;

  if (!state.pending) {
    if (state.tracking == ProxyTracking::kTracking &&
        now_ns - state.master_arrival_ns > master_timeout_ns) {
      state.tracking = ProxyTracking::kMasterLost;
      state.force_on_master.setZero();
      state.master_buttons = 0;
      ++state.master_losses;
      output.master_lost = true;
    }
    return output;
  }

  const ProxyMasterSample& m = state.pending_sample;
  state.pending = false;
  // A gap longer than the timeout (the master, the network or this process stalled) is a
  // re-appearance: the proxy starts again at the master's newest position, no spike.
  const bool reinitialise = state.tracking != ProxyTracking::kTracking ||
                            m.source_id != state.master_source ||
                            m.arrival_ns - state.master_arrival_ns > master_timeout_ns ||
                            m.stamp_ns - state.master_stamp_ns > master_timeout_ns;
  EngineInput input;
  input.master_position = m.position;
  input.master_velocity = m.velocity;
  input.external_force = state.slave_force;
  if (reinitialise) {
    ResetEngine(state.engine, m.position, selection);
    ResetAdmittancePort(state.port, m.position);
    StartEpoch(state.energy);  // No budget of the channel before this re-initialisation.
    state.port_force.setZero();
    state.proxy_damping = 0.0;
    ++state.master_resets;
    state.tracking = ProxyTracking::kTracking;
    if (m.source_id == state.second_master_source) {
      state.second_master_source = 0;  // The second master is the followed one now.
      state.second_master = false;
    }
    state.master_source = m.source_id;
    input.dt = params.nominal_dt;
    output.reinitialised = true;
  } else {
    // The engine clamps dt to max_step: the only clamp.
    input.dt = static_cast<double>(m.stamp_ns - state.master_stamp_ns) * 1e-9;
    if ((state.master_buttons & 1u) != 0u && (m.buttons & 1u) == 0u) {
      // The clutch released: a new epoch of the master channel (the master adopts it).
      StartEpoch(state.energy);
      ++state.clutch_epochs;
    }
  }
  state.master_seq = m.seq;
  state.master_stamp_ns = m.stamp_ns;
  state.master_arrival_ns = m.arrival_ns;
  state.master_buttons = m.buttons;

  // The proxy's side of the channel: x_r follows x_md as far as the budget pays.
  const Vec3 copy_before = state.port.position;
  const Vec3 target_before = state.port.target;
  AdmittancePortInput port_in;
  port_in.target = m.position;
  port_in.port_force = state.port_force;
  port_in.dt = input.dt;
  port_in.port_stiffness = Vec3::Constant(params.engine.coupling.stiffness);
  port_in.damping_credit = ProxyPortCreditDamping(params.passivity.controller, state.proxy_damping,
                                                  state.slaves_active) *
                           state.engine.proxy_velocity.squaredNorm() *
                           std::clamp(input.dt, 0.0, params.engine.max_step);
  // Off: what the step would output beyond the budget (the monitor reports an active channel).
  const double would_cost = -state.port_force.dot(m.position - target_before);
  const double needed = std::isfinite(would_cost)
                            ? std::max(0.0, would_cost - std::max(0.0, Budget(state.energy)))
                            : 0.0;
  state.port_output =
      StepAdmittancePort(params.passivity.controller, state.energy, state.port, port_in);
  const AdmittancePortOutput& port = state.port_output;
  double withheld = 0.0;
  if (port.valid) {
    const Vec3 taken = port.position - copy_before;
    withheld = std::max(0.0, state.port_force.dot(taken - (m.position - target_before)));
    input.master_position = port.position;
    if ((port.active || port.drift_step > 0.0) && input.dt > 0.0) {
      input.master_velocity = taken / input.dt;  // The copy's own motion.
    }
  }
  state.withheld_energy += withheld;
  const bool on = params.passivity.controller.enabled;
  StepInstabilityMonitor(params.passivity.alarm, state.monitor, on ? withheld : needed,
                         on ? port.active : needed > 0.0, input.dt);

  input.external_force =
      StepSlavePorts(params, state, std::clamp(input.dt, 0.0, params.engine.max_step));
  state.last_output = StepEngine(params.engine, field, selection, state.engine, input, workspace);
  ++state.steps;
  state.port_force = state.last_output.valid ? state.last_output.force_on_master : Vec3::Zero();
  state.proxy_damping = state.last_output.valid ? state.last_output.proxy_damping : 0.0;
  // The coupling force at x_md: the operator feels the drift (core/passivity.hpp).
  state.force_on_master = state.port_force;
  if (state.last_output.valid && port.valid) {
    state.force_on_master -= params.engine.coupling.stiffness * port.offset;
  }
  output.energy = MakePacket(state.energy);
  output.command = true;
  output.force_on_master = state.force_on_master;
  output.master_seq = m.seq;
  output.master_stamp_ns = m.stamp_ns;
  output.master_arrival_ns = m.arrival_ns;
  return output;
}

void OnProxyGuidanceChanged(ProxySupervisorState& state) noexcept {
  OnGuidanceChanged(state.engine);
}

SlaveClockReport ReportSlaveClock(const ProxySupervisorParams& params,
                                  const ProxySupervisorState& state, std::uint64_t turn,
                                  std::int64_t now_ns) noexcept {
  SlaveClockReport r;
  if (state.slaves_used <= 0) return r;
  const ProxySlaveSlot& s =
      state.slaves[static_cast<std::size_t>(turn % static_cast<std::uint64_t>(state.slaves_used))];
  r.slave_id = s.slave_id;
  r.source_id = s.source_id;
  r.clock = EstimateClock(params.clock, s.clock, now_ns);
  return r;
}

SlaveEnergyReport ReportSlaveEnergy(const ProxySupervisorState& state,
                                    std::uint64_t turn) noexcept {
  SlaveEnergyReport r;
  if (state.slaves_used <= 0) return r;
  const ProxySlaveSlot& s =
      state.slaves[static_cast<std::size_t>(turn % static_cast<std::uint64_t>(state.slaves_used))];
  r.slave_id = s.slave_id;
  r.source_id = s.source_id;
  r.packet = MakePacket(s.energy);
  r.budget = Budget(s.energy);
  r.damping = s.port.damping;
  r.active = s.port.active;
  r.dissipated = s.dissipated;
  r.active_share = s.port_steps > 0 ? static_cast<double>(s.port_active_steps) /
                                          static_cast<double>(s.port_steps)
                                    : 0.0;
  return r;
}

}  // namespace teleop::core
