# A closed square of side 0.16 m in the xy plane through the demo's circle's corners, 0.1 m/s.
trajectory:
  curve: {type: polyline, closed: true,
          points: [[0.08, -0.08, 0.0], [0.08, 0.08, 0.0], [-0.08, 0.08, 0.0], [-0.08, -0.08, 0.0]]}
  speed: {type: constant, speed: 0.1}
  guidance: {correction_gain: 200.0, window_length: 0.05}
