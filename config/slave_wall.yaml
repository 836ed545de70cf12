# The slave tool (docs/slave.md): one slave at motion scale 0.2 with force scale 2 (small motion,
# amplified force, as in microsurgery) pushed by the operator into a stiff wall, then let go.
#
#   build/bin/teleop launch config/slave_wall.yaml --duration 8 --record-csv out/slave.csv
#   /usr/bin/python3 tools/plot_slave.py out/slave.csv out/slave.png
#
# Free motion until the tool meets the wall 4 mm ahead (the proxy 20 mm ahead); in contact the
# hand's 0.4 N is balanced by force_scale x the contact force (0.2 N on the tool); at 5 s the
# hand lets go and the wall pushes the chain back until contact ends. The freehand fixture
# keeps the proxy on the master (no guidance), so what the plot shows is the second coupling.
# Stability: k_sv x force_scale = 0.05 x 2 = 0.1 m/(N s), the edge of the settled region of the
# table in docs/slave.md. SI units unless a key's name says otherwise.
engine:
  coupling: {stiffness: 100.0, damping: 0.35}   # K_r N/m, b N s/m.
  admittance: {velocity_scale: 0.05, k_p: 5.0, speed_filter_cutoff: 20.0}  # k_sv m/(N s).
  switch_ramp_time: 0.1
  max_step: 0.01
master_plant: {mass: 0.06, damping: 0.5}
fixture: {kind: freehand, speed_guidance: false}
trajectory:   # Unused by the freehand fixture; required by the proxy.
  curve: {type: line, start: [-0.1, 0.0, 0.0], end: [0.1, 0.0, 0.0]}
  speed: {type: constant, speed: 0.02}
initial_position: [0.0, 0.0, 0.0]
operator:
  type: step
  step_force: [0.4, 0.0, 0.0]   # N, toward the wall.
  release_at: 5.0               # s.
dds: {domain: 0, namespace: "", udp_only: true}
master: {rate_hz: 1000.0, watchdog_ms: 20.0, fade_ms: 10.0, force_limit: 3.3, stale_ms: 1000.0}
proxy:
  master_timeout_ms: 50.0
  slave_timeout_ms: 50.0       # A silent slave's force leaves the sum after this long.
slave: {rate_hz: 1000.0, proxy_timeout_ms: 50.0}
slaves:
  - id: 1
    scaling: {scale: 0.2}                    # Per axis allowed: [0.2, 0.2, 0.2].
    coupling: {stiffness: 300.0, damping: 5.0, force_scale: 2.0}   # K_2 N/m, B_2 N s/m.
    tremor: {enabled: true, lowpass_cutoff: 4.0, lowpass_order: 2, notch_frequency: 10.0,
             notch_bandwidth: 6.0}
    limits: {box_min: [-0.05, -0.05, -0.05], box_max: [0.05, 0.05, 0.05], max_speed: 0.1,
             max_force: 5.0}
    plant: {mass: 0.1, damping: 1.0, substeps: 10}
    wall: {enabled: true, point: [0.004, 0.0, 0.0], normal: [-1.0, 0.0, 0.0], stiffness: 2000.0,
           damping: 5.0}
    initial_position: [0.0, 0.0, 0.0]
