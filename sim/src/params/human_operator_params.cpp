#include <teleop/sim/human_operator_params.hpp>

#include <cmath>
#include <string>

namespace teleop::sim {

core::ProblemList HumanOperatorParams::Problems() const {
  core::ProblemList p;
  auto positive = [&](double value, const char* key, const char* unit) {
    p.Require(std::isfinite(value) && value > 0.0, key, std::string("a finite value > 0 ") + unit,
              value);
  };
  auto non_negative = [&](double value, const char* key, const char* unit) {
    p.Require(std::isfinite(value) && value >= 0.0, key, std::string("a finite value >= 0 ") + unit,
              value);
  };
  non_negative(visual_delay, "visual_delay", "s");
  non_negative(haptic_delay, "haptic_delay", "s");
  positive(bandwidth, "bandwidth", "Hz");
  non_negative(hand_mass, "hand_mass", "kg");
  non_negative(hand_stiffness, "hand_stiffness", "N/m");
  positive(hand_damping, "hand_damping", "N s/m");
  non_negative(relaxed_stiffness, "relaxed_stiffness", "N/m");
  positive(tremor_frequency, "tremor_frequency", "Hz");
  non_negative(tremor_bandwidth, "tremor_bandwidth", "Hz");
  non_negative(tremor_amplitude, "tremor_amplitude", "m");
  non_negative(force_noise_floor, "force_noise_floor", "N");
  non_negative(force_noise_fraction, "force_noise_fraction", "");
  positive(force_noise_cutoff, "force_noise_cutoff", "Hz");
  non_negative(speed_error, "speed_error", "");
  positive(speed_error_time, "speed_error_time", "s");
  non_negative(guidance_yield, "guidance_yield", "");
  positive(path_correction_time, "path_correction_time", "s");
  p.Require(std::isfinite(learning_rate) && learning_rate >= 0.0 && learning_rate <= 1.0,
            "learning_rate", "a fraction in [0, 1]", learning_rate);
  p.Require(std::isfinite(memory_weight) && memory_weight >= 0.0 && memory_weight <= 1.0,
            "memory_weight", "a fraction in [0, 1]", memory_weight);
  p.Require(memory_bins >= 2, "memory_bins", "an integer >= 2", memory_bins);
  non_negative(comfortable_speed, "comfortable_speed", "m/s");
  non_negative(path_memory_error, "path_memory_error", "m");
  non_negative(speed_memory_error, "speed_memory_error", "");
  non_negative(path_memory_shift, "path_memory_shift", "m");
  non_negative(path_memory_scale, "path_memory_scale", "");
  positive(haptic_position_sd, "haptic_position_sd", "m");
  return p;
}

}  // namespace teleop::sim
