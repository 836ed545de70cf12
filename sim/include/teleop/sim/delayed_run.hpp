#pragma once
// The delayed lockstep run: a simulated master (eq. 10) held by a spring-damper hand, the
// master-proxy channel through a DelayLine both ways, the proxy engine (core::StepEngine), and
// optionally one slave with its wall (core/slave.hpp) through a second delayed channel, with
// time-domain passivity (core/passivity.hpp) on both channels or observers only. Deterministic:
// fixed period, seeded links. Each node's step is the take -> Step -> write a node would do.

#include <teleop/core/engine.hpp>
#include <teleop/core/guidance_field.hpp>
#include <teleop/core/passivity.hpp>
#include <teleop/sim/delay_line.hpp>
#include <teleop/sim/sim_params.hpp>

#include <vector>

namespace teleop::sim {

/// The operator's hand: a spring-damper to a set point moving along `axis`,
///   f_h = stiffness (x_h(t) - x_m) + damping (v_h(t) - v_m),   x_h(t) = start + axis s(t),
/// and f_h = 0 once released (the hand lets go).
struct HandParams {
  core::Vec3 axis = core::Vec3::UnitX();  ///< Unit.
  double stiffness = 200.0;               ///< N/m.
  double damping = 2.0;                   ///< N s/m.
  enum class Profile {
    kPush,  ///< s(t) = push_speed t up to push_distance, then held.
    kSine   ///< s(t) = amplitude sin(2 pi f t) for `cycles` periods, then 0 (held still).
  };
  Profile profile = Profile::kPush;
  double push_speed = 0.1;      ///< m/s.
  double push_distance = 0.03;  ///< m.
  double amplitude = 0.05;      ///< m.
  double frequency = 1.0;       ///< Hz.
  double cycles = 2.0;
  double start_at = 0.0;     ///< s(t) starts moving at this time (the link is up), s.
  double release_at = -1.0;  ///< s; < 0: never.
};

struct DelayedRunOptions {
  double duration = 5.0;      ///< s.
  double period = 0.001;      ///< T, s (every node, lockstep).
  LinkParams forward;         ///< Master -> proxy.
  LinkParams backward;        ///< Proxy -> master.
  bool with_slave = false;    ///< The params' first slave, with its wall, behind a second link.
  LinkParams slave_forward;   ///< Proxy -> slave.
  LinkParams slave_backward;  ///< Slave -> proxy.
  /// passivity.enabled = false: observers only. Its device_damping is not used: the master
  /// plant's credited damping is params.master_passivity's (passivity.device_damping).
  core::PassivityParams passivity;
  HandParams hand;
  /// s; >= 0: the proxy restarts then (fresh engine, fresh energy link, new source).
  double proxy_restart_at = -1.0;
  /// s; [press, release) of the clutch: the slave holds, and starts a new epoch on release.
  double clutch_from = -1.0, clutch_to = -1.0;
};

/// One row per period, at the start of the period (before the plants advance).
struct DelayedSample {
  double time = 0.0;                                ///< s.
  core::Vec3 master_position = core::Vec3::Zero();  ///< x_m, m.
  core::Vec3 master_velocity = core::Vec3::Zero();  ///< v_m, m/s.
  core::Vec3 device_force = core::Vec3::Zero();     ///< Rendered on the master, N.
  core::Vec3 hand_force = core::Vec3::Zero();       ///< f_h, N.
  core::Vec3 proxy_copy = core::Vec3::Zero();       ///< x_r (proxy's copy of x_m), m.
  core::Vec3 proxy_position = core::Vec3::Zero();   ///< x_p, m.
  core::Vec3 slave_position = core::Vec3::Zero();   ///< m.
  core::Vec3 contact_force = core::Vec3::Zero();    ///< Wall on the slave, N.
  double master_damping = 0.0;                      ///< alpha_M, N s/m.
  bool master_pc_active = false;
  bool proxy_pc_active = false;        ///< Master channel, admittance side.
  bool slave_pc_active = false;        ///< Either side of the slave channel.
  bool proxy_slave_pc_active = false;  ///< The proxy's (impedance) side of the slave channel.
  double drift = 0.0;                  ///< |x_md - x_r| at the proxy, m.
  double master_budget = 0.0;          ///< W_M, J.
  double proxy_budget = 0.0;           ///< W_P, J.
  /// Master channel energy E_in^M + E_in^P - E_out^M - E_out^P (undelayed, same epoch), J.
  double channel_energy = 0.0;
  double proxy_slave_budget = 0.0;    ///< W at the proxy's slave port, J.
  double slave_budget = 0.0;          ///< W at the slave, J.
  double slave_channel_energy = 0.0;  ///< J.
  /// Work the device did on the hand and mass since t = 0, J (exact for the held force).
  double device_work = 0.0;
  bool same_epoch = true;        ///< Master and proxy links in the same epoch.
  bool slave_same_epoch = true;  ///< The two ends of the slave channel in the same epoch.
};

struct DelayedRunResult {
  std::vector<DelayedSample> samples;
  core::EnergyLink master_link, proxy_link, proxy_slave_link, slave_link;  ///< At the end.
  LinkCounters forward, backward;
};

/// Runs `options.duration` s of the params' engine (params.proxy.engine), fixture, master plant,
/// master force limit, watchdog and fade (and first slave) on `field`. params.period is not used
/// (options.period is). Throws on invalid parameters. config::SimParamsFor converts a file.
DelayedRunResult RunDelayed(const SimParams& params, const core::GuidanceField& field,
                            const DelayedRunOptions& options);

}  // namespace teleop::sim
