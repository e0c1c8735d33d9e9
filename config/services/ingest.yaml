# coteach-ingest: recorded demonstrations (rt/coteach/state/demo) -> dataset files.
name: ingest
log_level: info
network:
  domain: 0
  mode: loopback
robot: ../robots/excavator.yaml        # required: robot of the recorded robots
dataset_dir: /var/lib/coteach/data     # required: CSVs, robot.yaml, manifest.yaml
robot_ids: []                          # robots to record; empty = all
status_period_ms: 1000
