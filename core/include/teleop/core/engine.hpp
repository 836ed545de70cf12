#pragma once
// The proxy / fixture engine: one step per master sample. Params / State / Step: the parameters
// are immutable and validated, the state is preallocated, Step allocates nothing, never throws,
// and is the same code in the lockstep simulator and in the 1 kHz proxy node.

#include <teleop/core/fixtures.hpp>

namespace teleop::core {

/// The guidance energy tank (issue 13): the work the active fixtures (eq. 13-15) do on the tool on
/// purpose, booked apart from the channel's passivity and bounded. The tank holds E in
/// [0, capacity], starts full, and each step
///   E <- clip(E + refill_power dt - W_g, 0, capacity),   W_g = f_g . dx,
/// with f_g the fixture's own force (eq. 13: f_cm at the master; eq. 14-15: the guidance term on
/// the proxy) and dx the tool's displacement over the step. W_g < 0 (the fixture brakes) refills
/// it. A step whose W_g would overdraw E + refill_power dt is redone with the fixture's force
/// scaled by beta = (E + refill_power dt) / W_g, so the guidance injects at most
/// capacity + refill_power t over any time t. Freehand and the passive fixture never draw on it.
struct GuidanceTankParams {
  bool enabled = true;         ///< False: no bound (the paper's fixtures as written).
  double capacity = 1.0;       ///< E_max, J.
  double refill_power = 0.25;  ///< W.
  ProblemList Validate() const;
};

struct EngineParams {
  CouplingParams coupling;
  AdmittanceParams admittance;
  ActiveParams active;
  PassiveParams passive;
  GuidanceTankParams guidance_tank;
  /// Time over which a force step caused by switching fixtures is faded out, s.
  double switch_ramp_time = 0.1;
  /// Longest step accepted, s: a longer gap (lost samples) is integrated as this long.
  double max_step = 0.01;
  ProblemList Validate() const;
};

struct EngineState {
  bool initialised = false;
  Vec3 proxy_position = Vec3::Zero();  ///< x_p, m.
  Vec3 proxy_velocity = Vec3::Zero();  ///< xdot_p over the last step, m/s.
  double proxy_speed_estimate = 0.0;   ///< v_p of eq. 22 (filtered |xdot_p|), m/s.
  double s_hint = 0.0;                 ///< Last matched curve parameter (sliding window).
  bool search_globally = true;         ///< Next match uses the global search.
  FixtureSelection selection;          ///< Fixture in force.
  Vec3 last_force = Vec3::Zero();      ///< Last force on the master, N.
  Vec3 force_offset = Vec3::Zero();    ///< Switching offset being faded out, N.
  double ramp_remaining = 0.0;         ///< s.
  bool continuity_pending = false;     ///< Fade the next step's force step (BeginForceContinuity).
  /// The guidance tank's energy E, J; < 0: not filled yet (the first step fills it). A reset of
  /// the engine (a master that reappears) keeps it: restarts cannot farm guidance energy.
  double tank_energy = -1.0;
};

/// What StepEngine may remember to save work, and nothing else (Pinocchio's Data beside its Model):
/// values of pure functions of the step's inputs, each bit-identical to recomputing it. A fresh or
/// reset workspace gives the very same outputs and state as a reused one; only the time differs.
/// Keep one per engine (it is not shared between threads) and reuse it every step.
struct EngineWorkspace {
  /// expm1 of the proxy law's rates (AdvanceProxy), kept while the rates and dt do not change:
  /// the freehand, active and constant-k_S passive laws then need no expm1 per step.
  ClosedFractionCache closed_fractions;
  /// The speed filter's blend 1 - exp(-2 pi f_c dt) (eq. 22's v_p) for the (f_c in Hz, dt in s)
  /// it was computed for: one expm1 per change of dt instead of one per step.
  double speed_filter_blend = 0.0;
  double speed_filter_cutoff = -1.0;  ///< Hz; < 0: none computed yet.
  double speed_filter_dt = -1.0;      ///< s.
};

struct EngineInput {
  Vec3 master_position = Vec3::Zero();  ///< x_m, m.
  Vec3 master_velocity = Vec3::Zero();  ///< xdot_m, m/s (eq. 13 only).
  double dt = 0.001;                    ///< Time since the previous step, s.
  /// Other forces on the proxy, N: the slaves' couplings (-force_scale f_slave, summed over the
  /// slaves). Proxy-based fixtures only; eq. 13 has no proxy.
  Vec3 external_force = Vec3::Zero();
};

struct EngineOutput {
  bool valid = false;                   ///< False: input rejected (non-finite), force zero.
  Vec3 force_on_master = Vec3::Zero();  ///< f_cm to render on the master, N.
  GuidanceSample guidance;              ///< Field at the tool (proxy; master for eq. 13).
  double k_S = 0.0;                     ///< k_S used (eq. 22), m/(N s).
  bool forward = true;                  ///< Passive: delta_d . f_r >= 0 (eq. 20) or eq. 21.
  /// W_g / dt: the power of the active fixture's force on the tool this step, W (> 0: injected).
  double guidance_power = 0.0;
  double tank_scale = 1.0;  ///< beta, [0, 1]: share of the fixture's force the tank paid for.
  /// B_p, N s/m: the least viscous damping of this step's proxy law over the directions,
  /// K_r / max(rate_along, rate_across) = 1 / k_max + b (eq. 8, 14-21): the proxy dissipates at
  /// least B_p |v_p|^2 (docs/passivity.md, "Proxy damping credit"). 0 for eq. 13 (no proxy).
  double proxy_damping = 0.0;
};

/// Puts the proxy on the master (no coupling force) and forgets the match: call when a master
/// (re)appears so no force spike reaches the operator.
void ResetEngine(EngineState& state, const Vec3& master_position, FixtureSelection selection);
/// Call after the guidance field was replaced: the next match searches the whole curve, and the
/// force step the new field causes is faded out (BeginForceContinuity).
void OnGuidanceChanged(EngineState& state);
/// The next step's change of force against the last step is faded out over switch_ramp_time, as
/// for a fixture switch: the one continuity ramp for anything that changes the engine's inputs.
void BeginForceContinuity(EngineState& state) noexcept;

/// One engine step. `selection` may change between steps: the force on the master stays
/// continuous (the proxy state carries over; any remaining step is faded out over
/// switch_ramp_time). Non-finite input: output.valid = false, zero force, state untouched.
/// `workspace` only saves work: the output and the new state do not depend on its contents.
EngineOutput StepEngine(const EngineParams& params, const GuidanceField& field,
                        FixtureSelection selection, EngineState& state, const EngineInput& input,
                        EngineWorkspace& workspace) noexcept;
/// The same with a fresh workspace every call: identical results, without the saved work (an
/// expm1 or two per step). For callers that do not keep a workspace yet.
EngineOutput StepEngine(const EngineParams& params, const GuidanceField& field,
                        FixtureSelection selection, EngineState& state,
                        const EngineInput& input) noexcept;

}  // namespace teleop::core
