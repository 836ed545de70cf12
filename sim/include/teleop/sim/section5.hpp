#pragma once
// Section V of the paper: the 1-DOF step responses of the active and passive controllers.

#include <teleop/sim/lockstep.hpp>
#include <teleop/sim/sim_params.hpp>

#include <memory>

#include <vector>

namespace teleop::sim {

/// Closed-form master velocity (m/s) of the linear 1-DOF active model of section V.A under a step
/// of `force` N applied at t = 0 from rest, with v_d = 0:
///   xdot_p = a (x_m - x_p),  m xddot_m = K_r (x_p - x_m) + f_h,
///   G(s) = (1/m) (s + a) / (s^2 + a s + K_r/m),
/// where a = k_sv K_r / (1 + k_sv (b + k_pf)) is the rate of our proxy law (docs/model.md; the
/// paper's a = K_r / (1 + b) is the case k_sv = 1, k_pf = 0).
double ActiveStepVelocity(double mass, double stiffness, double rate, double force, double time);

/// The rate a of the active fixture with speed guidance along the curve, 1/s.
double ActiveRate(const core::EngineParams& params);

/// Parameters of the section V run: the 1-DOF case as motion along x on a long straight curve
/// with v_d = 0 (table I), a step of op.step_force from rest, `release_at` < 0 for none. The
/// paper's model has no slave, and the loop is closed from t = 0: no adoption trial, no ramp.
SimParams Section5Params(SimParams base, core::FixtureSelection fixture, double duration,
                         double release_at);

/// Runs the simulation for params.duration and returns one sample per period.
std::vector<SimSample> RunSimulation(const SimParams& params,
                                     std::shared_ptr<const core::GuidanceField> field);

/// Figure 1: steady proxy speed per unit force (m/(N s)) of the passive fixture when the coupling
/// force makes angle `angle` (rad) with delta_d, from the core's own proxy law.
double PassiveSpeedPerForce(const core::EngineParams& params, double k_S, double angle);

}  // namespace teleop::sim
