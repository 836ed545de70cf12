# Generated from idl/MasterState.idl: do not edit. Regenerate with
#   cmake --build build --target ros2_msgs_generate && build/tests/ros2_msgs_generate ros2/teleop_msgs/msg
# Master -> proxy, 1 kHz (rt/teleop/master/state). Plain, bounded: fixed-size fields only.
# Units SI; stamps are CLOCK_MONOTONIC nanoseconds of the master's host: no node assumes another's
# clock (docs/dds.md "Clocks").

uint64 seq  # Starts at 1, +1 per sample.
int64 stamp_ns  # Source time, CLOCK_MONOTONIC, ns.
uint32 source_id  # Random per process: a restart is a new source.
float64[3] position  # x_m, m.
float64[3] velocity  # xdot_m, m/s.
float64[3] applied_force  # Force actually rendered by the device, N.
float64[3] hand_force  # Force of the hand on the device, N: measured (a force sensor) or simulated; zero when the device cannot know.
uint8 status  # teleop::dds::MasterStatus.
uint32 buttons  # Bit 0: clutch.
bool force_saturated  # The command exceeded force_limit and was clipped.
uint64 last_command_seq  # Sequence number of the last accepted command.
int64 round_trip_ns  # State stamp echoed by the last accepted command -> its arrival.
uint32 commands_accepted
uint32 rejected_non_finite
uint32 rejected_out_of_order
uint32 rejected_stale
uint32 rejected_foreign  # From another source while the current one is alive.
uint32 watchdog_trips
uint32 command_source_id  # Source whose commands are rendered, 0: none yet.
uint32 candidate_source_id  # Source on adoption trial, 0: none.
bool adopting  # A candidate streams for master.adoption_ms first.
bool resuming  # Force coming back through master.resume_ramp_ms.
uint32 rejected_seq_jump  # seq too far ahead of the source's last: suspicious.
uint32 source_adoptions  # Sources adopted (the first one included).
uint32 adoption_aborts  # Trials dropped (inconsistent stream, old source back).
uint32 commands_superseded  # Accepted, but a newer one came in the same cycle.
uint32 device_errors  # Device read/write calls that failed.
uint32 energy_epoch  # Sender's energy epoch; 0: none yet (a fresh node).
uint32 energy_ack_epoch  # Epoch of the last ForceCommand packet the sender received.
float64 energy_in  # J into the channel at the sender's port this epoch, cumulative.
float64 energy_out  # J out of the channel at the sender's port this epoch, cumulative.
float64 energy_reserve  # J of the master's input kept as its local reserve (not in energy_in): its total input is energy_in + energy_reserve.
float64 passivity_budget  # W_M = E_in(proxy, received) - E_out(master) + reserve, J; < 0: debt.
float64 passivity_damping  # alpha_M added this cycle, N s/m, in [0, passivity.max_damping].
float64 passivity_force_cut  # Force removed along v beyond the damping this cycle, N.
bool passivity_active  # The controller changed the force this cycle.
float64 passivity_dissipated  # J dissipated by the controller since start.
float64 passivity_dissipation_rate  # W, mean over passivity.alarm_window_ms.
float64 passivity_active_duty  # Share of cycles with the controller active or the force saturated, same window.
bool passivity_alarm  # Instability alarm (rate or duty above its limit).
uint32 passivity_alarms  # Times the alarm was raised since start.
uint32 energy_epochs  # Energy epochs started (proposed or adopted).
uint32 energy_rejected_invalid  # Packets with a non-finite or negative energy.
uint32 energy_rejected_decreasing  # Packets with an energy below one already received.
uint32 clock_source_id  # ForceCommand.source_id the estimate is about; 0: no estimate.
int64 clock_offset_ns  # That source's clock minus the master's, ns.
int64 clock_delay_ns  # One-way delay estimate: half the shortest round trip of the filter window, ns.
int64 clock_uncertainty_ns  # Bound of the offset's error, ns; -1: no estimate.
