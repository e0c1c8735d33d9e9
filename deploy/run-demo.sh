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
set -euo pipefail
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
rm -rf "$out/data" "$out/heldout" "$out/store" "$out/config" "$out/logs" "$out/summary.yaml" "$out/display.json"
mkdir -p "$out/config" "$out/logs" "$out/store"
cli="$build/services/cli/coteach"

echo "== 1. simulate expert demonstrations (6 demos, seed 1) into a dataset directory"
"$cli" --log-level warn simulate --demos 6 --seed 1 --out "$out/data"
"$cli" --log-level warn segment "$out/data/manifest.yaml" --out "$out/segments.csv"
gnuplot -e "demo='$out/data/demo_000.csv'; segments='$out/segments.csv'; name='demo_000'; tmax=30; out='$out/segmentation.png'" \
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

pids=()
names=()
start() {  # name binary
  "$build/services/$2/coteach-${3:-$1}" --config "$out/config/$1.yaml" > "$out/logs/$1.log" 2>&1 &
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
    while kill -0 "$pid" 2>/dev/null && [ $waited -lt 20 ]; do sleep 0.1; waited=$((waited + 1)); done
    if kill -0 "$pid" 2>/dev/null; then
      echo "   ${names[$i]} did not stop within 2 s" >&2
      kill -KILL "$pid" 2>/dev/null || true
      status=1
    fi
    wait "$pid" 2>/dev/null || { rc=$?; [ "${names[$i]}" = sim ] || [ $rc -eq 0 ] || { echo "   ${names[$i]} exited with $rc (see $out/logs/${names[$i]}.log)" >&2; status=1; }; }
  done
  pids=()
  return $status
}
trap 'echo "   stopping every service"; stop_all && echo "   all stopped cleanly"; exit 130' INT TERM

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
"$cli" --log-level warn train "$out/data/manifest.yaml" --out "$out/offline-policy.yaml" >/dev/null
if cmp -s "$(ls "$out/store"/policy-*.yaml | tail -1)" "$out/offline-policy.yaml"; then
  echo "   byte-identical to offline \`coteach train\` on the same files"
else
  echo "   WARNING: differs from offline \`coteach train\`" >&2
fi

"$cli" --log-level warn simulate --demos 3 --seed 1001 --out "$out/heldout" >/dev/null
echo "   the served policy on 3 held-out demonstrations (seed 1001): next-primitive accuracy"
"$cli" --log-level warn evaluate "$(ls "$out/store"/policy-*.yaml | tail -1)" "$out/heldout/manifest.yaml" \
  | sed -e 's/^/   /'
port=$(awk '/http_port/ { print $2 }' "$out/config/display.yaml")
echo "   operator page (bars, circles, none): http://127.0.0.1:${port}/"

echo "== 3. a simulated novice loads the truck for $cycles cycles, guided by the bars display"
start sim sim_node sim
if [ "$keep" = "--keep-running" ]; then
  echo "   running; summary after every $cycles cycles in $out/summary.yaml; Ctrl-C stops everything"
  while true; do sleep 1; done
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
