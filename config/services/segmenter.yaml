# coteach-segmenter: demonstrations of announced datasets -> segmentation model + per-demo segments.
name: segmenter
log_level: info
network:
  domain: 0
  mode: loopback
datasets: []                   # dataset names to segment; empty = every announced one
# params: training.yaml        # its segmentation section is used; defaults when absent
request_period_ms: 1000        # [ms] ask ingest again for missing demos after this silence
status_period_ms: 1000
