#pragma once
// What the scripted hand of the simulated master does (sim/operator.hpp), YAML key `operator`.
// Plain parameters with their defaults; they live with sim/ (teleop_sim_params, core only), the
// configuration loader reads and checks them (config::OperatorConfig is this struct).

#include <teleop/core/types.hpp>

#include <array>
#include <string>
#include <vector>

namespace teleop::sim {

struct OperatorParams {
  std::string type = "tracking";                      ///< step | zero | tracking
  core::Vec3 step_force = core::Vec3(0.4, 0.0, 0.0);  ///< step, N.
  double step_at = 0.0;                               ///< step: force zero before this time, s.
  double release_at = -1.0;      ///< step: force zero from this time on, s (< 0: never).
  double hand_stiffness = 50.0;  ///< tracking: spring to the intended point, N/m.
  double hand_damping = 2.0;     ///< tracking: N s/m.
  double lead_time = 0.05;       ///< tracking: how far ahead along the guidance the hand aims, s.
  /// Clutch (indexing) button held during each [press, release] interval, s (MasterState bit 0).
  std::vector<std::array<double, 2>> clutch;
  /// A sinusoidal tremor added to the hand force: amplitude (N) along `tremor_direction`.
  double tremor_amplitude = 0.0;
  double tremor_frequency = 10.0;                     ///< Hz.
  core::Vec3 tremor_direction = core::Vec3::UnitX();  ///< Normalised at use.
};

}  // namespace teleop::sim
