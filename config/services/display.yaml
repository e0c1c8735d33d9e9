# coteach-display: logs instructions and service status, exposes a JSON snapshot.
name: display
log_level: info
network:
  domain: 0
  mode: loopback
snapshot_file: /run/coteach/display.json  # rewritten atomically; empty = none
snapshot_period_ms: 200        # [ms]
# record_file: /var/log/coteach/instructions.jsonl  # JSON lines, one per instruction
status_period_ms: 1000
