#pragma once
// The master device model of eq. 10 for simulation: a pure inertia M (section V) with optional
// viscous damping c, M xddot_m = f_cm + f_h - c xdot_m.

#include <teleop/core/types.hpp>

namespace teleop::core {

struct MasterPlantParams {
  double mass = 0.06;    ///< M, kg (table I).
  double damping = 0.0;  ///< c, N s/m.
  ProblemList Validate() const;
};

struct MasterPlantState {
  Vec3 position = Vec3::Zero();  ///< x_m, m.
  Vec3 velocity = Vec3::Zero();  ///< xdot_m, m/s.
};

/// Advances the plant by `dt` s under a total force `force` (N) held constant over the step (a
/// zero-order hold, as a motor driven at 1 kHz does): the exact solution, not an Euler step.
void StepMasterPlant(const MasterPlantParams& params, MasterPlantState& state, const Vec3& force,
                     double dt) noexcept;

}  // namespace teleop::core
