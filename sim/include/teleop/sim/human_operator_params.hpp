#pragma once
// Parameters of the simulated human operator (sim/include/teleop/sim/human_operator.hpp) with
// their defaults; docs/operator.md gives the sources. YAML key `human_operator`, one key per
// field, read by `teleop sim experiment --config`. Built as its own library (teleop_sim_params,
// core only) so that the configuration loader reads and checks it without depending on sim/.

#include <teleop/core/types.hpp>

namespace teleop::sim {

struct HumanOperatorParams {
  // Sensorimotor delays and bandwidth.
  double visual_delay = 0.2;  ///< Visuomotor reaction delay, s.
  double haptic_delay = 0.1;  ///< Proprioceptive / haptic feedback delay, s.
  double bandwidth = 2.0;     ///< Voluntary movement bandwidth (first-order cut-off), Hz.
  // Arm impedance at the fingertip / pen grip.
  double hand_mass = 0.1;         ///< Effective hand mass moving with the stylus, kg.
  double hand_stiffness = 200.0;  ///< K_h, N/m.
  double hand_damping = 4.0;      ///< B_h, N s/m.
  /// Stiffness across the path of an arm that lets a fixture steer it (a guided operator), N/m.
  double relaxed_stiffness = 40.0;
  // Noise.
  double tremor_frequency = 10.0;      ///< Centre of physiological tremor, Hz.
  double tremor_bandwidth = 2.0;       ///< Spectral width of the tremor, Hz.
  double tremor_amplitude = 30e-6;     ///< RMS displacement of x_eq per axis, m.
  double force_noise_floor = 0.01;     ///< RMS force noise at zero force, N.
  double force_noise_fraction = 0.03;  ///< RMS force noise per newton of hand force.
  double force_noise_cutoff = 5.0;     ///< Bandwidth of the force noise, Hz.
  double speed_error = 0.1;            ///< RMS relative error of produced speed (slow drift).
  double speed_error_time = 1.0;       ///< Correlation time of that error, s.
  // Intention.
  double guidance_yield = 1.0;        ///< Y, dimensionless, >= 0.
  double path_correction_time = 0.3;  ///< T_path, s.
  double learning_rate = 0.3;         ///< Fraction of the speed error learnt per pass.
  double memory_weight = 0.5;         ///< Visual intention: weight of the memory once learnt.
  int memory_bins = 200;              ///< Resolution of the speed memory over s.
  double comfortable_speed = 0.1;     ///< Prior speed when the profile is unknown, m/s.
  double path_memory_error = 0.01;    ///< RMS error of a remembered path across it, m.
  double speed_memory_error = 0.2;    ///< RMS relative error of a remembered speed profile.
  // A remembered path's memory as a whole (docs/operator.md, "A haptics-only student").
  double path_memory_shift = 0.015;  ///< RMS length of the whole memory's shift, m.
  double path_memory_scale = 0.1;    ///< RMS relative error of the remembered size (log scale).
  /// sigma_h: sd of a position felt through the hand (proprioception), m; the reliability the
  /// haptic cue is weighed with against the path memory (Ernst & Banks 2002).
  double haptic_position_sd = 0.01;
  /// Every problem as "field: expected ..., found ...".
  core::ProblemList Problems() const;
  /// Throws core::ParameterError listing Problems(), if any.
  void Validate() const { Problems().ThrowIfAny(); }
};

}  // namespace teleop::sim
