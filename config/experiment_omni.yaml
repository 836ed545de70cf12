# Device configuration of the section VI experiments (`teleop sim experiment`): an Omni-like
# device in SI units (table I's gains are in the Omni's own units and make an extremely
# underdamped system in SI; docs/results-experiments.md, "Parameters"). The trajectory below is
# only a placeholder: each experiment builds its own guidance field with the `guidance` gains.
engine:
  coupling:
    stiffness: 200.0     # K_r, N/m: well below the Omni's ~1.26 N/mm rendering limit.
    damping: 0.35        # b, N s/m (table I's value, plausible in SI).
  admittance:
    velocity_scale: 1.0  # k_sv, m/(N s) (table I): 0.1 N moves the freehand proxy at ~0.07 m/s.
    k_p: 50.0            # k_p, s/m: exp(k_p v_e) doubles at v_e = 14 mm/s (20 % of 0.07 m/s).
    min_speed_factor: 0.01
    max_speed_factor: 100.0
    speed_filter_cutoff: 5.0   # Hz: v_p for eq. 22 below physiological tremor (8-12 Hz).
  active:
    velocity_gain: 2.0     # k_pf, N s/m: 0.04 N per 20 mm/s of speed error (proxy follows in 17 ms).
    direction_force: 0.1   # N: without speed guidance the proxy drifts at ~0.074 m/s.
  passive:
    preferred_gain: 1.0    # k_delta
    attenuation: 0.2       # k_tau
  switch_ramp_time: 0.1
  max_step: 0.01
master_plant:
  mass: 0.06             # M, kg (table I; the Omni's apparent tip mass is ~0.045 kg).
  damping: 0.1           # c, N s/m: some friction in the joints.
fixture:
  kind: passive
  speed_guidance: true
trajectory:
  curve: {type: line, start: [0.0, 0.0, 0.0], end: [0.15, 0.0, 0.0]}
  speed: {type: constant, speed: 0.06}
  guidance: {correction_gain: 200.0, window_length: 0.05}
# human_operator: {...}: the simulated person (every field and its default: docs/operator.md).
sim:
  duration: 10.0
  rate_hz: 1000.0
