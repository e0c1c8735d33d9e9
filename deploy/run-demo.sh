#!/usr/bin/env bash
# The whole system on loopback DDS, as separate processes: simulated expert demonstrations ->
# coteach-ingest -> coteach-segmenter -> coteach-trainer -> coteach-policy-server, and a
# simulated novice in coteach-sim loading the truck guided by the instructions it receives
# (bars display); coteach-display serves the operator's page. Prints what happened and stops
# everything cleanly, or with --keep-running leaves it up until Ctrl-C.
# Usage: run-demo.sh BUILD_DIR OUT_DIR [--keep-running]
# Environment: COTEACH_DEMO_DOMAIN (DDS domain, default 229), COTEACH_DEMO_CYCLES (guided cycles,
# default 3), COTEACH_DEMO_SPEED (simulation speed factor, default 4), COTEACH_DEMO_HTTP_PORT
# (operator page, default 8470).
# Stopping: SIGINT (Ctrl-C) or SIGTERM stops it at any step: the step that runs and every service
# it started get SIGTERM and are gone within 2 s; it exits 130 (SIGINT) or 143 (SIGTERM). That
# holds also when it runs in the background of a script (`run-demo.sh ... &` in a non-interactive
# shell), which starts it with SIGINT ignored, a disposition a bash trap cannot undo: it then runs
# itself again with SIGINT at its default (env --default-signal=INT; python3 where env lacks it).
set -euo pipefail
usage() { sed -n '2,15s/^# \{0,1\}//p' "${BASH_SOURCE[0]}"; }
case "${1:-}" in
  -h | --help) usage; exit 0 ;;
esac
if [ $# -lt 2 ] || [ $# -gt 3 ] || { [ $# -eq 3 ] && [ "$3" != "--keep-running" ]; }; then
  usage >&2
  exit 2
fi

sigint_ignored() {  # this shell started with SIGINT ignored (signal 2 = bit 1 of SigIgn, Linux)
  local mask
  mask=$(awk '/^SigIgn:/ { print $2 }' "/proc/$$/status" 2>/dev/null) || return 1
  [ -n "$mask" ] && (((16#$mask >> 1) & 1))
}
if [ -z "${COTEACH_DEMO_SIGINT_RESET:-}" ] && sigint_ignored; then
  export COTEACH_DEMO_SIGINT_RESET=1  # once: never loop
  if env --default-signal=INT true 2>/dev/null; then  # coreutils >= 8.31 (Debian 12: 9.1)
    exec env --default-signal=INT "$BASH" "${BASH_SOURCE[0]}" "$@"
  fi
  exec python3 -c 'import os, signal, sys
signal.signal(signal.SIGINT, signal.SIG_DFL)
os.execv(sys.argv[1], sys.argv[1:])' "$BASH" "${BASH_SOURCE[0]}" "$@"
fi
unset COTEACH_DEMO_SIGINT_RESET

build=$(cd "$1" && pwd)
out=$2
keep=${3:-}
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
domain=${COTEACH_DEMO_DOMAIN:-229}
cycles=${COTEACH_DEMO_CYCLES:-3}
speed=${COTEACH_DEMO_SPEED:-4}
unset ROS_DISCOVERY_SERVER FASTRTPS_DEFAULT_PROFILES_FILE  # nothing may widen the network
mkdir -p "$out"
out=$(cd "$out" && pwd)
rm -rf "$out/data" "$out/heldout" "$out/store" "$out/config" "$out/logs" "$out/report" \
  "$out/summary.yaml" "$out/display.json" "$out/evaluate.txt"
mkdir -p "$out/config" "$out/logs" "$out/store"
cli="$build/services/cli/coteach"

# Every step runs as a child in a session (and process group) of its own, which the script
# waits for with `wait`: bash runs a trap only once the foreground command has ended, but it
# interrupts `wait` at once, and the trap can then stop the step with whatever it started.
# The trap prints on the script's own stdout and stderr, also while a step's redirections apply.
exec {stdout_fd}>&1 {stderr_fd}>&2
step_pid=
step() {  # COMMAND...: runs it as the current step; its exit status
  setsid -w "$@" {stdout_fd}>&- {stderr_fd}>&- &
  step_pid=$!
  local rc=0
  wait "$step_pid" || rc=$?
  step_pid=
  return "$rc"
}
# SIGTERM to the step's process group, SIGKILL after 0.5 s (gnuplot under `coteach report` took
# 1.3 s to go on SIGTERM); the steps are offline tools whose outputs the next run rewrites.
stop_step() {
  [ -n "$step_pid" ] || return 0
  kill -TERM -- "-$step_pid" 2>/dev/null || kill -TERM "$step_pid" 2>/dev/null || true
  local waited=0
  while kill -0 -- "-$step_pid" 2>/dev/null && [ $waited -lt 10 ]; do
    sleep 0.05
    waited=$((waited + 1))
  done
  kill -KILL -- "-$step_pid" 2>/dev/null || true
  wait "$step_pid" 2>/dev/null || true
  step_pid=
}

pids=()
names=()
start() {  # name binary
  "$build/services/$2/coteach-${3:-$1}" --config "$out/config/$1.yaml" > "$out/logs/$1.log" 2>&1 \
    {stdout_fd}>&- {stderr_fd}>&- &
  pids+=($!)
  names+=("$1")
}
stop_all() {
  local status=0
  for i in "${!pids[@]}"; do
    local pid=${pids[$i]}
    kill -TERM "$pid" 2>/dev/null || true
  done
  for i in "${!pids[@]}"; do
    local pid=${pids[$i]} waited=0
    while kill -0 "$pid" 2>/dev/null && [ $waited -lt 40 ]; do
      sleep 0.05
      waited=$((waited + 1))
    done
    if kill -0 "$pid" 2>/dev/null; then
      echo "   ${names[$i]} did not stop within 2 s" >&2
      kill -KILL "$pid" 2>/dev/null || true
      status=1
    fi
    wait "$pid" 2>/dev/null || { rc=$?; [ "${names[$i]}" = sim ] || [ $rc -eq 0 ] || { echo "   ${names[$i]} exited with $rc (see $out/logs/${names[$i]}.log)" >&2; status=1; }; }
  done
  pids=()
  names=()
  return $status
}
on_signal() {  # EXIT_STATUS: SIGINT or SIGTERM arrived
  trap '' INT TERM  # a second Ctrl-C does not cut the stopping short
  exec 1>&"$stdout_fd" 2>&"$stderr_fd"
  echo "   stopping every service"
  [ -z "$step_pid" ] || kill -TERM -- "-$step_pid" 2>/dev/null || true  # meanwhile
  local status=0
  stop_all || status=1
  stop_step
  [ $status -ne 0 ] || echo "   all stopped cleanly"
  exit "$1"
}
trap 'on_signal 130' INT
trap 'on_signal 143' TERM
# An error (set -e) leaves nothing running either.
trap 'stop_step; [ ${#pids[@]} -eq 0 ] || stop_all >/dev/null 2>&1 || true' EXIT

echo "== 1. simulate expert demonstrations (6 demos, seed 1) into a dataset directory"
step "$cli" --log-level warn simulate --demos 6 --seed 1 --out "$out/data"
step "$cli" --log-level warn segment "$out/data/manifest.yaml" --out "$out/segments.csv"
step gnuplot -e "demo='$out/data/demo_000.csv'; segments='$out/segments.csv'; name='demo_000'; tmax=30; out='$out/segmentation.png'" \
  "$root/deploy/plots/segmentation.gp"
echo "   segmentation of the first 30 s of demo_000: $out/segmentation.png"

sessions=1
[ "$keep" = "--keep-running" ] && sessions=0
common() {  # name: the common part of every service's configuration (loopback only)
  printf 'name: %s\nlog_level: info\nnetwork: {domain: %s, mode: loopback}\n' "$1" "$domain"
}
robot="$root/config/robots/excavator.yaml"
{ common ingest; echo "dataset_dir: $out/data"; } > "$out/config/ingest.yaml"
{ common segmenter; } > "$out/config/segmenter.yaml"
{ common trainer; echo "model_store: $out/store"; } > "$out/config/trainer.yaml"
{ common policy_server; echo "robot: $robot"; } > "$out/config/policy_server.yaml"
{ common display; echo "snapshot_file: $out/display.json"; echo "http_port: ${COTEACH_DEMO_HTTP_PORT:-8470}"
  echo "mode: bars"; echo "robot: $robot"; } > "$out/config/display.yaml"
{ common sim; echo "robot: $robot"; echo "operator: novice"; echo "novice_display: bars"
  echo "novice_cycles: $cycles"; echo "sessions: $sessions"; echo "speed: $speed"
  echo "wait_for_readers: 1"; echo "summary_file: $out/summary.yaml"; } > "$out/config/sim.yaml"

echo "== 2. start the services on loopback DDS domain $domain (logs: $out/logs)"
start ingest ingest
start segmenter segmenter
start trainer trainer
start policy_server policy_server policy-server
start display display
t0=$(date +%s%N)
# The simulated novice starts once a policy is stored (the policy server has it then too).
for _ in $(seq 1 600); do
  ls "$out/store"/policy-*.yaml >/dev/null 2>&1 && break
  sleep 0.1
done
if ! ls "$out/store"/policy-*.yaml >/dev/null 2>&1; then
  echo "no policy was trained within 60 s; see $out/logs" >&2
  stop_all || true
  exit 1
fi
ms=$((($(date +%s%N) - t0) / 1000000))
echo "   policy trained over DDS and stored after $((ms / 1000)).$((ms % 1000 / 100)) s: $(ls "$out/store" | tail -1)"
rm -f "$out/offline-policy.yaml"
step "$cli" --log-level warn train "$out/data/manifest.yaml" --out "$out/offline-policy.yaml" >/dev/null
if cmp -s "$(ls "$out/store"/policy-*.yaml | tail -1)" "$out/offline-policy.yaml"; then
  echo "   byte-identical to offline \`coteach train\` on the same files"
else
  echo "   WARNING: differs from offline \`coteach train\`" >&2
fi

step "$cli" --log-level warn simulate --demos 3 --seed 1001 --out "$out/heldout" >/dev/null
echo "   the served policy on 3 held-out demonstrations (seed 1001): next-primitive accuracy"
policy=$(ls "$out/store"/policy-*.yaml | tail -1)
step "$cli" --log-level warn evaluate "$policy" "$out/heldout/manifest.yaml" > "$out/evaluate.txt"
sed -e 's/^/   /' "$out/evaluate.txt"
step "$cli" --log-level warn report "$out/data/manifest.yaml" "$policy" \
  --out "$out/report" --heldout "$out/heldout/manifest.yaml" >/dev/null 2>"$out/logs/report.log" \
  || { echo "coteach report failed; see $out/logs/report.log" >&2; exit 1; }
echo "   training report (what the policy learned, with figures): $out/report/report.html"
port=$(awk '/http_port/ { print $2 }' "$out/config/display.yaml")
echo "   operator page (bars, circles, none): http://127.0.0.1:${port}/"

echo "== 3. a simulated novice loads the truck for $cycles cycles, guided by the bars display"
start sim sim_node sim
if [ "$keep" = "--keep-running" ]; then
  echo "   running; summary after every $cycles cycles in $out/summary.yaml; Ctrl-C stops everything"
  rc=0
  wait "${pids[-1]}" || rc=$?  # returns at once on a signal (the trap stops everything)
  echo "coteach-sim exited with $rc on its own; see $out/logs/sim.log" >&2
  unset 'pids[-1]' 'names[-1]'
  stop_all || true
  exit 1
fi
sim_pid=${pids[-1]}
limit=$((cycles * 150 / speed + 60))
for _ in $(seq 1 $((limit * 10))); do
  kill -0 "$sim_pid" 2>/dev/null || break
  sleep 0.1
done
if kill -0 "$sim_pid" 2>/dev/null; then
  echo "the novice did not finish within $limit s; see $out/logs/sim.log" >&2
  stop_all || true
  exit 1
fi
wait "$sim_pid" || { echo "coteach-sim failed; see $out/logs/sim.log" >&2; stop_all || true; exit 1; }
pids=("${pids[@]:0:${#pids[@]}-1}")
names=("${names[@]:0:${#names[@]}-1}")

echo "== 4. what happened"
sed -e 's/^/   /' "$out/summary.yaml"
echo "== 5. stop every service (SIGTERM; each must exit 0 within 2 s)"
stop_all
echo "   all stopped cleanly"
