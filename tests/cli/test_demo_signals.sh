#!/usr/bin/env bash
# deploy/run-demo.sh started in the background of a non-interactive shell (`bash -c '... &'`,
# which starts it with SIGINT ignored) stops on SIGINT and on SIGTERM: while the services run,
# while it waits for the trained policy, and in the middle of a step (`coteach report` drawing
# with gnuplot). Each time it must exit within 2 s of the signal with 130 / 143, and no process
# it started may be left. The real demo on loopback DDS (domain 227, a free HTTP port).
source "$(dirname "$0")/lib.sh"
build=$(cd "$(dirname "$COTEACH")/../.." && pwd)
for b in ingest/coteach-ingest segmenter/coteach-segmenter trainer/coteach-trainer \
    policy_server/coteach-policy-server display/coteach-display sim_node/coteach-sim; do
  [ -x "$build/services/$b" ] || { echo "SKIP: $build/services/$b is not built"; exit 77; }
done
command -v gnuplot >/dev/null || { echo "SKIP: no gnuplot"; exit 77; }
command -v dot >/dev/null || { echo "SKIP: no dot (graphviz)"; exit 77; }
unset ROS_DISCOVERY_SERVER FASTRTPS_DEFAULT_PROFILES_FILE  # never a site's DDS settings

leftovers() {  # DIR: pids of processes whose command line names DIR (what the demo started)
  pgrep -f -- "$1/" || true
}
cleanup() {
  local p
  for p in $(leftovers "$WORK"); do kill -KILL "$p" 2>/dev/null || true; done
  rm -rf "$WORK"
}
trap cleanup EXIT

port=$(python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0))
print(s.getsockname()[1])')
now_ms() { echo $(($(date +%s%N) / 1000000)); }
wait_for() {  # FILE PATTERN SECONDS: FILE gets a line matching PATTERN (fixed string)
  local _
  for _ in $(seq 1 $(($3 * 10))); do
    grep -qF -- "$2" "$1" 2>/dev/null && return 0
    sleep 0.1
  done
  return 1
}

# run_case NAME SIGNAL EXPECTED_STATUS MARKER DELAY: signal the demo DELAY s after MARKER.
run_case() {
  local name=$1 sig=$2 want=$3 marker=$4 delay=$5 dir="$WORK/$1"
  mkdir -p "$dir"
  COTEACH_DEMO_DOMAIN=227 COTEACH_DEMO_CYCLES=20 COTEACH_DEMO_SPEED=2 COTEACH_DEMO_HTTP_PORT=$port \
    bash -c 'sleep 60 & echo $! > "$4/probe"
             "$1" "$2" "$3" > "$4/stdout.txt" 2>&1 &
             echo $! > "$4/pid"
             rc=0; wait $! || rc=$?
             echo $rc > "$4/rc"' \
    run "$SRC/deploy/run-demo.sh" "$build" "$dir/demo" "$dir" &
  local outer=$!
  wait_for "$dir/pid" "" 10 || { fail "$name: the demo did not start"; return; }
  local probe
  probe=$(cat "$dir/probe")
  # The situation of the report: the shell's `&` made SIGINT ignored for what it starts.
  if (((16#$(awk '/^SigIgn:/ { print $2 }' "/proc/$probe/status") >> 1) & 1)); then
    pass "$name: a job of the non-interactive shell starts with SIGINT ignored"
  else
    fail "$name: the shell's background job does not ignore SIGINT (the test shows nothing)"
  fi
  kill "$probe" 2>/dev/null || true
  local pid
  pid=$(cat "$dir/pid")
  if ! wait_for "$dir/stdout.txt" "$marker" 120; then
    fail "$name: never reached '$marker': $(tail -5 "$dir/stdout.txt")"
    kill -TERM "$pid" 2>/dev/null || true
    wait "$outer" || true
    return
  fi
  sleep "$delay"
  local t0 elapsed
  t0=$(now_ms)
  kill -"$sig" "$pid" || true
  while [ ! -s "$dir/rc" ] && [ $(($(now_ms) - t0)) -le 2000 ]; do sleep 0.02; done
  elapsed=$(($(now_ms) - t0))
  local left
  left=$(leftovers "$dir/demo")
  if [ ! -s "$dir/rc" ]; then
    fail "$name: still running 2 s after SIG$sig: $(tail -3 "$dir/stdout.txt")"
    kill -KILL "$pid" 2>/dev/null || true
    wait "$outer" || true
    return
  fi
  wait "$outer" || true
  local rc
  rc=$(cat "$dir/rc")
  [ "$rc" = "$want" ] && pass "$name: SIG$sig -> exit $rc after $elapsed ms" \
    || fail "$name: SIG$sig -> exit $rc (want $want), $elapsed ms: $(tail -5 "$dir/stdout.txt")"
  [ -z "$left" ] && pass "$name: no process of the demo left" \
    || fail "$name: left running: $(ps -o pid=,args= -p "$(echo $left | tr ' ' ,)")"
  grep -q "all stopped cleanly" "$dir/stdout.txt" && pass "$name: every service stopped cleanly" \
    || fail "$name: not stopped cleanly: $(tail -5 "$dir/stdout.txt")"
}

# All six services up, the novice working (20 cycles at speed 2: far from done).
run_case int-services INT 130 "== 3." 1.5
# Five services up, the trainer still training (the script waits in a sleep loop).
run_case term-training TERM 143 "== 2." 1
# Inside a step: `coteach report` draws its figures (2-3 s, gnuplot children) when it arrives.
run_case int-step INT 130 "baseline (no subgoals)" 0.4
finish
