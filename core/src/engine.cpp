#include <teleop/core/engine.hpp>

#include <teleop/core/constants.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

namespace teleop::core {

ProblemList GuidanceTankParams::Validate() const {
  ProblemList problems;
  problems.Require(std::isfinite(capacity) && capacity > 0.0, "capacity", "a finite energy > 0 J",
                   capacity);
  problems.Require(std::isfinite(refill_power) && refill_power >= 0.0, "refill_power",
                   "a finite power >= 0 W", refill_power);
  return problems;
}

ProblemList EngineParams::Validate() const {
  ProblemList problems;
  problems.Append("coupling", coupling.Validate());
  problems.Append("admittance", admittance.Validate());
  problems.Append("active", active.Validate());
  problems.Append("passive", passive.Validate());
  problems.Append("guidance_tank", guidance_tank.Validate());
  problems.Require(std::isfinite(switch_ramp_time) && switch_ramp_time >= 0.0, "switch_ramp_time",
                   "a finite time >= 0 s", switch_ramp_time);
  problems.Require(std::isfinite(max_step) && max_step > 0.0 && max_step <= 1.0, "max_step",
                   "a time in (0, 1] s", max_step);
  return problems;
}

void ResetEngine(EngineState& state, const Vec3& master_position, FixtureSelection selection) {
  state.initialised = true;
  state.proxy_position = master_position;
  state.proxy_velocity.setZero();
  state.proxy_speed_estimate = 0.0;
  state.search_globally = true;
  state.selection = selection;
  state.last_force.setZero();
  state.force_offset.setZero();
  state.ramp_remaining = 0.0;
  state.continuity_pending = false;
}

void OnGuidanceChanged(EngineState& state) {
  state.search_globally = true;
  BeginForceContinuity(state);
}

void BeginForceContinuity(EngineState& state) noexcept { state.continuity_pending = true; }

namespace {
GuidanceSample Match(const GuidanceField& field, EngineState& state, const Vec3& x) {
  const GuidanceSample sample =
      state.search_globally ? field.Evaluate(x) : field.EvaluateNear(x, state.s_hint);
  state.s_hint = sample.s;
  state.search_globally = false;
  return sample;
}

/// What the tank can pay this step, J (GuidanceTankParams); infinite when disabled.
double TankAvailable(const GuidanceTankParams& tank, const EngineState& state, double dt) {
  if (!tank.enabled) return std::numeric_limits<double>::infinity();
  return state.tank_energy + tank.refill_power * dt;
}

/// Books W_g J against the tank (GuidanceTankParams).
void BookTank(const GuidanceTankParams& tank, EngineState& state, double dt, double work) {
  if (!tank.enabled) return;
  state.tank_energy =
      std::clamp(state.tank_energy + tank.refill_power * dt - work, 0.0, tank.capacity);
}

/// The guidance term of the active fixture on the proxy (eq. 14-15, or f_dir), N, at velocity v.
Vec3 ActiveGuidanceForce(const ActiveParams& active, bool speed_guidance, const GuidanceSample& g,
                         const Vec3& v) {
  return speed_guidance ? Vec3(active.velocity_gain * (g.speed - g.direction.dot(v)) * g.direction)
                        : Vec3(active.direction_force * g.direction);
}
}  // namespace

EngineOutput StepEngine(const EngineParams& params, const GuidanceField& field,
                        FixtureSelection selection, EngineState& state,
                        const EngineInput& input) noexcept {
  EngineWorkspace workspace;
  return StepEngine(params, field, selection, state, input, workspace);
}

EngineOutput StepEngine(const EngineParams& params, const GuidanceField& field,
                        FixtureSelection selection, EngineState& state, const EngineInput& input,
                        EngineWorkspace& workspace) noexcept {
  EngineOutput output;
  if (!input.master_position.allFinite() || !input.master_velocity.allFinite() ||
      !input.external_force.allFinite() || !std::isfinite(input.dt)) {
    return output;  // valid = false, zero force, state untouched.
  }
  const Vec3& x_master = input.master_position;
  const double dt = std::clamp(input.dt, 0.0, params.max_step);
  if (!state.initialised) ResetEngine(state, x_master, selection);

  if (state.tank_energy < 0.0) state.tank_energy = params.guidance_tank.capacity;
  const bool switching = selection != state.selection;
  if (switching && state.selection.kind == FixtureKind::kDirectActive &&
      selection.kind != FixtureKind::kDirectActive) {
    // Place the proxy so that the coupling force equals the force being rendered (eq. 9).
    state.proxy_position = x_master + state.last_force / params.coupling.stiffness;
  }
  const double k_sv = params.admittance.velocity_scale;
  Vec3 force;
  if (selection.kind == FixtureKind::kDirectActive) {
    // Eq. 13: f_cm = k_pf (v_d delta_d - xdot_m), evaluated at the master.
    output.guidance = Match(field, state, x_master);
    const GuidanceSample& g = output.guidance;
    force =
        selection.speed_guidance
            ? Vec3(params.active.velocity_gain * (g.speed * g.direction - input.master_velocity))
            : Vec3(params.active.direction_force * g.direction);
    // The tank pays the work of f_cm on the master over the step, at the master's velocity.
    double work = force.dot(input.master_velocity) * dt;
    const double available = TankAvailable(params.guidance_tank, state, dt);
    if (work > available) {
      output.tank_scale = std::max(0.0, available) / work;
      force *= output.tank_scale;
      work *= output.tank_scale;
    }
    BookTank(params.guidance_tank, state, dt, work);
    if (dt > 0.0) output.guidance_power = work / dt;
    state.proxy_velocity = input.master_velocity;
    state.proxy_position = x_master;
    output.k_S = k_sv;
  } else {
    output.guidance = Match(field, state, state.proxy_position);
    const GuidanceSample& g = output.guidance;
    // An external force f on the proxy adds to K_r (x_m - x_p): the laws act as if the master
    // stood at x_m + f / K_r, so the same exact integration holds.
    const Vec3 x_pull = x_master + input.external_force / params.coupling.stiffness;
    ProxyLaw law;
    Vec3 direction = g.direction;
    switch (selection.kind) {
      case FixtureKind::kPassive: {
        output.k_S = SpeedGain(params.admittance, selection.speed_guidance, g.speed,
                               state.proxy_speed_estimate);
        output.forward = g.direction.dot(x_pull - state.proxy_position) >= 0.0;
        law = PassiveLaw(params.coupling, params.passive, output.k_S, output.forward);
        break;
      }
      case FixtureKind::kActive:
        output.k_S = k_sv;
        law = ActiveLaw(params.coupling, params.active, k_sv, selection.speed_guidance, g.speed);
        break;
      default:  // kFreehand
        output.k_S = k_sv;
        law = FreehandLaw(params.coupling, k_sv);
        direction.setZero();
        break;
    }
    const Vec3 previous = state.proxy_position;
    state.proxy_position =
        AdvanceProxy(law, direction, x_pull, previous, dt, workspace.closed_fractions);
    if (selection.kind == FixtureKind::kActive && dt > 0.0) {
      // The tank pays the guidance term's work f_g . dx (at the step's mean velocity).
      Vec3 step = state.proxy_position - previous;
      double work =
          ActiveGuidanceForce(params.active, selection.speed_guidance, g, step / dt).dot(step);
      const double available = TankAvailable(params.guidance_tank, state, dt);
      // Redo the step with the fixture's gains scaled by beta (its force is linear in them)
      // until the tank can pay; the work is not linear in beta, so a few rounds, then none.
      double beta = 1.0;
      for (int round = 0; work > available && round < 5; ++round) {
        beta = round < 4 ? beta * std::max(0.0, available) / work : 0.0;
        ActiveParams scaled = params.active;
        scaled.velocity_gain *= beta;
        scaled.direction_force *= beta;
        law = ActiveLaw(params.coupling, scaled, k_sv, selection.speed_guidance, g.speed);
        state.proxy_position =
            AdvanceProxy(law, direction, x_pull, previous, dt, workspace.closed_fractions);
        step = state.proxy_position - previous;
        work = ActiveGuidanceForce(scaled, selection.speed_guidance, g, step / dt).dot(step);
      }
      output.tank_scale = beta;
      BookTank(params.guidance_tank, state, dt, work);
      output.guidance_power = work / dt;
    }
    if (dt > 0.0) state.proxy_velocity = (state.proxy_position - previous) / dt;
    const double fastest = std::max(law.rate_along, law.rate_across);
    output.proxy_damping = fastest > 0.0 ? params.coupling.stiffness / fastest : 0.0;
    force = params.coupling.stiffness * (state.proxy_position - x_master);  // eq. 9
  }

  // Speed estimate v_p for eq. 22.
  const double speed = state.proxy_velocity.norm();
  const double cutoff = params.admittance.speed_filter_cutoff;  // Hz.
  if (cutoff > 0.0) {
    if (cutoff != workspace.speed_filter_cutoff || dt != workspace.speed_filter_dt) {
      workspace.speed_filter_blend = -std::expm1(-kTwoPi * cutoff * dt);
      workspace.speed_filter_cutoff = cutoff;
      workspace.speed_filter_dt = dt;
    }
    state.proxy_speed_estimate +=
        workspace.speed_filter_blend * (speed - state.proxy_speed_estimate);
  } else {
    state.proxy_speed_estimate = speed;
  }

  // Fade out any step that the switch caused, so the force on the master stays continuous.
  if (switching || state.continuity_pending) {
    state.selection = selection;
    state.continuity_pending = false;
    state.force_offset = state.last_force - force;
    state.ramp_remaining = params.switch_ramp_time;
  }
  if (state.ramp_remaining > 0.0 && params.switch_ramp_time > 0.0) {
    force += (state.ramp_remaining / params.switch_ramp_time) * state.force_offset;
    state.ramp_remaining = std::max(0.0, state.ramp_remaining - dt);
  }
  state.last_force = force;
  output.force_on_master = force;
  output.valid = true;
  return output;
}

}  // namespace teleop::core
