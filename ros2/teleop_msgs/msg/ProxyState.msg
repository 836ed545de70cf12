# Generated from idl/ProxyState.idl: do not edit. Regenerate with
#   cmake --build build --target ros2_msgs_generate && build/tests/ros2_msgs_generate ros2/teleop_msgs/msg
# Proxy -> slaves and monitors, 1 kHz (rt/teleop/proxy/state). Plain, bounded.

uint64 seq
int64 stamp_ns  # CLOCK_MONOTONIC of the proxy's host, ns.
uint32 source_id
uint64 master_seq  # Master sample this state was computed from.
float64[3] position  # x_p, m.
float64[3] velocity  # xdot_p, m/s.
float64 s  # Curve parameter of the closest point, [0, 1].
float64[3] delta_d  # Desired direction (unit or zero).
float64 v_d  # Desired speed, m/s.
float64 k_s  # Speed gain k_S, m/(N s).
float64[3] force_on_master  # f_cm sent to the master, N.
uint8 fixture  # teleop::dds::FixtureCode.
bool speed_guidance
uint8 status  # teleop::dds::ProxyStatus.
uint64 trajectory_revision  # 0: the trajectory of the configuration file.
uint64 fixture_revision
uint32 master_resets  # Re-initialisations at the master's position.
uint32 master_buttons  # MasterState.buttons of that sample, forwarded (bit 0: clutch).
float64[3] slave_force  # Sum of the live slaves' force_on_proxy, N (engine external force).
uint8 slaves_active  # Slaves heard within proxy.slave_timeout_ms.
uint8 slaves_lost  # Slaves heard before, silent for longer than the timeout.
uint32 slave_losses  # Times a slave was declared lost since start.
uint32 slaves_rejected  # Slave samples ignored: non-finite force, table full, or a second process with a live slave's id.
uint32 master_source  # source_id of the master followed (0: none yet).
bool second_master  # Another source on master/state within master_timeout_ms.
uint32 second_master_source  # The last such source heard (0: none ever).
uint32 master_foreign  # Master samples of another source, ignored.
uint32 master_non_finite  # Master samples with a non-finite position or velocity.
uint32 master_duplicates  # Repeated or reordered master samples (seq / stamp not rising).
uint32 master_backlog_dropped  # Older samples superseded by a newer one taken at once (a backlog after a stall is dropped, not replayed).
uint32 master_losses  # Times the master was declared lost.
uint32 slave_samples_dropped  # Slave samples lost in the proxy's intake ring (loop stalled).
uint32 energy_epoch  # Current energy epoch of the master channel at the proxy.
float64 energy_in  # J into the channel at the proxy's port this epoch (its reserve included: the total, not the packet's value).
float64 energy_out  # J out of the channel at the proxy's port this epoch.
float64 passivity_budget  # W_P, J.
float64 passivity_kept  # Share of the master's step along the force kept, [0, 1].
bool passivity_active  # The step was shrunk this cycle.
float64 passivity_drift  # |x_md - x_r|, m: the drift still to compensate.
float64 passivity_active_duty  # Share of steps shrunk, mean over passivity.alarm_window_ms.
float64 passivity_dissipation_rate  # W withheld from the master's steps, same window.
bool passivity_alarm  # Instability alarm.
uint32 passivity_alarms  # Times raised since start.
uint32 energy_epochs
uint32 energy_rejected_invalid
uint32 energy_rejected_decreasing
uint32 clock_slave_id  # slaves[].id the estimate is about; 0: none.
uint32 clock_slave_source_id  # Its process (SlaveState.source_id).
int64 clock_offset_ns  # That slave's clock minus the proxy's, ns.
int64 clock_delay_ns  # One-way delay estimate, ns.
int64 clock_uncertainty_ns  # Bound of the offset's error, ns; -1: no estimate.
uint32 master_stale  # Master samples older than proxy.master_timeout_ms by age.
uint32 slaves_stale  # Slave samples older than proxy.slave_timeout_ms by age.
uint32 energy_slave_id  # slaves[].id the packet is about; 0: none.
uint32 energy_slave_source_id  # Its process (SlaveState.source_id).
uint32 slave_energy_epoch  # Proxy's epoch of that channel; 0: none yet.
uint32 slave_energy_ack_epoch  # Epoch of the last SlaveState packet received from it.
float64 slave_energy_in  # J into the channel at the proxy's port, less its reserve.
float64 slave_energy_out  # J out of the channel at the proxy's port this epoch.
float64 slave_passivity_budget  # W of the proxy's port of that channel, J.
float64 slave_passivity_damping  # alpha on that slave's force at the last step, N s/m.
bool slave_passivity_active  # That port's controller acted at the last step.
float64 slave_passivity_dissipated  # J dissipated by that port since start.
float64 slave_passivity_active_share  # Share of that port's steps with the controller active.
float64 slaves_passivity_active_duty  # Share of steps with a port active, mean over the window.
float64 slaves_passivity_dissipation_rate  # W dissipated by the ports, same window.
bool slaves_passivity_alarm  # Instability alarm of the slave channels.
uint32 slaves_passivity_alarms  # Times raised since start.
uint32 fixture_epochs  # Epochs proposed on a fixture switch (every channel).
uint32 clutch_epochs  # Epochs of the master channel proposed on clutch release.
float64 guidance_tank_energy  # E, J, in [0, engine.guidance_tank.capacity].
float64 guidance_power  # Power of the fixture's force on the tool, W.
float64 guidance_tank_scale  # Share of the fixture's force the tank paid, [0, 1].
