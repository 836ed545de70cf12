#include <teleop/config/sim_params.hpp>

#include <algorithm>

namespace teleop::config {

core::MasterSafetyParams MasterSafetyParamsFor(const MasterNodeConfig& m, double device_max_force) {
  core::MasterSafetyParams p;
  p.watchdog_ms = m.watchdog_ms;
  p.fade_ms = m.fade_ms;
  p.force_limit = std::min(m.force_limit, device_max_force);
  p.stale_ms = m.stale_ms;
  p.adoption_ms = m.adoption_ms;
  p.resume_ramp_ms = m.resume_ramp_ms;
  return p;
}

core::ProxySupervisorParams ProxySupervisorParamsFor(const TeleopConfig& config,
                                                     double master_rate_hz) {
  core::ProxySupervisorParams p;
  p.engine = config.engine;
  p.master_timeout = config.proxy.master_timeout_ms * 1e-3;
  p.slave_timeout = config.proxy.slave_timeout_ms * 1e-3;
  p.nominal_dt = 1.0 / master_rate_hz;
  p.passivity = config.passivity;
  return p;
}

core::SlaveSupervisorParams SlaveSupervisorParamsFor(const TeleopConfig& config,
                                                     const SlaveConfig& slave,
                                                     double slave_rate_hz) {
  SlaveNodeConfig node = config.slave;
  node.rate_hz = slave_rate_hz;
  core::SlaveSupervisorParams p;
  p.channel = SlaveChannelParamsFor(slave, node);
  p.slave_id = static_cast<std::uint32_t>(slave.id);
  p.proxy_timeout = config.slave.proxy_timeout_ms * 1e-3;
  p.passivity = config.passivity;  // The slave's side of its channel (docs/passivity.md).
  p.passivity.controller.device_damping = 0.0;  // The master device's: not at this port.
  // The drift springs of all slaves reach the proxy, whose damping is at least the coupling's b,
  // a period or more late: n K_d T / b <= 0.3 keeps that explicit loop stable for up to four
  // periods of delay (a d-period delay allows 2 sin(pi / (2 (2 d + 1))), 0.347 at d = 4), and
  // never stiffer than the proxy-master coupling K_r (docs/passivity.md, "The drift spring").
  const double period = std::max(1.0 / slave_rate_hz, 1.0 / config.master.rate_hz);
  const double slaves = static_cast<double>(std::max<std::size_t>(1, config.slaves.size()));
  p.drift_stiffness_limit =
      std::min(config.engine.coupling.stiffness,
               0.3 * std::max(config.engine.coupling.damping, 1e-3) / (slaves * period));
  return p;
}

sim::SimParams SimParamsFor(const TeleopConfig& config) {
  sim::SimParams p;
  p.period = 1.0 / config.sim.rate_hz;
  p.duration = config.sim.duration;
  p.master_plant = config.master_plant;
  // The simulated device's limit is master.force_limit itself (device/simulated_device.cpp).
  p.master = MasterSafetyParamsFor(config.master, config.master.force_limit);
  p.proxy = ProxySupervisorParamsFor(config, config.sim.rate_hz);
  p.master_passivity = config.passivity;
  p.fixture = config.fixture;
  p.op = config.op;
  p.initial_master_position = config.initial_master_position;
  for (const SlaveConfig& s : config.slaves) {
    sim::SimSlaveParams slave;
    slave.supervisor = SlaveSupervisorParamsFor(config, s, config.sim.rate_hz);
    slave.plant = s.plant;
    slave.wall = s.wall;
    slave.initial_position = s.initial_position;
    p.slaves.push_back(slave);
  }
  return p;
}

sim::ExperimentDevice ExperimentDeviceFor(const TeleopConfig& config) {
  sim::ExperimentDevice d;
  d.engine = config.engine;
  d.master_plant = config.master_plant;
  d.guidance = config.trajectory.guidance;
  d.human_operator = config.human_operator;
  d.rate_hz = config.sim.rate_hz;
  d.force_limit = config.master.force_limit;
  return d;
}

}  // namespace teleop::config
