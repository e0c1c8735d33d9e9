# coteach-trainer: segments of announced datasets -> policy versions (model store +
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
