#pragma once
// The tables of every configuration section (schema.hpp says what a table is and which physical
// ranges apply) and the one list of sections that the reader, the validation and the generated
// docs/configuration.md all walk. A new key is one line here. Over 500 lines on purpose: it is
// one table per section, and one file keeps every key of the configuration in one place.

#include <teleop/config/config.hpp>
#include <teleop/config/schema.hpp>

namespace teleop::config::sections {

using namespace schema;
using core::Vec3;

// ---- engine (core/include/teleop/core/engine.hpp, fixtures.hpp) --------------------------------

inline const Table<core::EngineParams>& EngineTable() {
  static const Table<core::EngineParams> t = {
      {"switch_ramp_time", &core::EngineParams::switch_ramp_time, "s", Closed(0.0, kMaxDelayS),
       "Time over which the force step of a fixture switch is faded out."},
      {"max_step", &core::EngineParams::max_step, "s", LeftOpen(0.0, 1.0),
       "Longest step integrated; a longer gap (lost samples) counts as this long. At least one "
       "period of master.rate_hz (and of sim.rate_hz)."},
  };
  return t;
}

inline const Table<core::CouplingParams>& CouplingTable() {
  static const Table<core::CouplingParams> t = {
      {"stiffness", &core::CouplingParams::stiffness, "N/m", Above(0.0),
       "K_r, the virtual coupling between master and proxy (eq. 8-9; table I k_r)."},
      {"damping", &core::CouplingParams::damping, "N s/m", AtLeast(0.0),
       "b, damping between the proxy and the environment (eq. 8; table I)."},
  };
  return t;
}

inline const Table<core::AdmittanceParams>& AdmittanceTable() {
  static const Table<core::AdmittanceParams> t = {
      {"velocity_scale", &core::AdmittanceParams::velocity_scale, "m/(N s)", Above(0.0),
       "k_sv, the proxy's admittance without speed guidance (eq. 22; table I)."},
      {"k_p", &core::AdmittanceParams::k_p, "s/m", AtLeast(0.0),
       "k_p, gain of the speed controller k_S = k_sv exp(k_p v_e) (eq. 22; table I). The old "
       "key `speed_gain` is still read as k_p."},
      {"min_speed_factor", &core::AdmittanceParams::min_speed_factor, "", LeftOpen(0.0, 1.0),
       "Lower bound of exp(k_p v_e) in eq. 22, so that k_S never vanishes."},
      {"max_speed_factor", &core::AdmittanceParams::max_speed_factor, "", AtLeast(1.0),
       "Upper bound of exp(k_p v_e) in eq. 22, so that k_S never overflows."},
      {"speed_filter_cutoff", &core::AdmittanceParams::speed_filter_cutoff, "Hz",
       Closed(0.0, kMaxFrequencyHz),
       "Cut-off of the first-order filter of the proxy speed v_p in eq. 22; 0: no filter."},
  };
  return t;
}

inline const Table<core::ActiveParams>& ActiveTable() {
  static const Table<core::ActiveParams> t = {
      {"velocity_gain", &core::ActiveParams::velocity_gain, "N s/m", AtLeast(0.0),
       "k_pf of eq. 13-14: force per m/s of velocity error."},
      {"direction_force", &core::ActiveParams::direction_force, "N", AtLeast(0.0),
       "f_dir of the active fixture without speed guidance (section IV.A)."},
  };
  return t;
}

inline const Table<core::GuidanceTankParams>& GuidanceTankTable() {
  static const Table<core::GuidanceTankParams> t = {
      {"enabled", &core::GuidanceTankParams::enabled, "", AnyFinite(),
       "Bound the work the active fixtures do on the tool (docs/passivity.md, \"The guidance "
       "tank\"); false: the paper's fixtures unbounded."},
      {"capacity", &core::GuidanceTankParams::capacity, "J", Above(0.0),
       "E_max: the most guidance energy stored; the tank starts full."},
      {"refill_power", &core::GuidanceTankParams::refill_power, "W", AtLeast(0.0),
       "Refill of the tank; with the capacity it bounds the guidance's work to E_max + P t."},
  };
  return t;
}

inline const Table<core::PassiveParams>& PassiveTable() {
  static const Table<core::PassiveParams> t = {
      {"preferred_gain", &core::PassiveParams::preferred_gain, "", Above(0.0),
       "k_delta, gain along the preferred direction delta_d (eq. 18)."},
      {"attenuation", &core::PassiveParams::attenuation, "", LeftOpen(0.0, 1.0),
       "k_tau, attenuation across and against delta_d (eq. 19, 21)."},
  };
  return t;
}

inline const Table<core::MasterPlantParams>& MasterPlantTable() {
  static const Table<core::MasterPlantParams> t = {
      {"mass", &core::MasterPlantParams::mass, "kg", Above(0.0),
       "M, mass of the simulated master device (table I)."},
      {"damping", &core::MasterPlantParams::damping, "N s/m", AtLeast(0.0),
       "c, viscous damping of the simulated master device."},
  };
  return t;
}

inline const Table<core::FixtureSelection>& FixtureTable() {
  static const Table<core::FixtureSelection> t = {
      {"kind",
       &core::FixtureSelection::kind,
       "",
       AnyFinite(),
       "The fixture in force at start (section IV).",
       {"freehand", "direct_active", "active", "passive"}},
      {"speed_guidance", &core::FixtureSelection::speed_guidance, "", AnyFinite(),
       "Speed guidance on (eq. 14, 22) or off (k_S = k_sv)."},
  };
  return t;
}

// ---- trajectory -------------------------------------------------------------------------------

inline const Table<core::CurveSpec>& CurveTable() {
  // The YAML edge of the trajectory description (core/trajectory_spec.hpp): one row per member.
  // The geometry's bounds are the core's (CurveSpec::Validate, checked at load).
  using C = core::CurveSpec;
  static const Table<C> t = {
      {"type",
       &C::kind,
       "",
       AnyFinite(),
       "The guidance curve.",
       {"line", "circle", "helix", "polyline", "recording"}},
      {"start", &C::start, "m", AnyFinite(), "line: first end."},
      {"end", &C::end, "m", AnyFinite(), "line: second end."},
      {"centre", &C::centre, "m", AnyFinite(), "circle: centre."},
      {"normal", &C::normal, "", AnyFinite(), "circle: normal of its plane."},
      {"base", &C::base, "m", AnyFinite(), "helix: a point of its axis (s = 0)."},
      {"axis", &C::axis, "", AnyFinite(), "helix: direction of its axis."},
      {"reference", &C::reference, "", AnyFinite(),
       "circle, helix: direction of s = 0 from the axis (zero: any)."},
      {"radius", &C::radius, "m", AnyFinite(), "circle, helix: radius (> 0)."},
      {"pitch", &C::pitch, "m", AnyFinite(), "helix: advance per turn."},
      {"turns", &C::turns, "", AnyFinite(), "helix: number of turns."},
      {"points", &C::points, "m", AnyFinite(), "polyline: the vertices."},
      {"closed", &C::closed, "", AnyFinite(), "polyline: joins the last to the first."},
      {"file", &C::file, "", AnyFinite(),
       "recording: a demonstration file (docs/recording.md), relative to the configuration; "
       "read where the guidance field is built, not at load."},
  };
  return t;
}

inline const Table<core::SpeedSpec>& SpeedTable() {
  using V = core::SpeedSpec;
  static const Table<V> t = {
      {"type",
       &V::kind,
       "",
       AnyFinite(),
       "The desired speed v_d(s) (eq. 1); `recording` with a recording curve.",
       {"constant", "cosine", "sampled", "axis_cosine", "recording"}},
      {"speed", &V::speed, "m/s", AnyFinite(), "constant: v_d."},
      {"mean", &V::mean, "m/s", AnyFinite(), "cosine, axis_cosine: mean speed."},
      {"amplitude", &V::amplitude, "m/s", AnyFinite(), "cosine, axis_cosine: amplitude (<= mean)."},
      {"cycles", &V::cycles, "", AnyFinite(),
       "cosine, axis_cosine: periods over the curve (or the axis span)."},
      {"phase", &V::phase, "rad", AnyFinite(), "cosine, axis_cosine: phase."},
      {"s", &V::s, "", AnyFinite(),
       "sampled: curve parameters of the samples, increasing in [0, 1]."},
      {"values", &V::values, "m/s", AnyFinite(), "sampled: v_d at those s."},
      {"origin", &V::origin, "m", AnyFinite(), "axis_cosine: origin of the axis."},
      {"axis", &V::axis, "", AnyFinite(), "axis_cosine: direction of the axis."},
      {"x_start", &V::x_start, "m", AnyFinite(), "axis_cosine: start of the span."},
      {"x_end", &V::x_end, "m", AnyFinite(), "axis_cosine: end of the span."},
  };
  return t;
}

inline const Table<core::GuidanceParams>& GuidanceTable() {
  static const Table<core::GuidanceParams> t = {
      {"correction_gain", &core::GuidanceParams::correction_gain, "1/m", AtLeast(0.0),
       "k_e of eq. 5: at a deviation of 1/k_e delta_d points 45 degrees back to the curve."},
      {"window_length", &core::GuidanceParams::window_length, "m", AnyFinite(),
       "Half-width of the sliding window of closest-point matching (section VI.C); <= 0: "
       "global search every step."},
  };
  return t;
}

inline const Table<core::DemonstrationParams>& DemonstrationTable() {
  static const Table<core::DemonstrationParams> t = {
      {"smoothing_cutoff", &core::DemonstrationParams::smoothing_cutoff, "Hz",
       Closed(0.0, kMaxFrequencyHz),
       "Cut-off of the zero-phase smoothing of a recording; 0: none."},
      {"min_spacing", &core::DemonstrationParams::min_spacing, "m", Above(0.0),
       "Samples closer than this to the last kept one are merged into it."},
      {"bridge_pauses", &core::DemonstrationParams::bridge_pauses, "", AnyFinite(),
       "false: the paper's conversion (v(s) zero at pauses)."},
      {"pause_speed_fraction", &core::DemonstrationParams::pause_speed_fraction, "",
       Range{0.0, 1.0, true, true}, "Slower than this fraction of the median speed: a pause."},
      {"resume_speed_fraction", &core::DemonstrationParams::resume_speed_fraction, "",
       LeftOpen(0.0, 1.0),
       "A pause extends until the speed is back above this fraction of the median (>= "
       "pause_speed_fraction)."},
      {"speed_floor_fraction", &core::DemonstrationParams::speed_floor_fraction, "",
       Closed(0.0, 1.0), "With bridge_pauses: v(s) >= this fraction of the median speed."},
  };
  return t;
}

// ---- nodes ------------------------------------------------------------------------------------

inline const Table<DdsConfig>& DdsTable() {
  static const Table<DdsConfig> t = {
      {"domain", &DdsConfig::domain, "", Closed(0.0, dds::kMaxDomain), "DDS domain id."},
      {"namespace", &DdsConfig::name_space, "", AnyFinite(),
       "Inserted after rt/ in every topic name: ROS-style tokens [A-Za-z_][A-Za-z0-9_]* joined "
       "by '/', or empty."},
      {"udp_only", &DdsConfig::udp_only, "", AnyFinite(),
       "UDPv4 only; false adds Fast DDS's shared-memory transport (docs/dds.md)."},
      {"security_dir", &DdsConfig::security_dir, "", AnyFinite(),
       "Keystore of `teleop keys create` (docs/security.md), relative to this file; empty: "
       "no DDS Security."},
  };
  return t;
}

inline const Table<MasterNodeConfig>& MasterTable() {
  static const Table<MasterNodeConfig> t = {
      {"rate_hz", &MasterNodeConfig::rate_hz, "Hz", Closed(kMinRateHz, kMaxRateHz),
       "Rate of the master's control loop (and of the proxy, which steps on its states)."},
      {"watchdog_ms", &MasterNodeConfig::watchdog_ms, "ms", LeftOpen(0.0, kMaxTimeMs),
       "No valid command for this long: the force fades to zero. Longer than one period."},
      {"fade_ms", &MasterNodeConfig::fade_ms, "ms", Closed(0.0, kMaxTimeMs),
       "Duration of that fade."},
      {"force_limit", &MasterNodeConfig::force_limit, "N", Above(0.0),
       "Largest force norm rendered (PHANToM Omni peak ~3.3 N)."},
      {"stale_ms", &MasterNodeConfig::stale_ms, "ms", LeftOpen(0.0, kMaxTimeMs),
       "A command stamped older than this is rejected: a deployment choice, above the largest "
       "one-way delay of the network (time-domain passivity keeps the loop stable at any "
       "delay; docs/passivity.md). The default does not open the loop at 200 ms one-way."},
      {"adoption_ms", &MasterNodeConfig::adoption_ms, "ms", Closed(0.0, kMaxTimeMs),
       "A new command source must stream consistently (fresh, in order, finite) this long "
       "before it commands the device (docs/safety.md)."},
      {"resume_ramp_ms", &MasterNodeConfig::resume_ramp_ms, "ms", Closed(0.0, kMaxTimeMs),
       "After a watchdog event, stall or adoption the force comes back through a ramp this "
       "long, never a step."},
      {"device",
       &MasterNodeConfig::device,
       "",
       AnyFinite(),
       "The master device (docs/devices.md).",
       {"simulated", "replay", "plugin"}},
      {"device_plugin", &MasterNodeConfig::device_plugin, "", AnyFinite(),
       "device: plugin: path of the device plugin (a shared library of the C ABI)."},
      {"replay_file", &MasterNodeConfig::replay_file, "", AnyFinite(),
       "device: replay: a recording (docs/recording.md) or a CSV of positions."},
  };
  return t;
}

inline const Table<ProxyNodeConfig>& ProxyTable() {
  static const Table<ProxyNodeConfig> t = {
      {"master_timeout_ms", &ProxyNodeConfig::master_timeout_ms, "ms", LeftOpen(0.0, kMaxTimeMs),
       "No master state for this long: the master is lost. Longer than one master period."},
      {"slave_timeout_ms", &ProxyNodeConfig::slave_timeout_ms, "ms", LeftOpen(0.0, kMaxTimeMs),
       "A slave silent for this long leaves the force sum. Longer than one slave period."},
  };
  return t;
}

inline const Table<SlaveNodeConfig>& SlaveNodeTable() {
  static const Table<SlaveNodeConfig> t = {
      {"rate_hz", &SlaveNodeConfig::rate_hz, "Hz", Closed(kMinRateHz, kMaxRateHz),
       "Rate of every slave's loop; also the sample rate of its tremor filter."},
      {"proxy_timeout_ms", &SlaveNodeConfig::proxy_timeout_ms, "ms", LeftOpen(0.0, kMaxTimeMs),
       "No tracking proxy state for this long: the slave holds. Longer than one master "
       "period."},
  };
  return t;
}

// ---- one entry of `slaves` (core/include/teleop/core/slave.hpp) -------------------------------

inline const Table<SlaveConfig>& SlaveEntryTable() {
  static const Table<SlaveConfig> t = {
      {"id", &SlaveConfig::id, "", AtLeast(1.0),
       "Unique; `slave_node --slave-id N` runs the entry with id N. Default: its position in "
       "the list, from 1."},
      {"initial_position", &SlaveConfig::initial_position, "m", AnyFinite(),
       "The slave's anchor at start."},
  };
  return t;
}

inline const Table<core::SlaveCouplingParams>& SlaveCouplingTable() {
  static const Table<core::SlaveCouplingParams> t = {
      {"stiffness", &core::SlaveCouplingParams::stiffness, "N/m", Above(0.0),
       "K_2, the second virtual coupling, proxy to slave (docs/slave.md)."},
      {"damping", &core::SlaveCouplingParams::damping, "N s/m", AtLeast(0.0), "B_2."},
      {"force_scale", &core::SlaveCouplingParams::force_scale, "", Above(0.0),
       "Force on the proxy per unit coupling force on the slave."},
  };
  return t;
}

inline const Table<core::MotionScalingParams>& ScalingTable() {
  static const Table<core::MotionScalingParams> t = {
      {"scale",
       &core::MotionScalingParams::scale,
       "",
       Above(0.0),
       "Motion scale per axis (0.2: microsurgery, 1: 1:1); one number for every axis.",
       {},
       true},
  };
  return t;
}

inline const Table<core::TremorFilterParams>& TremorTable() {
  // The core's bound is 0.45 of the sample rate (slave.rate_hz): checked at load with the rate;
  // the table's bound is that of the fastest rate allowed.
  static const Table<core::TremorFilterParams> t = {
      {"enabled", &core::TremorFilterParams::enabled, "", AnyFinite(), "Tremor filter on."},
      {"lowpass_cutoff", &core::TremorFilterParams::lowpass_cutoff, "Hz",
       Range{0.0, 0.45 * kMaxRateHz, true, true},
       "Butterworth low-pass cut-off; below 0.45 slave.rate_hz."},
      {"lowpass_order",
       &core::TremorFilterParams::lowpass_order,
       "",
       Closed(2.0, 4.0),
       "Order of the low-pass.",
       {"2", "4"}},
      {"notch_frequency", &core::TremorFilterParams::notch_frequency, "Hz",
       Range{0.0, 0.45 * kMaxRateHz, false, true},
       "Centre of the notch (physiological tremor 8-12 Hz); 0: no notch; below 0.45 "
       "slave.rate_hz."},
      {"notch_bandwidth", &core::TremorFilterParams::notch_bandwidth, "Hz",
       LeftOpen(0.0, kMaxFrequencyHz), "-3 dB width of the notch."},
  };
  return t;
}

inline const Table<core::SlaveLimitsParams>& LimitsTable() {
  static const Table<core::SlaveLimitsParams> t = {
      {"box_min", &core::SlaveLimitsParams::box_min, "m", AnyFinite(),
       "Lower corner of the workspace box of the target."},
      {"box_max", &core::SlaveLimitsParams::box_max, "m", AnyFinite(),
       "Upper corner (above box_min on every axis)."},
      {"max_speed", &core::SlaveLimitsParams::max_speed, "m/s", Above(0.0),
       "Speed limit of the target."},
      {"max_force", &core::SlaveLimitsParams::max_force, "N", Above(0.0),
       "Limit of the coupling force on the slave."},
  };
  return t;
}

inline const Table<core::SlavePlantParams>& SlavePlantTable() {
  static const Table<core::SlavePlantParams> t = {
      {"mass", &core::SlavePlantParams::mass, "kg", Above(0.0), "Mass of the simulated slave."},
      {"damping", &core::SlavePlantParams::damping, "N s/m", AtLeast(0.0), "Its viscous damping."},
      {"substeps", &core::SlavePlantParams::substeps, "", Closed(1.0, 1000.0),
       "Semi-implicit Euler substeps per period (stiff wall)."},
  };
  return t;
}

inline const Table<core::WallParams>& WallTable() {
  static const Table<core::WallParams> t = {
      {"enabled", &core::WallParams::enabled, "", AnyFinite(),
       "A virtual wall in the slave's world."},
      {"point", &core::WallParams::point, "m", AnyFinite(), "A point of the wall."},
      {"normal", &core::WallParams::normal, "", AnyFinite(), "Unit normal, out of the wall."},
      {"stiffness", &core::WallParams::stiffness, "N/m", Above(0.0), "Wall stiffness."},
      {"damping", &core::WallParams::damping, "N s/m", AtLeast(0.0),
       "Wall damping (only while penetrating and moving in)."},
  };
  return t;
}

// ---- simulated operators and the simulator ----------------------------------------------------

inline const Table<OperatorConfig>& OperatorTable() {
  static const Table<OperatorConfig> t = {
      {"type",
       &OperatorConfig::type,
       "",
       AnyFinite(),
       "What the scripted hand does.",
       {"step", "zero", "tracking"}},
      {"step_force", &OperatorConfig::step_force, "N", AnyFinite(), "step: the force."},
      {"step_at", &OperatorConfig::step_at, "s", Closed(0.0, kMaxDurationS),
       "step: force zero before this time."},
      {"release_at", &OperatorConfig::release_at, "s", Closed(-kMaxDurationS, kMaxDurationS),
       "step: force zero from this time on (< 0: never)."},
      {"hand_stiffness", &OperatorConfig::hand_stiffness, "N/m", AtLeast(0.0),
       "tracking: spring to the intended point."},
      {"hand_damping", &OperatorConfig::hand_damping, "N s/m", AtLeast(0.0), "tracking: damping."},
      {"lead_time", &OperatorConfig::lead_time, "s", Closed(0.0, kMaxDelayS),
       "tracking: how far ahead along the guidance the hand aims."},
      {"clutch", &OperatorConfig::clutch, "s", Closed(0.0, kMaxDurationS),
       "Clutch button held during each [press, release] interval (MasterState bit 0)."},
      {"tremor_amplitude", &OperatorConfig::tremor_amplitude, "N", AtLeast(0.0),
       "A sinusoidal tremor added to the hand force."},
      {"tremor_frequency", &OperatorConfig::tremor_frequency, "Hz", LeftOpen(0.0, kMaxFrequencyHz),
       "Its frequency."},
      {"tremor_direction", &OperatorConfig::tremor_direction, "", AnyFinite(),
       "Its direction (non-zero, normalised at use)."},
  };
  return t;
}

inline const Table<HumanOperatorParams>& HumanOperatorTable() {
  using H = HumanOperatorParams;
  static const Table<H> t = {
      {"visual_delay", &H::visual_delay, "s", Closed(0.0, kMaxDelayS),
       "Visuomotor reaction delay."},
      {"haptic_delay", &H::haptic_delay, "s", Closed(0.0, kMaxDelayS),
       "Proprioceptive / haptic feedback delay."},
      {"bandwidth", &H::bandwidth, "Hz", LeftOpen(0.0, kMaxFrequencyHz),
       "Voluntary movement bandwidth (first-order cut-off)."},
      {"hand_mass", &H::hand_mass, "kg", AtLeast(0.0), "Effective hand mass on the stylus."},
      {"hand_stiffness", &H::hand_stiffness, "N/m", AtLeast(0.0), "K_h, arm stiffness."},
      {"hand_damping", &H::hand_damping, "N s/m", Above(0.0), "B_h, arm damping."},
      {"relaxed_stiffness", &H::relaxed_stiffness, "N/m", AtLeast(0.0),
       "Stiffness across the path of an arm that lets a fixture steer it."},
      {"tremor_frequency", &H::tremor_frequency, "Hz", LeftOpen(0.0, kMaxFrequencyHz),
       "Centre of physiological tremor."},
      {"tremor_bandwidth", &H::tremor_bandwidth, "Hz", Closed(0.0, kMaxFrequencyHz),
       "Spectral width of the tremor."},
      {"tremor_amplitude", &H::tremor_amplitude, "m", AtLeast(0.0),
       "RMS displacement of x_eq per axis."},
      {"force_noise_floor", &H::force_noise_floor, "N", AtLeast(0.0),
       "RMS force noise at zero force."},
      {"force_noise_fraction", &H::force_noise_fraction, "", AtLeast(0.0),
       "RMS force noise per newton of hand force."},
      {"force_noise_cutoff", &H::force_noise_cutoff, "Hz", LeftOpen(0.0, kMaxFrequencyHz),
       "Bandwidth of the force noise."},
      {"speed_error", &H::speed_error, "", AtLeast(0.0),
       "RMS relative error of the produced speed (slow drift)."},
      {"speed_error_time", &H::speed_error_time, "s", LeftOpen(0.0, kMaxDelayS),
       "Correlation time of that error."},
      {"guidance_yield", &H::guidance_yield, "", AtLeast(0.0),
       "Y: 1 lets unexpected forces move the hand as the relaxed arm would."},
      {"path_correction_time", &H::path_correction_time, "s", LeftOpen(0.0, kMaxDelayS),
       "T_path, time constant of the return to the path."},
      {"learning_rate", &H::learning_rate, "", Closed(0.0, 1.0),
       "Fraction of the speed error learnt per pass."},
      {"memory_weight", &H::memory_weight, "", Closed(0.0, 1.0),
       "Visual intention: weight of the memory once learnt."},
      {"memory_bins", &H::memory_bins, "", AtLeast(2.0), "Resolution of the speed memory over s."},
      {"comfortable_speed", &H::comfortable_speed, "m/s", AtLeast(0.0),
       "Prior speed when the profile is unknown."},
      {"path_memory_error", &H::path_memory_error, "m", AtLeast(0.0),
       "RMS error of a remembered path across it."},
      {"speed_memory_error", &H::speed_memory_error, "", AtLeast(0.0),
       "RMS relative error of a remembered speed profile."},
      {"path_memory_shift", &H::path_memory_shift, "m", AtLeast(0.0),
       "RMS length of the shift of a remembered path as a whole."},
      {"path_memory_scale", &H::path_memory_scale, "", AtLeast(0.0),
       "RMS relative error of a remembered path's size (log scale)."},
      {"haptic_position_sd", &H::haptic_position_sd, "m", Above(0.0),
       "sd of a position felt through the hand: the haptic cue's reliability."},
  };
  return t;
}

// ---- passivity (core/include/teleop/core/passivity.hpp, docs/passivity.md) ---------------------

inline const Table<core::PassivityParams>& PassivityTable() {
  using P = core::PassivityParams;
  static const Table<P> t = {
      {"enabled", &P::enabled, "", AnyFinite(),
       "Time-domain passivity controllers on the master-proxy channel. false: observers only "
       "(energies, budgets and alarms still reported), for experiments."},
      {"max_damping", &P::max_damping, "N s/m", AtLeast(0.0),
       "alpha_max: the largest damping the master device renders stably (the device's damping "
       "limit); what it cannot dissipate stays as debt."},
      {"min_speed", &P::min_speed, "m/s", Above(0.0),
       "v_min: alpha = W / (T max(|v|^2, v_min^2)), bounded as v -> 0."},
      {"cut_force", &P::cut_force, "", AnyFinite(),
       "Beyond max_damping, cut the force's component along v (never reversing it); false: keep "
       "the rest as debt for later cycles."},
      {"device_damping", &P::device_damping, "N s/m", AtLeast(0.0),
       "b_d: viscous damping the master device physically has, counted into the master's "
       "observer (it watches channel + damper from the hand's side). Default: "
       "half of master_plant.damping with master.device: simulated (the other half brings a "
       "released device to rest), else 0; at most the device's own."},
      {"reserve_fraction", &P::reserve_fraction, "", Closed(0.0, 1.0),
       "Share of the energy entering at a port kept there as a local reserve (not advertised) "
       "until its budget reaches reserve_capacity (see reserve_window)."},
      {"reserve_capacity", &P::reserve_capacity, "J", AtLeast(0.0), "See reserve_fraction."},
      {"reserve_window", &P::reserve_window, "s", Closed(0.0, kMaxDelayS),
       "The reserve is taken only from inputs within this long after the port last had energy "
       "to output (a flow that reverses, as at rest in contact); a one-way flow is advertised "
       "whole, so the peer is not starved. 0: no reserve."},
      {"proxy_damping_share", &P::proxy_damping_share, "", Closed(0.0, 0.99),
       "Share of the proxy's own dissipation (its pseudo-admittance is a damper of 1/k + b "
       "N s/m) counted into the observers of its ports, split equally between the master "
       "channel and each live slave channel; the rest brings the proxy to rest."},
      {"drift_gain", &P::drift_gain, "1/s", AtLeast(0.0),
       "Drift compensation at the proxy: x_r moves toward x_m at this rate, from surplus energy "
       "only."},
      {"max_drift_speed", &P::max_drift_speed, "m/s", AtLeast(0.0), "Fastest drift compensation."},
  };
  return t;
}

inline const Table<core::InstabilityMonitorParams>& PassivityAlarmTable() {
  using P = core::InstabilityMonitorParams;
  static const Table<P> t = {
      {"window", &P::window, "s", LeftOpen(0.0, 60.0),
       "Time constant of the averaged dissipated power and controller duty."},
      {"max_dissipation_rate", &P::max_dissipation_rate, "W", Above(0.0),
       "Alarm when a controller dissipates more than this on average (the channel would be "
       "active without it); cleared below half."},
      {"max_duty", &P::max_duty, "", LeftOpen(0.0, 1.0),
       "Alarm when a controller acts in more than this share of the cycles; cleared below half."},
  };
  return t;
}

inline const Table<SimConfig>& SimTable() {
  static const Table<SimConfig> t = {
      {"duration", &SimConfig::duration, "s", LeftOpen(0.0, kMaxDurationS),
       "Length of a lockstep simulation."},
      {"rate_hz", &SimConfig::rate_hz, "Hz", Closed(kMinRateHz, kMaxRateHz),
       "Rate of the lockstep simulation."},
  };
  return t;
}

// ---- link (config_loader/include/teleop/config/link_config.hpp, docs/link.md) -----------------

inline const Table<LinkConfig>& LinkTable() {
  static const Table<LinkConfig> t = {
      {"enabled", &LinkConfig::enabled, "", AnyFinite(),
       "`teleop launch` starts link_node: the master on dds.domain (A), the proxy and the slaves "
       "on link.domain (B), every topic forwarded through the emulated link."},
      {"id", &LinkConfig::id, "", Closed(1.0, 1e9),
       "This link's id in LinkState; `teleop link set --link-id` addresses it."},
      {"domain", &LinkConfig::domain, "", Closed(0.0, dds::kMaxDomain),
       "Domain B (the proxy's and the slaves' side); other than dds.domain when enabled."},
      {"seed", &LinkConfig::seed, "", Closed(0.0, 2147483647.0),
       "Seed of the impairment models (B -> A uses seed + 1): a run's losses and jitter repeat."},
      {"relay",
       &LinkConfig::relay,
       "",
       AnyFinite(),
       "topics: link_node forwards every project topic between domain A and domain B; "
       "datagrams (emulated hosts only): it relays the Ethernet frames between the master's "
       "host and the bridge, one domain, discovery and retransmissions included (docs/link.md, "
       "\"Datagrams\").",
       {"topics", "datagrams"}},
  };
  return t;
}

inline const Table<LinkDirectionConfig>& LinkDirectionTable() {
  using D = LinkDirectionConfig;
  static const Table<D> t = {
      {"delay_ms", &D::delay_ms, "ms", Closed(0.0, kMaxTimeMs), "One-way delay d."},
      {"jitter_ms", &D::jitter_ms, "ms", Closed(0.0, kMaxTimeMs),
       "Jitter j: half-width of a uniform jitter, or the sigma of a normal one (truncated at "
       "3 sigma); the delay d + x is clamped at 0."},
      {"jitter", &D::jitter, "", AnyFinite(), "Distribution of the jitter.", {"uniform", "normal"}},
      {"loss", &D::loss, "", Closed(0.0, 1.0), "Stationary loss rate of the stream topics."},
      {"loss_model",
       &D::loss_model,
       "",
       AnyFinite(),
       "independent: each sample lost with probability loss; gilbert_elliott: bursts (a "
       "two-state Markov chain whose Bad state loses every sample).",
       {"independent", "gilbert_elliott"}},
      {"burst_length", &D::burst_length, "", Closed(1.0, 1e6),
       "gilbert_elliott: mean length of a loss burst, samples (loss <= b / (1 + b))."},
      {"reorder", &D::reorder, "", AnyFinite(),
       "false: a sample is never released before an earlier one (jitter then queues)."},
      {"duplicate", &D::duplicate, "", Closed(0.0, 1.0), "Probability of a second copy."},
      {"bandwidth", &D::bandwidth, "bytes/s", Closed(0.0, 1e12),
       "Serialisation rate of a queue in front of the link; 0: unlimited."},
      {"queue_bytes", &D::queue_bytes, "bytes", LeftOpen(0.0, 1e12),
       "With a bandwidth: a sample that finds this many bytes queued is dropped."},
  };
  return t;
}

// ---- realtime (config_loader/include/teleop/config/realtime_config.hpp, docs/realtime.md) ------

inline const Table<RealtimeConfig>& RealtimeTable() {
  static const Table<RealtimeConfig> t = {
      {"enabled", &RealtimeConfig::enabled, "", AnyFinite(),
       "Apply the real-time options of realtime.<node> (also: the nodes' and `teleop launch`'s "
       "--realtime flag). Refused by the system (not root, RLIMIT_RTPRIO, no RT budget): one "
       "line in the log, the node runs SCHED_OTHER."},
      {"lock_memory", &RealtimeConfig::lock_memory, "", AnyFinite(),
       "mlockall(MCL_CURRENT | MCL_FUTURE) at start: no page fault in a loop."},
  };
  return t;
}

inline const Table<RealtimeNodeConfig>& RealtimeNodeTable() {
  using R = RealtimeNodeConfig;
  static const Table<R> t = {
      {"priority", &R::priority, "", Closed(0.0, 99.0),
       "SCHED_FIFO priority of the node's loop thread; 0: SCHED_OTHER."},
      {"dds_priority", &R::dds_priority, "", Closed(0.0, 99.0),
       "SCHED_FIFO priority of the DDS threads (inherited from the thread that creates the "
       "participant), at most `priority`; 0: SCHED_OTHER."},
      {"cpu", &R::cpu, "", Closed(-1.0, 1023.0), "CPU the loop thread is pinned to; -1: any."},
  };
  return t;
}

inline const Table<TeleopConfig>& TopTable() {
  static const Table<TeleopConfig> t = {
      {"initial_position", &TeleopConfig::initial_master_position, "m", AnyFinite(),
       "The master's position at start."},
  };
  return t;
}

/// "a value in [1, 10000] Hz", "an integer >= 1", "a finite value": what a number must be.
inline std::string Expected(bool integer, const Range& range, const std::string& unit) {
  const std::string bounds = range.Text();
  std::string text = integer ? "an integer" : (bounds.empty() ? "a finite value" : "a value");
  if (!bounds.empty()) text += " " + bounds;
  if (!unit.empty()) text += " " + unit;
  return text;
}

// ---- ros2_mirror (config_loader/include/teleop/config/ros2_mirror_config.hpp, docs/ros2.md) --

inline const Table<Ros2MirrorConfig>& Ros2MirrorTable() {
  static const Table<Ros2MirrorConfig> t = {
      {"enabled", &Ros2MirrorConfig::enabled, "", AnyFinite(),
       "`teleop launch` starts `teleop ros2-mirror`: the master, the proxy and each slave as "
       "geometry_msgs PoseStamped, TwistStamped and WrenchStamped (rt/teleop/master/pose, ...)."},
      {"rate_hz", &Ros2MirrorConfig::rate_hz, "Hz", Closed(0.1, 500.0),
       "Messages per second on each mirrored topic: the newest state, decimated."},
      {"frame_id", &Ros2MirrorConfig::frame_id, "", AnyFinite(),
       "header.frame_id of every mirrored message (a tf2 frame name)."},
  };
  return t;
}

/// "one of a, b, c" or "'a'" for a single choice.
inline std::string OneOf(const std::vector<std::string>& choices) {
  if (choices.size() == 1) return "'" + choices[0] + "'";
  std::string text = "one of ";
  for (std::size_t i = 0; i < choices.size(); ++i) text += (i ? ", " : "") + choices[i];
  return text;
}

// ---- the lists of sections --------------------------------------------------------------------

/// Calls v(path, table, member) for every section of one `slaves` entry (paths relative to it).
template <class C, class V>  // C: SlaveConfig, const or not.
void VisitSlave(C& s, V&& v) {
  v("", SlaveEntryTable(), s);
  v("coupling", SlaveCouplingTable(), s.channel.coupling);
  v("scaling", ScalingTable(), s.channel.scaling);
  v("tremor", TremorTable(), s.channel.tremor);
  v("limits", LimitsTable(), s.channel.limits);
  v("plant", SlavePlantTable(), s.plant);
  v("wall", WallTable(), s.wall);
}

/// Calls v(path, table, member) for every section of the file but `slaves`, in file order.
template <class C, class V>  // C: TeleopConfig, const or not.
void VisitSections(C& c, V&& v) {
  v("engine", EngineTable(), c.engine);
  v("engine.coupling", CouplingTable(), c.engine.coupling);
  v("engine.admittance", AdmittanceTable(), c.engine.admittance);
  v("engine.active", ActiveTable(), c.engine.active);
  v("engine.passive", PassiveTable(), c.engine.passive);
  v("engine.guidance_tank", GuidanceTankTable(), c.engine.guidance_tank);
  v("master_plant", MasterPlantTable(), c.master_plant);
  v("fixture", FixtureTable(), c.fixture);
  v("trajectory.curve", CurveTable(), c.trajectory.curve);
  v("trajectory.speed", SpeedTable(), c.trajectory.speed);
  v("trajectory.guidance", GuidanceTable(), c.trajectory.guidance);
  v("trajectory.demonstration", DemonstrationTable(), c.trajectory.demonstration);
  v("dds", DdsTable(), c.dds);
  v("master", MasterTable(), c.master);
  v("proxy", ProxyTable(), c.proxy);
  v("slave", SlaveNodeTable(), c.slave);
  v("operator", OperatorTable(), c.op);
  v("human_operator", HumanOperatorTable(), c.human_operator);
  v("sim", SimTable(), c.sim);
  v("passivity", PassivityTable(), c.passivity.controller);
  v("passivity.alarm", PassivityAlarmTable(), c.passivity.alarm);
  v("link", LinkTable(), c.link);
  v("link.a_to_b", LinkDirectionTable(), c.link.a_to_b);
  v("link.b_to_a", LinkDirectionTable(), c.link.b_to_a);
  v("ros2_mirror", Ros2MirrorTable(), c.ros2_mirror);
  v("realtime", RealtimeTable(), c.realtime);
  v("realtime.master", RealtimeNodeTable(), c.realtime.master);
  v("realtime.proxy", RealtimeNodeTable(), c.realtime.proxy);
  v("realtime.slave", RealtimeNodeTable(), c.realtime.slave);
  v("", TopTable(), c);
}

/// Old key names still read, as (section, old key, new key).
struct Alias {
  const char* section;
  const char* old_key;
  const char* new_key;
};
inline const std::vector<Alias>& Aliases() {
  static const std::vector<Alias> a = {{"engine.admittance", "speed_gain", "k_p"}};
  return a;
}

}  // namespace teleop::config::sections
