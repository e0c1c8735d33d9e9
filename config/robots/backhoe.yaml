# Compact excavator ("backhoe"), the robot of the second simulated world (docs/worlds.md).
# Frames: x forward, y left, z up. Every joint frame is its parent's frame rotated by the joint
# angle about `axis` and moved by `origin`; at zero angle all links point along x.
# Swing, boom and arm rotate as on the reference excavator, but the bucket rotates about +y:
# a positive bucket angle curls (the reference robot's bucket dumps at positive angles).
name: backhoe-compact
sample_rate: 30.0            # [Hz]
joints:                      # order = joint order everywhere (primitive digits, CSV columns)
  - name: swing
    limits: [-2.8, 2.8]      # [rad]
    max_velocity: 0.9        # [rad/s]
    axis: [0, 0, 1]          # positive = counter-clockwise seen from above = to the left
    origin: [-0.03, 0, 0.12] # [m] slew ring behind and above the base frame origin
    actions: {positive: swing left, negative: swing right}
  - name: boom
    limits: [-0.9, 1.2]
    max_velocity: 0.55
    axis: [0, -1, 0]
    origin: [0.06, 0.012, 0.05]  # boom foot ahead of the slew ring, 12 mm left of centre
    actions: {positive: boom up, negative: boom down}
  - name: arm
    limits: [-2.6, -0.45]    # the arm always hangs below the boom line
    max_velocity: 0.75
    axis: [0, -1, 0]
    origin: [0.30, 0, 0.05]  # bent boom: 0.30 m along, 0.05 m up
    actions: {positive: arm out, negative: arm in}
  - name: bucket
    limits: [-1.0, 2.5]
    max_velocity: 1.3
    axis: [0, 1, 0]          # positive = curl (tip down and back toward the machine)
    origin: [0.17, 0, 0]     # arm length
    actions: {positive: bucket curl, negative: bucket dump}
tool: [0.08, 0, 0]           # [m] bucket tip in the bucket frame
# Stick axes: y + = push forward, x + = push right. joint velocity = sign * deflection * vmax.
# The same stick layout as the reference robot; right stick right dumps, here the negative way.
control_patterns:
  iso:
    - {stick: left, axis: x, joint: swing, sign: -1}    # right = swing right
    - {stick: left, axis: y, joint: arm, sign: 1}       # push = arm out
    - {stick: right, axis: y, joint: boom, sign: -1}    # push = boom down
    - {stick: right, axis: x, joint: bucket, sign: -1}  # right = dump
  sae:
    - {stick: left, axis: x, joint: swing, sign: -1}    # right = swing right
    - {stick: left, axis: y, joint: boom, sign: -1}     # push = boom down
    - {stick: right, axis: y, joint: arm, sign: 1}      # push = arm out
    - {stick: right, axis: x, joint: bucket, sign: -1}  # right = dump
