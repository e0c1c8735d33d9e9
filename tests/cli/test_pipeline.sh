#!/usr/bin/env bash
# simulate -> segment -> train -> instruct -> evaluate -> inspect -> calibrate with the real binary.
source "$(dirname "$0")/lib.sh"
cd "$WORK"

"$COTEACH" --version > version.txt
grep -q "^coteach [0-9]" version.txt && pass "--version" || fail "--version"
for sub in simulate segment train instruct evaluate inspect calibrate; do
  "$COTEACH" $sub --help > help.txt
  grep -qi "usage" help.txt && pass "$sub --help" || fail "$sub --help"
done

"$COTEACH" --log-level warn simulate --demos 4 --seed 3 --out train >/dev/null
"$COTEACH" --log-level warn simulate --demos 2 --seed 4 --out held >/dev/null
[ -f train/manifest.yaml ] && [ -f train/demo_003.csv ] && [ -f train/demo_000.labels.csv ] \
  && [ -f train/ground_truth.yaml ] && [ -f train/robot.yaml ] && pass "simulate writes the dataset" \
  || fail "simulate outputs missing"

"$COTEACH" --log-level warn segment train/manifest.yaml --out segments.csv >/dev/null
head -1 segments.csv | grep -qx "demo,start,end,primitive,ee.x,ee.y,ee.z,ee.pitch" \
  && pass "segments header" || fail "segments header: $(head -1 segments.csv)"
[ "$(wc -l < segments.csv)" -gt 100 ] && pass "segments rows" || fail "too few segments"
awk -F, 'NR>1 && ($4 !~ /^[123][123][123][123]$/ || $3+0 <= $2+0) {bad=1} END {exit bad}' segments.csv \
  && pass "segment rows well formed" || fail "malformed segment rows"

"$COTEACH" --log-level warn train train/manifest.yaml --out p1.yaml > train.txt
"$COTEACH" --log-level warn train train/manifest.yaml --out p2.yaml > /dev/null
cmp -s p1.yaml p2.yaml && pass "training is byte-identical" || fail "policies differ"
grep -q "subgoals: .*pile .*truck" train.txt && pass "train summary" || fail "train summary: $(cat train.txt)"
tail -1 p1.yaml | grep -qE "^content_hash: [0-9a-f]{64}$" && pass "content hash" || fail "no hash"

"$COTEACH" --log-level warn instruct p1.yaml held/manifest.yaml --out ins.jsonl > /dev/null
samples=$(($(wc -l < held/demo_000.csv) + $(wc -l < held/demo_001.csv) - 2))
[ "$(wc -l < ins.jsonl)" -eq "$samples" ] && pass "one instruction per sample ($samples)" \
  || fail "instructions: $(wc -l < ins.jsonl) for $samples samples"
head -1 ins.jsonl | grep -q '"instructed":"[123]\{4\}"' && pass "instruction JSON" || fail "json: $(head -1 ins.jsonl)"

"$COTEACH" --log-level warn evaluate p1.yaml held/manifest.yaml --json > eval.json
grep -q '"baseline_no_subgoals"' eval.json && pass "evaluate --json" || fail "evaluate: $(cat eval.json)"
"$COTEACH" inspect p1.yaml > inspect.txt
grep -q "subgoals" inspect.txt && pass "inspect" || fail "inspect"
"$COTEACH" inspect p1.yaml --json > inspect.json
grep -q '"primitive_transitions"' inspect.json && pass "inspect --json" || fail "inspect --json"

"$COTEACH" --log-level warn calibrate train/manifest.yaml --eta-grid 0.3,0.5,0.7 \
  --duration-grid 0.12,0.2 --out cal.yaml > cal.txt
grep -q "best eta" cal.txt && [ -f cal.yaml ] && pass "calibrate" || fail "calibrate: $(cat cal.txt)"
"$COTEACH" --log-level warn train train/manifest.yaml --config cal.yaml --out p3.yaml >/dev/null \
  && pass "train --config with calibrated parameters" || fail "train --config"

# A 2-joint robot through the same binary.
"$COTEACH" --log-level warn simulate --robot "$SRC/config/robots/wheel_loader.yaml" --demos 3 \
  --seed 2 --out loader >/dev/null
"$COTEACH" --log-level warn train loader/manifest.yaml --out loader.yaml >/dev/null
"$COTEACH" --log-level warn evaluate loader.yaml loader/manifest.yaml >/dev/null \
  && pass "2-joint robot end to end" || fail "2-joint robot"
finish
