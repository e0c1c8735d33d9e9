# coteach-segmenter: segmentation model + per-demo segments of a dataset on DDS.
name: segmenter
log_level: info
network:
  domain: 0
  mode: loopback
manifest: /var/lib/coteach/data/manifest.yaml  # required
# params: training.yaml        # its segmentation section is used; defaults when absent
watch_period_ms: 2000          # [ms] refit when the manifest changes; 0 = never
status_period_ms: 1000
