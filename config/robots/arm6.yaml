# Small 6-axis industrial arm (about 0.6 m reach) driven from three two-axis sticks.
# Frames: x forward, y left, z up; at zero angle the arm is stretched out along x.
# Pitch joints rotate about -y (positive raises the part ahead), roll joints about x.
name: arm6
sample_rate: 25.0            # [Hz]
joints:
  - name: base
    limits: [-3.1, 3.1]      # [rad]
    max_velocity: 1.5        # [rad/s]
    axis: [0, 0, 1]
    origin: [0, 0, 0.10]     # [m] base height
    actions: {positive: turn left, negative: turn right}
  - name: shoulder
    limits: [-0.5, 2.0]
    max_velocity: 1.2
    axis: [0, -1, 0]
    origin: [0, 0, 0.08]
    actions: {positive: shoulder up, negative: shoulder down}
  - name: elbow
    limits: [-2.6, 2.6]
    max_velocity: 1.5
    axis: [0, -1, 0]
    origin: [0.25, 0, 0]     # upper arm length
    actions: {positive: elbow up, negative: elbow down}
  - name: wrist_roll
    limits: [-3.1, 3.1]
    max_velocity: 2.5
    axis: [1, 0, 0]
    origin: [0.22, 0, 0]     # forearm length
    actions: {positive: wrist roll left, negative: wrist roll right}
  - name: wrist_pitch
    limits: [-2.0, 2.0]
    max_velocity: 2.0
    axis: [0, -1, 0]
    origin: [0.05, 0, 0]
    actions: {positive: wrist up, negative: wrist down}
  - name: tool_roll
    limits: [-3.1, 3.1]
    max_velocity: 3.0
    axis: [1, 0, 0]
    origin: [0.04, 0, 0]
    actions: {positive: tool roll left, negative: tool roll right}
tool: [0.06, 0, 0]           # [m] tool centre point in the flange frame
control_patterns:
  dual:
    - {stick: left, axis: x, joint: base, sign: -1}          # right = turn right
    - {stick: left, axis: y, joint: shoulder, sign: -1}      # push = shoulder down
    - {stick: right, axis: y, joint: elbow, sign: -1}        # push = elbow down
    - {stick: right, axis: x, joint: wrist_roll, sign: -1}   # right = roll right
    - {stick: aux, axis: y, joint: wrist_pitch, sign: -1}    # push = wrist down
    - {stick: aux, axis: x, joint: tool_roll, sign: -1}      # right = roll right
