#pragma once
// MasterSafety: everything the master decides about the force commands it receives, as a pure
// Params / State / Step (no DDS, no clock, no I/O; docs/safety.md "Master command rules").
//
// Each cycle the node hands over the commands that arrived since the previous cycle and the
// cycle's time; the step validates each (non-finite, stale, out-of-order, sequence jump, foreign
// source), locks to one command source, adopts a new source only after a consistent stream of
// `adoption_ms`, runs the watchdog and fade, brings force back through a ramp after any
// interruption (bumpless resumption), saturates to `force_limit` and never outputs a non-finite
// force. Times are CLOCK_MONOTONIC ns of the master's host; a sender's stamps are in the sender's
// clock, never compared with the master's directly: the age of a command is bounded by the echo of
// the master's own state stamp and by the estimated offset of the sender's clock (ClockSync, fed
// by the four timestamps every command carries; docs/safety.md "Staleness by age").

#include <teleop/core/clock_sync.hpp>
#include <teleop/core/types.hpp>

#include <cstddef>
#include <cstdint>

namespace teleop::core {

/// A force command as the master received it (the node converts the wire type to this).
struct MasterCommand {
  Vec3 force = Vec3::Zero();    ///< Force to render on the device, N (any value: validated).
  std::uint64_t seq = 0;        ///< Sequence number of the sender, +1 per command.
  std::int64_t stamp_ns = 0;    ///< Sender's send stamp, ns, in the sender's clock (t3).
  std::uint32_t source_id = 0;  ///< Random per sending process: a restart is a new source.
  std::int64_t arrival_ns = 0;  ///< When it arrived (DDS callback), master's clock, ns (t4).
  /// The master state (MasterState.seq) this command answers; 0: not known (in-process callers;
  /// master_node drops commands that answer none of its states before they get here).
  std::uint64_t answers_seq = 0;
  /// MasterState.stamp_ns of the state it answers, the master's own clock, ns (t1); 0: none.
  std::int64_t answers_stamp_ns = 0;
  /// When the sender received that state, in the sender's clock, ns (t2); 0: not known.
  std::int64_t answers_receive_ns = 0;
};

struct MasterSafetyParams {
  double watchdog_ms = 20.0;  ///< Locked source silent this long: the force fades, ms.
  double fade_ms = 10.0;      ///< Duration of the linear fade to zero, ms (0: at once).
  double force_limit = 3.3;   ///< Largest force norm rendered, N.
  /// A command whose age (in the master's clock, bounded from above: docs/safety.md "Staleness by
  /// age") exceeds this, or that comes from further in the future, is stale, ms.
  double stale_ms = 50.0;
  double adoption_ms = 100.0;    ///< A new source must stream consistently this long, ms.
  double resume_ramp_ms = 30.0;  ///< Ramp from the rendered force to the command, ms.
  /// A gap between accepted commands longer than this (but shorter than the watchdog) is a stall:
  /// the force also comes back through the ramp, ms.
  double stall_ms = 5.0;
  /// Largest forward jump of seq accepted from the locked source; a larger one is suspicious,
  /// rejected and not taken as the new floor (so a spoofed seq 2^64-1 locks nothing out).
  std::uint64_t seq_window = 1000;
  /// The estimator of the commanding source's clock offset (four timestamps per command).
  ClockSyncParams clock;
  ProblemList Validate() const;
};

/// Verdict on one command.
enum class MasterCommandVerdict : std::uint8_t {
  kAccepted,    ///< From the locked source, valid: it is the command (newest of the cycle wins).
  kAdopting,    ///< Valid, from the candidate source: counts towards its adoption, not rendered.
  kNonFinite,   ///< NaN or Inf in the force.
  kStale,       ///< Age above stale_ms, or from the future (see StepMasterSafety).
  kOutOfOrder,  ///< seq not above the last accepted one of its source.
  kSeqJump,     ///< seq more than seq_window above the last accepted one.
  kForeign,     ///< Another source while the locked one is alive (or a candidate is on trial).
};

/// Output state of the master (MasterState.status, dds::MasterStatus has the same codes).
enum class MasterSafetyStatus : std::uint8_t {
  kWaitingForCommand = 0,  ///< No source adopted yet: zero force.
  kCommanded = 1,          ///< Rendering the locked source's newest command (maybe ramping).
  kWatchdogFading = 2,     ///< Locked source silent for watchdog_ms: fading to zero.
  kWatchdogZero = 3,       ///< Fade finished: zero force.
};

struct MasterSafetyCounters {
  std::uint64_t accepted = 0;    ///< Commands accepted from the locked source.
  std::uint64_t superseded = 0;  ///< Accepted, but a newer one came in the same cycle.
  std::uint32_t non_finite = 0, stale = 0, out_of_order = 0, seq_jumps = 0, foreign = 0;
  std::uint32_t watchdog_trips = 0;  ///< Commanded -> fading transitions.
  std::uint32_t saturations = 0;     ///< Cycles whose command was clipped to force_limit.
  std::uint32_t adoptions = 0;       ///< Sources adopted (the first one included).
  std::uint32_t adoption_aborts =
      0;                            ///< Candidates dropped (invalid command, gap, old source back).
  std::uint32_t resumptions = 0;    ///< Ramps started (resume, stall, adoption).
  std::uint32_t output_guards = 0;  ///< Non-finite outputs replaced by zero (never expected).
};

/// Who the DDS callback may let into the node's command ring (a cheap pre-filter; the step
/// re-validates everything).
struct MasterAdmission {
  bool all = true;              ///< No source locked or on trial: anyone may start one.
  std::uint32_t source_id = 0;  ///< The locked source (when `has_source`).
  bool has_source = false;
  std::uint32_t candidate_id = 0;  ///< The candidate on trial (when `has_candidate`).
  bool has_candidate = false;
};

struct MasterSafetyState {
  // Locked source.
  bool locked = false;
  std::uint32_t source_id = 0;
  std::uint64_t last_seq = 0;
  std::int64_t last_accepted_ns = 0;
  Vec3 commanded = Vec3::Zero();  ///< Newest accepted command, N (unsaturated).
  // Candidate source on trial.
  bool adopting = false;
  std::uint32_t candidate_id = 0;
  std::uint64_t candidate_seq = 0;
  std::uint64_t candidate_answers = 0;  ///< answers_seq of its last command.
  std::int64_t candidate_since_ns = 0, candidate_last_ns = 0;
  // Output.
  MasterSafetyStatus status = MasterSafetyStatus::kWaitingForCommand;
  Vec3 output = Vec3::Zero();     ///< Force rendered in the previous cycle, N.
  Vec3 fade_from = Vec3::Zero();  ///< Output when the watchdog tripped, N.
  bool ramping = false;
  Vec3 ramp_from = Vec3::Zero();  ///< Output when the ramp started, N.
  std::int64_t ramp_start_ns = 0;
  MasterSafetyCounters counters;
  // The clock of the source whose commands feed the estimator: the locked source while it is
  // alive, else the candidate, else the sender of the command (reset when it changes).
  std::uint32_t clock_source = 0;
  ClockSyncState clock;
};

struct MasterSafetyOutput {
  Vec3 force = Vec3::Zero();  ///< Force to render, N: finite, norm <= force_limit, always.
  MasterSafetyStatus status = MasterSafetyStatus::kWaitingForCommand;
  bool saturated = false;              ///< The command was clipped to force_limit.
  bool ramping = false;                ///< Coming back through the resume ramp.
  bool adopting = false;               ///< A candidate source is on trial.
  std::uint32_t source_id = 0;         ///< Commanding (locked) source, 0: none.
  std::uint32_t candidate_id = 0;      ///< Candidate on trial, 0: none.
  std::uint64_t last_command_seq = 0;  ///< seq of the newest accepted command.
  /// Index into this cycle's commands of the one that is now the command, -1: none this cycle.
  int accepted_index = -1;
  MasterAdmission admission;  ///< For the node's DDS callback pre-filter.
  /// The estimate of clock_source's clock (its clock minus the master's) at now (MasterState).
  ClockEstimate clock;
  std::uint32_t clock_source = 0;  ///< Source the estimate is about, 0: none.
};

/// The staleness rule, at `now_ns` (master's clock), for a command stamped in its sender's clock.
/// Upper bounds of its age: now - answers_stamp_ns (the echo of the master's own state: the
/// command was sent after that state, so no clock assumption) and, with a valid `estimate` of the
/// sender's clock, now - (stamp_ns - offset) + uncertainty. Stale when every bound known exceeds
/// stale_ms, when the estimate puts it more than stale_ms in the future (lower bound < -stale_ms),
/// or when it echoes a stamp after now. With neither an echo nor an estimate (in-process callers
/// that share the master's clock) |now - stamp_ns| > stale_ms, as on one host.
bool IsStaleCommand(const MasterCommand& command, const ClockEstimate* estimate,
                    std::int64_t now_ns, std::int64_t stale_ns) noexcept;

/// One cycle at `now_ns`: `commands[0..count)` are those that arrived since the previous cycle,
/// oldest first. Each is validated and counted; of the accepted ones only the newest counts (a
/// backlog queued during a stall is never replayed). Allocation-free.
MasterSafetyOutput StepMasterSafety(const MasterSafetyParams& params, MasterSafetyState& state,
                                    const MasterCommand* commands, std::size_t count,
                                    std::int64_t now_ns) noexcept;

/// The DDS callback's pre-filter at arrival time `now_ns`: kNonFinite, kStale or kForeign for a
/// command to drop (and count) before it takes ring space, kAccepted to let it through. kStale
/// here only for an echo after now or, without an echo, |now - stamp| > stale_ms (the callback
/// has no clock estimate; the step judges the age).
MasterCommandVerdict PrefilterMasterCommand(const MasterSafetyParams& params,
                                            const MasterAdmission& admission,
                                            const MasterCommand& command,
                                            std::int64_t now_ns) noexcept;

}  // namespace teleop::core
