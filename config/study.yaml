# Simulated teaching study (`coteach study`, docs/study.md). Every value here equals the built-in
# default (a unit test keeps them in step); edit a copy and pass it with --config. Every key is
# optional; unknown keys are rejected. Participants and seed are command-line options.
study:
  cycles: 3                 # cycles of the training session (guided groups: screen on)
  retention_cycles: 3       # cycles of the later session without any screen; 0 = no retention
  max_cycle_time: 120.0     # [s] a cycle without a dump by then ends the session (time capped)
  velocity_noise: 0.02      # [rad/s] sensor noise on the joint velocities the Instructor sees
  dead_zone: 0.05           # |stick deflection| below this counts as released (circles, counting)
  pattern: iso              # control pattern of the robot description
  demos: 6                  # scripted expert demonstrations the policy is trained on
  demo_cycles: 5            # cycles per demonstration
  demo_seed: 1              # seed of those demonstrations
plant:
  hydraulic_lag: 0.08       # [s] first-order time constant of the joint velocity response
  dig_radius: 0.14          # [m] dig zone: horizontal distance of the tool from the pile centre
  dig_height: 0.07          # [m] dig zone: tool at most this high above the pile base
  fill_curl: 0.3            # [rad] bucket curl inside the dig zone that fills the bucket
  dump_open: 0.3            # [rad] opening from the most curled angle that releases the load
  bed_half_length: 0.09     # [m] truck bed half extent, radial (truck's object frame x)
  bed_half_width: 0.07      # [m] truck bed half extent, lateral (y)
# Novice population: each participant draws every value uniformly from [low, high].
novice:
  reaction_time: [0.25, 0.5]          # [s] between decisions (perceive, decide, act)
  stick_confusion: [0.3, 0.7]         # P(initial belief puts a joint on a wrong stick axis)
  direction_error: [0.2, 0.5]         # P(initial belief has a joint's direction reversed)
  slip_probability: [0.03, 0.10]      # P(motor slip: wrong way or wrong axis) before practice
  gain: [0.6, 1.5]                    # deflection per normalised goal error
  max_deflection: [0.4, 0.9]          # largest deflection it uses for its own moves
  gain_noise: [0.1, 0.3]              # relative standard deviation of every deflection
  hesitation_probability: [0.05, 0.2] # P(hands off at a decision) before practice
  hesitation_time: [0.5, 2.0]         # [s] longest pause
  notice_probability: [0.5, 0.9]      # P(noticing that a stick moved another joint / way)
  learning_rate: [0.3, 0.8]           # P(committing a seen mapping fact to memory); practice rate
  dump_clearance: [0.08, 0.20]        # [m] height above the bed it carries and dumps at
  perception_sd: [0.01, 0.03]         # [m] per-cycle error of its target positions
  tolerance: [0.8, 1.5]               # scale of its "close enough" thresholds
  concurrency: [0.2, 0.6]             # P(moving two joints at once rather than one)
  attention: [0.6, 0.95]              # P(looking at the screen at a decision)
  compliance: [0.7, 1.0]              # P(acting on what it saw there)
  retention: [0.6, 0.9]               # P(a learned mapping fact survives to the retention session)
  imitation: [0.3, 0.7]               # how far its clearance moves to the height it last dumped at
  commitment: [0.5, 1.5]              # [s] it keeps a stick action it took from the bars
