# 1/14-scale hydraulic excavator (the default robot).
# Frames: x forward, y left, z up. Every joint frame is its parent's frame rotated by the joint
# angle about `axis` and moved by `origin`; at zero angle all links point along x.
# Pitch joints rotate about -y, so a positive angle raises the link ahead of the joint.
name: excavator-1-14
sample_rate: 25.0            # [Hz]
joints:                      # order = joint order everywhere (primitive digits, CSV columns)
  - name: swing
    limits: [-3.0, 3.0]      # [rad]
    max_velocity: 0.8        # [rad/s]
    axis: [0, 0, 1]          # positive = counter-clockwise seen from above = to the left
    origin: [0, 0, 0.10]     # [m] slew ring above the base frame
    actions: {positive: swing left, negative: swing right}
  - name: boom
    limits: [-0.6, 1.1]
    max_velocity: 0.6
    axis: [0, -1, 0]
    origin: [0.03, 0, 0.05]  # boom foot, slightly ahead of and above the slew ring
    actions: {positive: boom up, negative: boom down}
  - name: arm
    limits: [-2.7, -0.3]     # the arm always hangs below the boom line
    max_velocity: 0.8
    axis: [0, -1, 0]
    origin: [0.40, 0, 0]     # boom length
    actions: {positive: arm out, negative: arm in}
  - name: bucket
    limits: [-2.2, 1.6]
    max_velocity: 1.2
    axis: [0, -1, 0]
    origin: [0.20, 0, 0]     # arm length
    actions: {positive: bucket dump, negative: bucket curl}
tool: [0.10, 0, 0]           # [m] bucket tip in the bucket frame
# Stick axes: y + = push forward, x + = push right. joint velocity = sign * deflection * vmax.
control_patterns:
  iso:
    - {stick: left, axis: x, joint: swing, sign: -1}   # right = swing right
    - {stick: left, axis: y, joint: arm, sign: 1}      # push = arm out
    - {stick: right, axis: y, joint: boom, sign: -1}   # push = boom down
    - {stick: right, axis: x, joint: bucket, sign: 1}  # right = dump
  sae:
    - {stick: left, axis: x, joint: swing, sign: -1}   # right = swing right
    - {stick: left, axis: y, joint: boom, sign: -1}    # push = boom down
    - {stick: right, axis: y, joint: arm, sign: 1}     # push = arm out
    - {stick: right, axis: x, joint: bucket, sign: 1}  # right = dump
