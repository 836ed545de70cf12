# A smaller circle (radius 0.06 m, same centre and plane as the demo's) at a constant 0.08 m/s.
trajectory:
  curve: {type: circle, centre: [0.0, 0.0, 0.0], normal: [0.0, 0.0, 1.0], radius: 0.06,
          reference: [1.0, 0.0, 0.0]}
  speed: {type: constant, speed: 0.08}
  guidance: {correction_gain: 200.0, window_length: 0.05}
