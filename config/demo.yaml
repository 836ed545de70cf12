# Default configuration of `teleop launch`: the passive fixture with speed guidance on the paper's
# circle (section VI.B), v(theta) = 0.21 + 0.2 cos(theta) m/s, driven by a simulated tracking
# operator. SI units unless a key's name says otherwise.
engine:
  coupling:
    stiffness: 100.0     # K_r, N/m: a stiff enough coupling for the guidance to be felt.
    damping: 0.35        # b, N s/m (table I).
  admittance:
    velocity_scale: 1.0  # k_sv, m/(N s) (table I).
    k_p: 5.0             # k_p, s/m (table I).
    min_speed_factor: 0.001
    max_speed_factor: 1000.0
    speed_filter_cutoff: 20.0
  active:
    velocity_gain: 1.0
    direction_force: 0.1
  passive:
    preferred_gain: 1.0
    attenuation: 0.2
  switch_ramp_time: 0.1
  max_step: 0.01
master_plant:
  mass: 0.06             # M, kg (table I).
  damping: 0.5           # c, N s/m: some device friction.
fixture:
  kind: passive
  speed_guidance: true
trajectory:
  curve: {type: circle, centre: [0.0, 0.0, 0.0], normal: [0.0, 0.0, 1.0], radius: 0.1,
          reference: [1.0, 0.0, 0.0]}
  speed: {type: cosine, mean: 0.21, amplitude: 0.2, cycles: 1.0, phase: 0.0}
  guidance: {correction_gain: 200.0, window_length: 0.05}
initial_position: [0.1, 0.0, 0.0]   # On the curve at s = 0.
operator:
  type: tracking
  hand_stiffness: 50.0
  hand_damping: 2.0
  lead_time: 0.05
dds:
  domain: 0
  namespace: ""
  # UDPv4 over loopback (the default). false adds shared memory, which a killed peer can stall
  # in Fast DDS 2.9 (docs/dds.md).
  udp_only: true
master:
  rate_hz: 1000.0
  watchdog_ms: 20.0
  fade_ms: 10.0
  force_limit: 3.3
  stale_ms: 1000.0
  device: simulated
proxy:
  master_timeout_ms: 50.0
slave:
  rate_hz: 1000.0
  proxy_timeout_ms: 50.0
sim:
  duration: 10.0
  rate_hz: 1000.0
