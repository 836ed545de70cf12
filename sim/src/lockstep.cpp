#include <teleop/sim/lockstep.hpp>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace teleop::sim {

namespace {

// Source ids of the simulated processes (random per process in the nodes).
constexpr std::uint32_t kMasterSource = 0x6d617374u, kProxySource = 0x70726f78u;
constexpr std::uint32_t kSlaveSource = 0x736c0000u;
// The clock of every node starts here (a stamp of 0 reads as "none" in places), ns.
constexpr std::int64_t kClockStartNs = 1'000'000'000;
// proxy_node publishes its state at 10 Hz while it sends no command.
constexpr std::int64_t kIdlePublishNs = 100'000'000;
// Longest start-up (discovery and adoption) before the constructor gives up, s.
constexpr double kMaxStartup = 10.0;
// Largest clock offset of a node, s (11.6 days; the clocks stay far from the stamps' range).
constexpr double kMaxClockOffset = 1e6;

std::int64_t OffsetNs(double seconds) noexcept {
  return static_cast<std::int64_t>(std::llround(seconds * 1e9));
}

}  // namespace

core::ProblemList SimParams::Validate() const {
  core::ProblemList p;
  p.Require(std::isfinite(period) && period > 0.0 && period <= 0.1, "period",
            "a period in (0, 0.1] s", period);
  p.Require(std::isfinite(duration) && duration >= 0.0, "duration", "a duration >= 0 s", duration);
  p.Append("master_plant", master_plant.Validate());
  p.Append("master", master.Validate());
  p.Append("proxy", proxy.Validate());
  p.Append("master_passivity", master_passivity.Validate());
  p.Require(initial_master_position.allFinite(), "initial_position", "a finite position (m)",
            core::FormatVector(initial_master_position));
  p.Require(static_cast<int>(slaves.size()) <= kMaxSimSlaves, "slaves",
            "at most " + std::to_string(kMaxSimSlaves) + " entries",
            static_cast<double>(slaves.size()));
  for (std::size_t i = 0; i < slaves.size(); ++i) {
    const SimSlaveParams& s = slaves[i];
    const std::string key = "slaves[" + std::to_string(i) + "]";
    p.Append(key + ".supervisor", s.supervisor.Validate());
    p.Append(key + ".plant", s.plant.Validate());
    p.Append(key + ".wall", s.wall.Validate());
    p.Require(!s.supervisor.channel.tremor.enabled ||
                  std::abs(s.supervisor.channel.tremor.sample_rate * period - 1.0) < 1e-9,
              key + ".supervisor.channel.tremor.sample_rate", "1 / period (the slave's rate)",
              s.supervisor.channel.tremor.sample_rate);
  }
  auto link = [&p](const SimLink& l, const char* key) {
    if (!l.ideal) p.Append(key, l.params.Validate());
  };
  link(links.master_to_proxy, "links.master_to_proxy");
  link(links.proxy_to_master, "links.proxy_to_master");
  link(links.proxy_to_slave, "links.proxy_to_slave");
  link(links.slave_to_proxy, "links.slave_to_proxy");
  auto offset = [&p](double v, const std::string& key) {
    p.Require(std::isfinite(v) && std::abs(v) <= kMaxClockOffset, key,
              "a clock offset in [-1e6, 1e6] s", v);
  };
  offset(master_clock_offset, "master_clock_offset");
  offset(proxy_clock_offset, "proxy_clock_offset");
  for (std::size_t i = 0; i < slaves.size(); ++i) {
    offset(slaves[i].clock_offset, "slaves[" + std::to_string(i) + "].clock_offset");
  }
  return p;
}

template <typename Message>
LockstepSimulation::Link<Message>::Link(const SimLink& link, std::uint64_t seed_offset) {
  if (!link.ideal) {
    LinkParams params = link.params;
    params.seed += seed_offset;
    line_.emplace(params);
  }
  pending_.reserve(64);
  due_.reserve(64);
}

template <typename Message>
void LockstepSimulation::Link<Message>::Send(double now, const Message& message) {
  if (line_) {
    line_->Send(now, message);
  } else {
    pending_.push_back(message);
  }
}

template <typename Message>
const std::vector<Message>& LockstepSimulation::Link<Message>::Deliver(double now) {
  if (line_) return line_->Deliver(now);
  due_.swap(pending_);
  pending_.clear();
  return due_;
}

LockstepSimulation::Slave::Slave(const SimSlaveParams& p, const SimLinks& links, int index)
    : params(p),
      from_proxy(links.proxy_to_slave, static_cast<std::uint64_t>(2 * index)),
      to_proxy(links.slave_to_proxy, static_cast<std::uint64_t>(2 * index + 1)),
      source_id(kSlaveSource + static_cast<std::uint32_t>(index)) {
  filter = core::DesignTremorFilter(params.supervisor.channel.tremor);
  core::ResetSlaveSupervisor(params.supervisor, supervisor);
  supervisor.own_source = source_id;
  plant.position = params.initial_position;
  commands.reserve(16);
}

LockstepSimulation::LockstepSimulation(const SimParams& params,
                                       std::shared_ptr<const core::GuidanceField> field)
    : params_((params.Validate().ThrowIfAny(), params)),
      field_(std::move(field)),
      selection_(params.fixture),
      operator_(params.op, field_),
      master_to_proxy_(params.links.master_to_proxy, 0),
      proxy_to_master_(params.links.proxy_to_master, 0) {
  if (!field_) throw core::ParameterError({"trajectory: no guidance field given"});
  plant_.position = params_.initial_master_position;
  proxy_.own_source = kProxySource;
  batch_.reserve(256);
  packets_.reserve(256);
  arrived_.reserve(256);
  slaves_.reserve(params_.slaves.size());
  for (std::size_t i = 0; i < params_.slaves.size(); ++i) {
    slaves_.emplace_back(params_.slaves[i], params_.links, static_cast<int>(i));
  }
  // Start-up: the processes run, the master holds still until it adopts the proxy's commands.
  const long limit = std::lround(kMaxStartup / params_.period);
  while (!engaged_ && tick_ < limit) first_ = StepPeriod();
  if (!engaged_) {
    throw std::runtime_error("lockstep simulation: the master adopted no command source within " +
                             core::FormatNumber(kMaxStartup) + " s (links lose everything?)");
  }
}

std::int64_t LockstepSimulation::NowNs() const noexcept {
  return kClockStartNs +
         static_cast<std::int64_t>(std::llround(static_cast<double>(tick_) * params_.period * 1e9));
}

double LockstepSimulation::time() const noexcept {
  return first_pending_ ? 0.0 : static_cast<double>(tick_ - engaged_tick_) * params_.period;
}

SimSample LockstepSimulation::Step() noexcept {
  if (first_pending_) {  // The period in which the loop closed (run by the constructor).
    first_pending_ = false;
    return first_;
  }
  return StepPeriod();
}

void LockstepSimulation::SendScaleCommand(const core::ScaleCommand& command) noexcept {
  for (Slave& s : slaves_) {
    if (s.commands.size() < s.commands.capacity()) s.commands.push_back(command);
  }
}

void LockstepSimulation::StopSlave(int index) noexcept {
  if (index >= 0 && index < slave_count()) slaves_[static_cast<std::size_t>(index)].stopped = true;
}

void LockstepSimulation::ResumeSlave(int index) noexcept {
  if (index >= 0 && index < slave_count()) slaves_[static_cast<std::size_t>(index)].stopped = false;
}

SimSample LockstepSimulation::StepPeriod() noexcept {
  const double T = params_.period;
  const double t = static_cast<double>(tick_) * T;  // Link time.
  // Each node's clock: the link's time plus its own offset.
  const std::int64_t now = NowNs() + OffsetNs(params_.master_clock_offset);
  const double op_time = static_cast<double>(tick_ - engaged_tick_) * T;
  SimSample sample;

  // 1. Master: read the device (the buttons of the hand once the loop is closed), write state.
  core::ProxyMasterSample state;
  state.position = plant_.position;
  state.velocity = plant_.velocity;
  state.seq = ++master_seq_;
  state.stamp_ns = now;
  state.source_id = kMasterSource;
  state.energy = master_packet_;
  state.buttons = engaged_ ? operator_.Buttons(op_time) : 0u;
  state.clock = master_clock_;  // The estimate of the previous cycle, as MasterState carries it.
  state.clock_source = master_clock_source_;
  master_to_proxy_.Send(t, state);

  // 2. Proxy.
  StepProxy(t, NowNs() + OffsetNs(params_.proxy_clock_offset));

  // 3. Slaves.
  for (Slave& s : slaves_) StepSlave(s, t, NowNs() + OffsetNs(s.params.clock_offset));

  // 4. Master: take the commands (the DDS callback's pre-filter, then the ring), step, render.
  batch_.clear();
  packets_.clear();
  for (const Command& arrived : proxy_to_master_.Deliver(t)) {
    core::MasterCommand c = arrived.command;
    c.arrival_ns = now;
    const core::MasterCommandVerdict v =
        core::PrefilterMasterCommand(params_.master, admission_, c, now);
    if (v == core::MasterCommandVerdict::kAccepted && batch_.size() < batch_.capacity()) {
      batch_.push_back(c);
      packets_.push_back({c.source_id, arrived.energy});
    }
  }
  const core::MasterSafetyOutput out =
      core::StepMasterSafety(params_.master, safety_, batch_.data(), batch_.size(), now);
  admission_ = out.admission;
  master_clock_ = out.clock;
  master_clock_source_ = out.clock_source;
  // The master's passivity port after MasterSafety, as master_node runs it.
  core::MasterPassivityInput passivity_in;
  passivity_in.packets = packets_.data();
  passivity_in.packet_count = packets_.size();
  passivity_in.source_id = out.source_id;
  passivity_in.force = out.force;
  passivity_in.velocity = plant_.velocity;
  passivity_in.dt = T;
  passivity_in.force_limit = params_.master.force_limit;
  const core::MasterPassivityOutput tdpa =
      core::StepMasterPassivity(params_.master_passivity, master_passivity_, passivity_in);
  master_packet_ = tdpa.packet;
  const core::Vec3 rendered = tdpa.port.valid ? tdpa.port.force : core::Vec3::Zero();
  if (!engaged_ && out.source_id != 0) {
    engaged_ = true;  // The operator's clock starts in the period the loop closed.
    engaged_tick_ = tick_;
  }
  sample.time = static_cast<double>(tick_ - engaged_tick_) * T;
  if (engaged_) {
    sample.hand_force = operator_.HandForce({sample.time, plant_.position, plant_.velocity});
  }
  sample.master_position = plant_.position;
  sample.master_velocity = plant_.velocity;
  sample.proxy_position = proxy_.engine.proxy_position;
  sample.proxy_velocity = proxy_.engine.proxy_velocity;
  sample.coupling_force = rendered;
  sample.engine = proxy_.last_output;
  sample.master_status = out.status;
  sample.saturated = out.saturated;
  sample.tracking = proxy_.tracking;
  sample.buttons = state.buttons;
  // The device renders the force over the period; it holds still until the loop closed.
  if (engaged_) {
    core::StepMasterPlant(params_.master_plant, plant_, rendered + sample.hand_force, T);
  }
  ++tick_;
  return sample;
}

void LockstepSimulation::StepProxy(double t, std::int64_t now) noexcept {
  for (core::ProxyMasterSample m : master_to_proxy_.Deliver(t)) {
    m.arrival_ns = now;
    core::AcceptMasterSample(params_.proxy, proxy_, m);
  }
  for (Slave& s : slaves_) {
    for (core::ProxySlaveSample m : s.to_proxy.Deliver(t)) {
      m.arrival_ns = now;
      core::AcceptSlaveSample(params_.proxy, proxy_, m);
    }
  }
  const core::ProxySupervisorOutput step =
      core::StepProxySupervisor(params_.proxy, *field_, selection_, proxy_, now, workspace_);
  if (step.command) {
    core::MasterCommand c;
    c.force = step.force_on_master;
    c.seq = ++command_seq_;
    c.stamp_ns = now;
    c.source_id = kProxySource;
    c.answers_seq = step.master_seq;  // As proxy_node echoes master_seq, its stamp and arrival.
    c.answers_stamp_ns = step.master_stamp_ns;
    c.answers_receive_ns = step.master_arrival_ns;
    proxy_to_master_.Send(t, Command{c, step.energy});
  } else if (now - last_idle_publish_ns_ <= kIdlePublishNs) {
    return;  // No command, and the idle state went out less than 100 ms ago.
  } else {
    last_idle_publish_ns_ = now;
  }
  core::ProxySample p;
  p.position = proxy_.engine.proxy_position;
  p.seq = ++proxy_state_seq_;
  p.stamp_ns = now;
  p.source_id = kProxySource;
  p.tracking = proxy_.tracking == core::ProxyTracking::kTracking;
  p.clutch = (proxy_.master_buttons & 1u) != 0u;
  const core::SlaveClockReport clock =
      core::ReportSlaveClock(params_.proxy, proxy_, proxy_state_seq_, now);
  p.clock = clock.clock;
  p.clock_slave_id = clock.clock.valid ? clock.slave_id : 0u;
  p.clock_source = clock.clock.valid ? clock.source_id : 0u;
  // One slave channel's energy packet per state, in the same turn (as proxy_node sends it).
  const core::SlaveEnergyReport energy = core::ReportSlaveEnergy(proxy_, proxy_state_seq_);
  p.energy = energy.packet;
  p.energy_slave_id = energy.slave_id;
  p.energy_source = energy.source_id;
  for (Slave& s : slaves_) s.from_proxy.Send(t, p);
}

void LockstepSimulation::StepSlave(Slave& s, double t, std::int64_t now) noexcept {
  s.sample.running = !s.stopped;
  if (s.stopped) return;  // Its messages wait in the links (a stalled process's backlog).
  for (const core::ScaleCommand& c : s.commands) {
    core::TakeScaleCommand(s.params.supervisor, s.supervisor, c);
  }
  s.commands.clear();
  arrived_.clear();
  for (core::ProxySample p : s.from_proxy.Deliver(t)) {
    p.arrival_ns = now;
    if (arrived_.size() < arrived_.capacity()) arrived_.push_back(p);
  }
  core::SlaveSupervisorInput in;
  in.samples = arrived_.data();
  in.sample_count = static_cast<int>(arrived_.size());
  in.slave_position = s.plant.position;
  in.slave_velocity = s.plant.velocity;
  in.now_ns = now;
  in.dt = params_.period;
  const core::SlaveSupervisorOutput out =
      core::StepSlaveSupervisor(s.params.supervisor, s.filter, s.supervisor, in);
  core::StepSlavePlant(s.params.plant, s.params.wall, s.plant, out.channel.coupling_force,
                       params_.period);
  if (!s.plant.position.allFinite() || !s.plant.velocity.allFinite()) {
    // slave_node's guard (cannot happen with validated parameters): restart at rest.
    s.plant = core::SlavePlantState{};
    s.plant.position = out.channel.target;
  }
  s.sample.position = s.plant.position;
  s.sample.velocity = s.plant.velocity;
  s.sample.contact_force = s.plant.contact_force;
  s.sample.out = out;
  core::ProxySlaveSample m;
  m.slave_id = s.params.supervisor.slave_id;
  m.source_id = s.source_id;
  m.force_on_proxy = out.channel.force_on_proxy;
  m.stamp_ns = now;
  m.proxy_stamp_ns = out.proxy_stamp_ns;
  m.proxy_receive_ns = std::min(out.proxy_receive_ns, now);
  m.proxy_source_id = out.proxy_source;
  m.energy = out.energy;
  s.to_proxy.Send(t, m);
}

}  // namespace teleop::sim
