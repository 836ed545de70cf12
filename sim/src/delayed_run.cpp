#include <teleop/sim/delayed_run.hpp>

#include <teleop/core/constants.hpp>
#include <teleop/core/master_plant.hpp>
#include <teleop/core/slave.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace teleop::sim {
namespace {

constexpr double kTwoPi = 2.0 * core::kPi;

// The proxy engine step, called through one wrapper: the engine's workspace is reused every step.
core::EngineOutput StepProxyEngine(const core::EngineParams& params,
                                   const core::GuidanceField& field,
                                   core::FixtureSelection selection, core::EngineState& state,
                                   const core::EngineInput& input,
                                   core::EngineWorkspace& workspace) {
  return core::StepEngine(params, field, selection, state, input, workspace);
}

struct MasterMessage {
  std::uint64_t seq = 0;
  core::Vec3 position = core::Vec3::Zero();
  core::EnergyPacket energy;
};
struct ForceMessage {  // Proxy -> master and slave -> proxy.
  std::uint32_t source = 0;
  std::uint64_t seq = 0;
  core::Vec3 force = core::Vec3::Zero();
  core::EnergyPacket energy;
};
struct PositionMessage {  // Proxy -> slave.
  std::uint32_t source = 0;
  std::uint64_t seq = 0;
  core::Vec3 position = core::Vec3::Zero();
  core::EnergyPacket energy;
};

// Set point of the hand along its axis, m, and its rate, m/s.
void HandSetPoint(const HandParams& hand, double time, double& s, double& rate) {
  const double t = std::max(0.0, time - hand.start_at);
  if (hand.profile == HandParams::Profile::kPush) {
    const double end = hand.push_distance / hand.push_speed;
    s = t < end ? hand.push_speed * t : hand.push_distance;
    rate = t < end ? hand.push_speed : 0.0;
  } else {
    const double end = hand.cycles / hand.frequency;
    const double w = kTwoPi * hand.frequency;
    s = t < end ? hand.amplitude * std::sin(w * t) : 0.0;
    rate = t < end ? hand.amplitude * w * std::cos(w * t) : 0.0;
  }
}

}  // namespace

DelayedRunResult RunDelayed(const SimParams& params, const core::GuidanceField& field,
                            const DelayedRunOptions& options) {
  options.passivity.Validate().ThrowIfAny();
  const core::EngineParams& engine_params = params.proxy.engine;
  engine_params.Validate().ThrowIfAny();
  if (options.with_slave && params.slaves.empty()) {
    throw std::invalid_argument("with_slave: the params have no slave");
  }
  const double T = options.period;
  const core::PassivityParams& pc = options.passivity;
  // The proxy's ports as core::StepProxySupervisor has them: each counts its share of the
  // proxy's own dissipation (proxy_damping_share of B_p, split between the channels), and the
  // damping on a slave's force stays below B_p / 2.
  double proxy_damping = 0.0;  // B_p of the last engine step, N s/m.
  const int live_slaves = options.with_slave ? 1 : 0;
  const double force_limit = params.master.force_limit;
  const double watchdog = params.master.watchdog_ms * 1e-3;
  const double fade = params.master.fade_ms * 1e-3;

  DelayLine<MasterMessage> forward(options.forward);
  DelayLine<ForceMessage> backward(options.backward);
  DelayLine<PositionMessage> slave_forward(options.slave_forward);
  DelayLine<ForceMessage> slave_backward(options.slave_backward);

  DelayedRunResult result;
  const long steps = std::lround(options.duration / T);
  result.samples.reserve(static_cast<std::size_t>(steps) + 1);

  // Master node.
  core::MasterPlantState plant;
  plant.position = params.initial_master_position;
  const core::Vec3 hand_start = plant.position;
  core::EnergyLink& master_link = result.master_link;
  std::uint64_t master_seq = 0;
  std::uint32_t command_source = 0;
  std::uint64_t command_seq = 0;
  bool have_command = false;
  double command_time = 0.0;
  core::Vec3 command = core::Vec3::Zero();
  double device_work = 0.0;

  // Proxy node.
  core::EnergyLink& proxy_link = result.proxy_link;
  core::EnergyLink& proxy_slave_link = result.proxy_slave_link;
  core::EngineState engine;
  core::EngineWorkspace workspace;  // A restarted proxy keeps it: it only saves work.
  core::AdmittancePortState proxy_port;
  std::uint32_t proxy_source = 1;
  std::uint64_t proxy_seq = 0;
  std::uint64_t master_sample_seq = 0;
  bool have_master = false;
  core::Vec3 master_received = core::Vec3::Zero();
  core::Vec3 force_on_master = core::Vec3::Zero();
  core::Vec3 slave_force = core::Vec3::Zero();
  std::uint64_t slave_sample_seq = 0;
  bool restarted = false;

  // Slave node.
  const SimSlaveParams* slave = options.with_slave ? &params.slaves.front() : nullptr;
  core::EnergyLink& slave_link = result.slave_link;
  core::SlaveChannelState channel;
  core::SlavePlantState slave_plant;
  core::AdmittancePortState slave_port;
  core::TremorFilterDesign filter;
  if (slave) {
    slave->supervisor.channel.Validate().ThrowIfAny();
    filter = core::DesignTremorFilter(slave->supervisor.channel.tremor);
    slave_plant.position = slave->initial_position;
  }
  std::uint32_t slave_proxy_source = 0;
  std::uint64_t slave_proxy_seq = 0;
  bool slave_has_proxy = false;
  core::Vec3 proxy_received = core::Vec3::Zero();
  core::Vec3 force_on_proxy = core::Vec3::Zero();
  std::uint64_t slave_seq = 0;
  bool was_clutched = false;

  for (long n = 0; n <= steps; ++n) {
    const double t = static_cast<double>(n) * T;
    DelayedSample sample;
    sample.time = t;

    // ---- Master: take, step, write. ----
    for (const ForceMessage& m : backward.Deliver(t)) {
      if (m.source != command_source) {  // A (re)started proxy: its sequence starts again.
        command_source = m.source;
        command_seq = 0;
      }
      core::ReceivePacket(master_link, m.energy);
      if (m.seq > command_seq) {
        command_seq = m.seq;
        command = m.force;
        command_time = t;
        have_command = true;
      }
    }
    core::Vec3 channel_force = core::Vec3::Zero();
    if (have_command) {
      const double silent = t - command_time;
      const double factor =
          silent <= watchdog ? 1.0
                             : (fade > 0.0 ? std::max(0.0, 1.0 - (silent - watchdog) / fade) : 0.0);
      channel_force = factor * command;
    }
    core::ImpedancePortInput master_in;
    master_in.force = channel_force;
    master_in.velocity = plant.velocity;
    master_in.dt = T;
    master_in.force_limit = force_limit;
    // The master plant's damper is the configuration's (passivity.device_damping).
    master_in.device_damping = params.master_passivity.controller.device_damping;
    const core::ImpedancePortOutput master_out =
        core::StepImpedancePort(pc, master_link, master_in);
    double hs = 0.0, hrate = 0.0;
    HandSetPoint(options.hand, t, hs, hrate);
    core::Vec3 hand_force = core::Vec3::Zero();
    if (options.hand.release_at < 0.0 || t < options.hand.release_at) {
      hand_force = options.hand.stiffness * (hand_start + hs * options.hand.axis - plant.position) +
                   options.hand.damping * (hrate * options.hand.axis - plant.velocity);
    }
    MasterMessage master_msg;
    master_msg.seq = ++master_seq;
    master_msg.position = plant.position;
    master_msg.energy = core::MakePacket(master_link);
    forward.Send(t, master_msg);

    sample.master_position = plant.position;
    sample.master_velocity = plant.velocity;
    sample.device_force = master_out.force;
    sample.hand_force = hand_force;
    sample.master_damping = master_out.damping;
    sample.master_pc_active = master_out.active;

    // ---- Proxy: take, step, write. ----
    if (options.proxy_restart_at >= 0.0 && !restarted && t >= options.proxy_restart_at) {
      restarted = true;  // A new process: nothing of the old one survives.
      proxy_link = core::EnergyLink{};
      proxy_slave_link = core::EnergyLink{};
      engine = core::EngineState{};
      proxy_port = core::AdmittancePortState{};
      ++proxy_source;
      proxy_seq = 0;
      master_sample_seq = 0;
      slave_sample_seq = 0;
      have_master = false;
      force_on_master.setZero();
      slave_force.setZero();
      proxy_damping = 0.0;
    }
    for (const MasterMessage& m : forward.Deliver(t)) {
      core::ReceivePacket(proxy_link, m.energy);
      if (m.seq > master_sample_seq) {
        master_sample_seq = m.seq;
        master_received = m.position;
        have_master = true;
      }
    }
    for (const ForceMessage& m : slave_backward.Deliver(t)) {
      core::ReceivePacket(proxy_slave_link, m.energy);
      if (m.seq > slave_sample_seq) {
        slave_sample_seq = m.seq;
        slave_force = m.force;
      }
    }
    if (have_master) {
      if (!proxy_port.initialised) core::ResetAdmittancePort(proxy_port, master_received);
      core::AdmittancePortInput port_in;
      port_in.target = master_received;
      port_in.port_force = force_on_master;
      port_in.dt = T;
      port_in.port_stiffness = core::Vec3::Constant(engine_params.coupling.stiffness);
      const double credit_damping = core::ProxyPortCreditDamping(pc, proxy_damping, live_slaves);
      port_in.damping_credit = credit_damping * engine.proxy_velocity.squaredNorm() * T;
      const core::Vec3 previous_copy = proxy_port.position;
      const core::AdmittancePortOutput port_out =
          core::StepAdmittancePort(pc, proxy_link, proxy_port, port_in);
      core::EngineInput engine_in;
      engine_in.master_position = port_out.position;
      engine_in.master_velocity = (port_out.position - previous_copy) / T;
      engine_in.dt = T;
      if (slave) {
        core::ImpedancePortInput slave_in;
        slave_in.force = slave_force;
        slave_in.velocity = engine.proxy_velocity;
        slave_in.dt = T;
        slave_in.device_damping = credit_damping;
        const core::ImpedancePortOutput slave_out = core::StepImpedancePort(
            core::ProxySlavePortParams(pc, proxy_damping), proxy_slave_link, slave_in);
        engine_in.external_force = slave_out.force;
        sample.slave_pc_active = slave_out.active;
      }
      const core::EngineOutput engine_out =
          StepProxyEngine(engine_params, field, params.fixture, engine, engine_in, workspace);
      if (engine_out.valid) force_on_master = engine_out.force_on_master;
      proxy_damping = engine_out.valid ? engine_out.proxy_damping : 0.0;
      ForceMessage reply;
      reply.source = proxy_source;
      reply.seq = ++proxy_seq;
      // The coupling force at x_md: the operator feels the drift (core/passivity.hpp).
      reply.force = force_on_master - engine_params.coupling.stiffness * port_out.offset;
      reply.energy = core::MakePacket(proxy_link);
      backward.Send(t, reply);
      if (slave) {
        PositionMessage to_slave;
        to_slave.source = proxy_source;
        to_slave.seq = proxy_seq;
        to_slave.position = engine.proxy_position;
        to_slave.energy = core::MakePacket(proxy_slave_link);
        slave_forward.Send(t, to_slave);
      }
      sample.proxy_pc_active = port_out.active;
      sample.drift = port_out.drift;
    }
    sample.proxy_copy = proxy_port.position;
    sample.proxy_position = engine.proxy_position;

    // ---- Slave: take, step, write. ----
    if (slave) {
      bool new_source = false;
      for (const PositionMessage& m : slave_forward.Deliver(t)) {
        if (m.source != slave_proxy_source) {
          slave_proxy_source = m.source;
          slave_proxy_seq = 0;
          new_source = true;
        }
        core::ReceivePacket(slave_link, m.energy);
        if (m.seq > slave_proxy_seq) {
          slave_proxy_seq = m.seq;
          proxy_received = m.position;
          slave_has_proxy = true;
        }
      }
      const bool clutched = t >= options.clutch_from && t < options.clutch_to;
      core::Vec3 copy = slave_port.position;
      core::Vec3 offset = core::Vec3::Zero();
      if (slave_has_proxy) {
        if (!slave_port.initialised || new_source) {
          core::ResetAdmittancePort(slave_port, proxy_received);
        }
        if (was_clutched && !clutched) {
          // Re-anchored on release: the copy restarts on the proxy, and so do the energies.
          core::ResetAdmittancePort(slave_port, proxy_received);
          core::StartEpoch(slave_link);
        }
        core::AdmittancePortInput port_in;
        port_in.target = proxy_received;
        port_in.port_force = force_on_proxy;
        port_in.dt = T;
        const core::AdmittancePortOutput port_out =
            core::StepAdmittancePort(pc, slave_link, slave_port, port_in);
        copy = port_out.position;
        offset = port_out.offset;
        sample.slave_pc_active = sample.slave_pc_active || port_out.active;
      }
      was_clutched = clutched;
      core::SlaveChannelInput channel_in;
      channel_in.proxy_position = copy;
      channel_in.proxy_alive = slave_has_proxy && !new_source;
      channel_in.clutch = clutched;
      channel_in.slave_position = slave_plant.position;
      channel_in.slave_velocity = slave_plant.velocity;
      channel_in.dt = T;
      const core::SlaveChannelOutput channel_out =
          core::StepSlaveChannel(slave->supervisor.channel, filter,
                                 slave->supervisor.channel.scaling.scale, channel, channel_in);
      force_on_proxy = channel_out.force_on_proxy;
      ForceMessage reply;
      reply.source = 1;
      reply.seq = ++slave_seq;
      // The force at the proxy's position as received (the drift felt), from the second spring's
      // stiffness seen at the proxy, force_scale K_2 S per axis.
      reply.force = force_on_proxy;
      if (!clutched) {
        reply.force -= slave->supervisor.channel.coupling.force_scale *
                       slave->supervisor.channel.coupling.stiffness *
                       slave->supervisor.channel.scaling.scale.cwiseProduct(offset);
      }
      reply.energy = core::MakePacket(slave_link);
      slave_backward.Send(t, reply);
      sample.slave_position = slave_plant.position;
      sample.contact_force =
          core::WallForce(slave->wall, slave_plant.position, slave_plant.velocity);
      core::StepSlavePlant(slave->plant, slave->wall, slave_plant, channel_out.coupling_force, T);
    }

    // ---- Energies (undelayed, for the record). ----
    sample.master_budget = core::Budget(master_link);
    sample.proxy_budget = core::Budget(proxy_link);
    sample.channel_energy =
        master_link.own.in + proxy_link.own.in - master_link.own.out - proxy_link.own.out;
    sample.same_epoch = master_link.epoch == proxy_link.epoch;
    sample.slave_same_epoch = slave_link.epoch == proxy_slave_link.epoch;
    sample.proxy_slave_budget = core::Budget(proxy_slave_link);
    sample.slave_budget = core::Budget(slave_link);
    sample.slave_channel_energy =
        proxy_slave_link.own.in + slave_link.own.in - proxy_slave_link.own.out - slave_link.own.out;

    // ---- The master device advances under the rendered force and the hand. ----
    const core::Vec3 before = plant.position;
    core::StepMasterPlant(params.master_plant, plant, master_out.force + hand_force, T);
    device_work += master_out.force.dot(plant.position - before);
    sample.device_work = device_work;
    result.samples.push_back(sample);
  }
  result.forward = forward.counters();
  result.backward = backward.counters();
  return result;
}

}  // namespace teleop::sim
