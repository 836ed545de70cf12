# Table I of the paper ("Simulation parameters"), in the paper's own units, read as SI
# (docs/model.md): M in kg, k_r in N/m, b in N s/m, k_sv in m/(N s), k_p in s/m, step in N.
# Parameters table I omits carry the documented defaults of docs/model.md.
engine:
  coupling:
    stiffness: 0.20      # k_r
    damping: 0.35        # b
  admittance:
    velocity_scale: 1.0  # k_sv
    k_p: 5.0             # k_p
    min_speed_factor: 0.001
    max_speed_factor: 1000.0
    speed_filter_cutoff: 0.0
  active:
    velocity_gain: 0.0   # k_pf: not in table I. 0 reproduces section V.A's state-space exactly.
    direction_force: 0.1
  passive:
    preferred_gain: 1.0  # k_delta: not in table I.
    attenuation: 0.2     # k_tau: not in table I.
  switch_ramp_time: 0.1
  max_step: 0.01
master_plant:
  mass: 0.06             # M
  damping: 0.0           # section V: a pure inertia
fixture:
  kind: passive
  speed_guidance: true
trajectory:
  # The 1-DOF case: motion along x on a straight curve long enough never to reach its ends.
  curve: {type: line, start: [-1000.0, 0.0, 0.0], end: [1000.0, 0.0, 0.0]}
  speed: {type: constant, speed: 0.0}   # v_d
  guidance: {correction_gain: 200.0, window_length: 0.0}
operator:
  type: step
  step_force: [0.4, 0.0, 0.0]           # table I: step size
sim:
  duration: 20.0
  rate_hz: 1000.0
