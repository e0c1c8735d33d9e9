# coteach-sim: a simulated excavator publishing task configuration and live state.
name: sim
log_level: info
network:
  domain: 0
  mode: loopback
robot_id: sim1                 # key of the published state and task configuration
robot: ../robots/excavator.yaml  # simulate this robot (or give `manifest` to replay recordings)
seed: 1                        # scripted-expert seed
demos: 1                       # demonstrations to simulate
cycles: 5                      # truck-loading cycles per demonstration
speed: 1.0                     # replay speed factor; 1 = the robot's sample rate (25 Hz)
loop: true                     # start over after the last demonstration
publish_demos: false           # also publish each replayed demo on rt/coteach/state/demo
operator: replay               # replay the demonstrations, follow the instructions, joystick,
                               # or novice (a simulated novice guided by the instructions)
pattern: iso                   # control pattern of the operator's sticks (read and published)
publish_joystick: true         # replay / follow: the operator's sticks on rt/coteach/joystick
joystick_timeout_ms: 500       # [ms] joystick: a sample older than this no longer moves joints
follow_duration: 60.0          # [s] follow: episode length, then a new episode
novice_display: bars           # novice: what its screen shows (bars, circles, none)
novice_seed: 1                 # novice: its profile, behaviour and truck placements
novice_cycles: 3               # novice: truck-loading cycles per session (new placement each)
sessions: 1                    # novice: sessions, then exit 0; 0 = until stopped
# study: ../study.yaml         # novice: plant and novice ranges (docs/study.md); defaults if absent
# summary_file: /var/lib/coteach/novice.yaml  # novice: totals, rewritten after every session
start_delay_ms: 500            # [ms] after each task configuration, before its samples
wait_for_readers: 1            # wait for this many live-state readers before the first sample
wait_for_readers_ms: 10000     # [ms] bound of that wait (and, with publish_demos, of the wait
                               # for a recorder on the demo stream, which is always made)
state_deadline_ms: 200         # [ms] offered DEADLINE (readers must request >= this)
status_period_ms: 1000
