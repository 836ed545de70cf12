# Generated from idl/SlaveState.idl: do not edit. Regenerate with
#   cmake --build build --target ros2_msgs_generate && build/tests/ros2_msgs_generate ros2/teleop_msgs/msg
# Slave -> proxy and monitors (rt/teleop/slave/state), slave.rate_hz. Plain, bounded.

uint64 seq
int64 stamp_ns  # CLOCK_MONOTONIC of the slave's host, ns.
uint32 source_id  # Random per process.
uint32 slave_id  # The `slaves[].id` this node runs (>= 1).
uint64 proxy_seq  # Last valid proxy state received, any status (0: none yet).
float64[3] position  # Tool position x_s, m.
float64[3] velocity  # m/s.
float64[3] contact_force  # Contact force of the environment on the tool, N.
float64[3] target  # Scaled, filtered, limited target of the second spring, m.
float64[3] coupling_force  # Second spring's force on the slave, N (limited).
float64[3] force_on_proxy  # -force_scale * coupling_force, N; zero while holding.
float64[3] scale  # Motion scale commanded (configuration or slave/command), per axis.
uint8 status  # teleop::dds::SlaveStatus.
uint8 flags  # teleop::dds::SlaveFlags bits (limits, clutch).
uint32 proxy_source_id  # ProxyState source followed (locked), 0: none.
uint64 proxy_foreign  # ProxyState samples of another source ignored.
uint64 proxy_out_of_order  # Of the locked source: seq not above the last, or too far ahead.
int64 proxy_stamp_ns  # ProxyState.stamp_ns of the last accepted state of proxy_source_id (t1), 0: none.
int64 proxy_receive_ns  # When this slave received it, slave's clock, ns (t2).
int64 clock_offset_ns  # The proxy's clock minus this slave's, ns.
int64 clock_delay_ns  # One-way delay estimate, ns.
int64 clock_uncertainty_ns  # Bound of the offset's error, ns; -1: no estimate.
uint64 proxy_stale  # Proxy samples of the locked source older than slave.proxy_timeout_ms by age.
uint32 energy_epoch  # Sender's energy epoch; 0: none yet (a fresh node).
uint32 energy_ack_epoch  # Epoch of the last ProxyState packet for this slave received.
float64 energy_in  # J into the channel at the slave's port this epoch, less its reserve.
float64 energy_out  # J out of the channel at the slave's port this epoch.
float64 energy_reserve  # J of the slave's input kept as its local reserve.
float64 passivity_budget  # W_S = E_in(proxy, received) - E_out(slave) + reserve, J.
float64 passivity_kept  # Share of the proxy's step along the force kept, [0, 1].
bool passivity_active  # The step was shrunk this cycle.
float64 passivity_drift  # |x_md - x_r|, m: the drift still to compensate.
float64 passivity_active_duty  # Share of cycles shrunk, mean over passivity.alarm_window_ms.
float64 passivity_dissipation_rate  # W withheld from the proxy's steps, same window.
bool passivity_alarm  # Instability alarm.
uint32 passivity_alarms  # Times raised since start.
uint32 energy_epochs  # Energy epochs started (proposed or adopted).
uint32 energy_rejected_invalid  # Packets with a non-finite or negative energy.
uint32 energy_rejected_decreasing  # Packets with an energy below one already received.
