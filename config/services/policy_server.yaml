# coteach-policy-server (docs/topics.md, docs/deployment.md). Relative paths are relative to
# this file. Every key is optional except robot; unknown keys are rejected.
name: policy_server            # instance name: status key, DDS participant name
log_level: info                # trace, debug, info, warn, error, critical, off
network:
  domain: 0                    # DDS domain id (0..232)
  mode: loopback               # loopback (default: never leaves 127.0.0.1) or site
  shm: false                   # also use shared memory between processes of this host (see
                               # docs/deployment.md, "Shared memory", before turning it on)
robot: ../robots/excavator.yaml  # the robot every policy must have been trained for
pattern: iso                   # control pattern for the stick commands (iso, sae)
model_store: /var/lib/coteach/models  # newest valid version served when none arrives over DDS
robot_ids: []                  # live robots to serve; empty = all
state_deadline_ms: 200         # [ms] live state silent this long -> stale-state instruction
status_period_ms: 1000         # [ms] heartbeat on rt/coteach/status
keep_versions: 8               # validated versions kept for pin / rollback
