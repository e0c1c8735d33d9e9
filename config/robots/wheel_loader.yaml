# 1/14-scale wheel loader: lift arm and bucket tilt (driving is not instructed).
# Frames as in excavator.yaml: x forward, y left, z up; pitch joints rotate about -y, so a
# positive angle raises the part ahead of the joint.
name: wheel-loader-1-14
sample_rate: 25.0              # [Hz]
joints:
  - name: lift
    limits: [-0.7, 0.9]        # [rad] lift arm angle from horizontal
    max_velocity: 0.5          # [rad/s]
    axis: [0, -1, 0]
    origin: [0.12, 0, 0.16]    # [m] lift arm pivot on the front frame
    actions: {positive: lift up, negative: lift down}
  - name: tilt
    limits: [-1.2, 0.9]        # [rad] bucket angle relative to the lift arm
    max_velocity: 0.9
    axis: [0, -1, 0]
    origin: [0.26, 0, 0]       # lift arm length
    actions: {positive: tilt back, negative: tilt dump}
tool: [0.09, 0, 0]             # [m] bucket cutting edge in the bucket frame
control_patterns:
  single:
    - {stick: left, axis: y, joint: lift, sign: -1}    # push = lower, pull = raise
    - {stick: left, axis: x, joint: tilt, sign: -1}    # right = dump, left = tilt back
