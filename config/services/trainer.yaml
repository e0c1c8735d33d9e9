# coteach-trainer: segments of announced datasets -> policy versions (policy store +
# rt/coteach/policy/model).
name: trainer
log_level: info
network:
  domain: 0
  mode: loopback
datasets: []                   # dataset names to train on; empty = every announced one
# params: training.yaml        # training parameters (docs/formats.md); defaults when absent;
#                              # the segmentation section comes from the segmenter's model
model_store: /var/lib/coteach/models  # required: every version, never overwritten
retrain: true                  # train again on every new revision of a dataset
republish_newest: true         # publish the newest stored version at start
status_period_ms: 1000
publish_gate:                  # publish a stored version only if its rehearsal passes
  enabled: true                # false: publish every stored version
  world: excavator             # simulated world of the rehearsal (docs/worlds.md)
  placements: 20               # novel task placements
  cycles: 3                    # cycles asked per placement
  reaction: 0.04               # [s] the follower's reaction
  seed: 1
  completion: 0.9              # minimum cycles done / asked
  max_cycle_ratio: 1.5         # maximum mean cycle / experts' mean cycle
  max_spills_per_load: 0.1
  max_reversals_per_minute: 1.0
