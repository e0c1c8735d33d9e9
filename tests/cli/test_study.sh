#!/usr/bin/env bash
# `coteach study`: outputs exist, the plot is a PNG, the same seed gives identical CSV and report.
source "$(dirname "$0")/lib.sh"
cd "$WORK"

"$COTEACH" study --help | grep -qi "usage" && pass "study --help" || fail "study --help"

"$COTEACH" --log-level warn study --participants 30 --seed 1 --out run1 2>err1.txt \
  && pass "study runs" || fail "study failed: $(cat err1.txt)"
for f in participants.csv cycles.csv report.md boxplots.png; do
  [ -s "run1/$f" ] && pass "writes $f" || fail "missing or empty: $f"
done
head -c 8 run1/boxplots.png | od -An -tx1 | tr -d ' \n' | grep -qx "89504e470d0a1a0a" \
  && pass "boxplots.png is a PNG" || fail "boxplots.png is not a PNG"
[ "$(wc -l < run1/participants.csv)" -eq 31 ] && pass "one row per participant" \
  || fail "participants.csv has $(wc -l < run1/participants.csv) lines"
head -1 run1/cycles.csv | grep -q "^timestamp," && pass "cycles.csv starts with timestamp" \
  || fail "cycles header: $(head -1 run1/cycles.csv)"
awk -F, 'NR > 2 && $1 + 0 < prev {bad = 1} NR > 1 {prev = $1 + 0} END {exit bad}' run1/cycles.csv \
  && pass "timestamps increase" || fail "timestamps not monotonic"
grep -q "Kruskal-Wallis" run1/report.md && grep -q "Welch" run1/report.md \
  && grep -q "cannot show" run1/report.md && pass "report content" || fail "report content"
ls run1 | grep -q "tmp" && fail "temporary files left behind" || pass "no temporary files"

"$COTEACH" --log-level warn study --participants 30 --seed 1 --out run2 2>/dev/null
for f in participants.csv cycles.csv report.md; do
  cmp -s "run1/$f" "run2/$f" && pass "$f is byte-identical for the same seed" || fail "$f differs"
done
"$COTEACH" --log-level warn study --participants 30 --seed 2 --out run3 2>/dev/null
cmp -s run1/cycles.csv run3/cycles.csv && fail "another seed gave the same cycles" \
  || pass "another seed gives other cycles"

"$COTEACH" --log-level warn study --participants 12 --seed 1 --config "$SRC/config/study.yaml" \
  --out run4 2>/dev/null && pass "runs with config/study.yaml" || fail "config/study.yaml rejected"
printf 'novice:\n  gain: [1.0, 2.0]\n  wobble: 3\n' > bad.yaml
expect_error "unknown config key" "bad.yaml:3" "novice.wobble" "unknown key" -- \
  "$COTEACH" study --participants 12 --config bad.yaml --out run5
expect_error "no gnuplot" "gnuplot not found" -- env PATH=/nonexistent \
  "$COTEACH" --log-level warn study --participants 6 --out run6
finish
