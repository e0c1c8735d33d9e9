# coteach-trainer: dataset manifest -> policy versions (model store + rt/coteach/policy/model).
name: trainer
log_level: info
network:
  domain: 0
  mode: loopback
manifest: /var/lib/coteach/data/manifest.yaml  # required: the dataset to train on
# params: training.yaml        # training parameters (docs/formats.md); defaults when absent
model_store: /var/lib/coteach/models  # required: every version, never overwritten
train_on_start: true
republish_newest: true         # publish the newest stored version at start
watch_period_ms: 2000          # [ms] retrain when the manifest changes; 0 = never
status_period_ms: 1000
