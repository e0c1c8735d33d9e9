#!/usr/bin/env bash
# coteach rehearse: the pure follower of the screen, with the real binary.
source "$(dirname "$0")/lib.sh"
cd "$WORK"

"$COTEACH" rehearse --help | grep -qi "usage" && pass "rehearse --help" || fail "rehearse --help"
"$COTEACH" --log-level warn simulate --demos 6 --seed 1 --out train >/dev/null
"$COTEACH" --log-level warn train train/manifest.yaml --out p.yaml >/dev/null

"$COTEACH" rehearse p.yaml --placements 4 --seed 9 --demos train/manifest.yaml --json \
  > a.json 2> progress.txt
"$COTEACH" rehearse p.yaml --placements 4 --seed 9 --demos train/manifest.yaml --json > b.json 2>/dev/null
cmp -s a.json b.json && pass "same seed, same JSON" || fail "rehearsal JSON differs between runs"
grep -q "placement 4/4" progress.txt && pass "progress shown" || fail "no progress: $(cat progress.txt)"
python3 - a.json <<'PY' && pass "follower loads the truck" || fail "rehearsal: $(cat a.json)"
import json, sys
j = json.load(open(sys.argv[1]))
assert j["cycles_asked"] == 12 and j["completion"] >= 0.9, j
assert 0.5 < j["cycle_time_ratio"] < 1.3, j
assert j["expert_reference"] == "train/manifest.yaml", j
for k in ("spills_per_load", "reversals_per_min", "longest_standstill_s", "dump_height_m"):
    assert k in j, k
# The training demos judged by the same rules: the expert loads and dumps all 30 cycles.
assert (j["expert_loads"], j["expert_spills"], j["expert_spills_per_load"]) == (30, 0, 0.0), j
PY
"$COTEACH" rehearse p.yaml --placements 1 --trace trace.csv > /dev/null 2>&1
head -1 trace.csv | grep -q "^placement,time,q,sticks,current,instructed,event,target" \
  && pass "trace header" || fail "trace: $(head -1 trace.csv)"
[ "$(wc -l < trace.csv)" -gt 100 ] && pass "trace rows" || fail "trace too short"

expect_error "unknown world" "unknown world 'moon'" "excavator, backhoe" -- \
  "$COTEACH" rehearse p.yaml --world moon
expect_error "policy of another robot" "trained for robot" -- \
  "$COTEACH" rehearse p.yaml --world backhoe --placements 1
expect_error "robot with another world" "excavator world only" -- \
  "$COTEACH" rehearse p.yaml --world backhoe --robot train/robot.yaml
finish
