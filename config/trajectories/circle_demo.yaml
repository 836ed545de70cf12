# The demo's circle (config/demo.yaml): radius 0.1 m in the xy plane, cosine speed profile.
# Offered by `teleop view`'s trajectory picker (docs/view.md); `teleop trajectory FILE` sends it too.
trajectory:
  curve: {type: circle, centre: [0.0, 0.0, 0.0], normal: [0.0, 0.0, 1.0], radius: 0.1,
          reference: [1.0, 0.0, 0.0]}
  speed: {type: cosine, mean: 0.21, amplitude: 0.2, cycles: 1.0, phase: 0.0}
  guidance: {correction_gain: 200.0, window_length: 0.05}
