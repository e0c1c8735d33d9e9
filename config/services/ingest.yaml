# coteach-ingest: serves one dataset directory over DDS (rt/coteach/dataset, rt/coteach/dataset/demo)
# and records robots' recordings (rt/coteach/state/demo) into it.
name: ingest
log_level: info
network:
  domain: 0
  mode: loopback
dataset_dir: /var/lib/coteach/data     # required: CSVs, robot.yaml, manifest.yaml
# dataset: data                        # name on the wire; default: dataset_dir's last component
robot: ../robots/excavator.yaml        # robot of the recorded robots; required for a new dataset
record: true                           # store robots' recordings into the dataset
robot_ids: []                          # robots to record; empty = all
# journal: /var/lib/coteach/data/journal.jsonl  # default: <dataset_dir>/journal.jsonl
watch_period_ms: 1000                  # [ms] re-read the manifest when it changes; 0 = never
publish_rate: 0                        # [samples/s] cap while serving demos; 0 = no cap
status_period_ms: 1000
