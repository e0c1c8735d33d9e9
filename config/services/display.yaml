# coteach-display: the operator page (bars / circles / none) over HTTP, plus logs and a JSON
# snapshot of instructions, joystick input and service status. docs/display.md.
name: display
log_level: info
network:
  domain: 0
  mode: loopback
snapshot_file: /run/coteach/display.json  # rewritten atomically; empty = none
snapshot_period_ms: 200        # [ms]
# record_file: /var/log/coteach/instructions.jsonl  # JSON lines, one per instruction
status_period_ms: 1000
# Operator page: http://127.0.0.1:8470/ (?mode=bars|circles|none). Loopback only by default;
# a site configuration sets http_bind to the display machine's address (docs/display.md).
http_enabled: true
http_bind: 127.0.0.1
http_port: 8470                # 0 = any free port (logged)
http_streams: 8                # open pages (event streams) in all; 2 per client address
http_connections: 256          # open connections in all; 32 per client address
http_header_timeout_ms: 2000   # [ms] a request's line and headers must arrive within this
mode: bars                     # default guidance: bars | circles | none
robot: ../robots/excavator.yaml  # joint names, operator words, control patterns
pattern: iso                   # control pattern of the operator's joysticks (iso | sae)
robot_id: ""                   # robot to show; empty = the first one seen
match_band: 0.25               # bars: |operator - desired| <= 0.25 x |desired| (min 0.05)
deadzone: 0.05                 # |deflection| <= this = stick at rest
stale_periods: 3               # stale banner after 3 update periods without a sample
update_rate_hz: 25.0           # [Hz] frames pushed to the page
accept_browser_joystick: false # publish the page's gamepad / keyboard input on rt/coteach/joystick
tool_name: bucket              # the tool point in "until the bucket is at the truck target"
service_timeout_ms: 1500       # [ms] a service silent this long is shown gone (> status_period_ms)
offline_after_ms: 2000         # [ms] no instruction this long: guidance offline, not paused
policy_service: policy_server  # status name of the policy server whose instructions are shown
text_px: 29                    # [CSS px] text the operator reads: 20 arcmin at 70 cm, 10" tablet
magnitude_steps: [0.4, 0.7]    # deflection words: slow < 0.4 <= medium < 0.7 <= fast; [] = per cent
low_confidence: 0.5            # advice below this confidence is shown as unsure ("Try:")
escalate_after_s: 8            # [s] advice unheeded this long turns red (and beeps twice)
audio_cue: false               # a tone when the advice changes (?audio=1 on the page)
