#!/usr/bin/env bash
# `coteach report`: every section and every figure it references, byte-identical HTML for the
# same inputs, held-out evaluation, a progress line, atomic replacement and clear errors for bad
# inputs and missing programs.
source "$(dirname "$0")/lib.sh"
cd "$WORK"

"$COTEACH" report --help | grep -qi "usage" && pass "report --help" || fail "report --help"

"$COTEACH" --log-level warn simulate --demos 3 --seed 1 --out D >/dev/null 2>&1
"$COTEACH" --log-level warn simulate --demos 2 --seed 1001 --out H >/dev/null 2>&1
"$COTEACH" --log-level warn train D/manifest.yaml --out p.yaml >/dev/null 2>&1 \
  && pass "train" || fail "train failed"

"$COTEACH" report D/manifest.yaml p.yaml --out R1 >out1.txt 2>err1.txt \
  && pass "report runs" || fail "report failed: $(cat err1.txt)"
grep -q "R1/report.html" out1.txt && pass "prints where the report is" \
  || fail "no path in: $(cat out1.txt)"
grep -q "^report: .*/.* figure" err1.txt && pass "progress line" \
  || fail "no progress line: $(cat err1.txt)"
[ -s R1/report.html ] && pass "writes report.html" || fail "no report.html"

for id in overview trajectories closeup histograms taskspace transitions primitives subgoals \
          evaluation; do
  grep -q "<section id=\"$id\">" R1/report.html && pass "section $id" || fail "missing section $id"
done
# Every figure the page references exists, is not empty and is a PNG or an SVG.
refs=$(grep -o 'src="[^"]*"' R1/report.html | sed 's/^src="//; s/"$//')
n=0
for f in $refs; do
  n=$((n + 1))
  if [ ! -s "R1/$f" ]; then fail "referenced figure missing or empty: $f"; continue; fi
  case "$f" in
    *.png) head -c 8 "R1/$f" | od -An -tx1 | tr -d ' \n' | grep -qx "89504e470d0a1a0a" \
             || fail "$f is not a PNG" ;;
    *.svg) grep -q "<svg" "R1/$f" || fail "$f is not an SVG" ;;
    *) fail "figure of an unexpected kind: $f" ;;
  esac
done
# 3 trajectories, the close-up, 4 histograms, 2 task-space views, the graph.
[ "$n" -eq 11 ] && pass "references 11 figures" || fail "references $n figures: $refs"
grep -q 'figures/transitions.svg' R1/report.html && pass "transition graph by dot" \
  || fail "no transition graph"
grep -qE 'boom (up|down) [0-9]+\.[0-9]{2} rad/s' R1/report.html && pass "theta in operator words" \
  || fail "no 'boom up 0.xx rad/s' in the primitives table"
grep -qiE '(src|href)="(https?:)?//' R1/report.html && fail "external reference in the page" \
  || pass "no external reference"
grep -qi "<script" R1/report.html && fail "the page has a script" || pass "no script"
grep -q "No held-out dataset" R1/report.html && pass "says when no held-out set was given" \
  || fail "evaluation section without --heldout"
ls -a R1 R1/figures | grep -q "tmp" && fail "temporary files left behind" \
  || pass "no temporary files"

# The same inputs give the same page, byte for byte; a rerun into the same directory replaces it.
"$COTEACH" report D/manifest.yaml p.yaml --out R2 >/dev/null 2>&1
cmp -s R1/report.html R2/report.html && pass "report.html is byte-identical" \
  || fail "report.html differs between runs"
cp R1/report.html before.html
"$COTEACH" report D/manifest.yaml p.yaml --out R1 >/dev/null 2>&1 \
  && cmp -s before.html R1/report.html && pass "rerun into the same directory" \
  || fail "rerun into the same directory"

"$COTEACH" report D/manifest.yaml p.yaml --out R3 --heldout H/manifest.yaml \
  >/dev/null 2>err3.txt && pass "report --heldout runs" || fail "report --heldout: $(cat err3.txt)"
want=$("$COTEACH" evaluate p.yaml H/manifest.yaml --json \
  | python3 -c 'import json,sys; j=json.load(sys.stdin); print("%.1f %%" % (100*j["policy"]["top1"]))')
grep -qF "$want" R3/report.html && pass "held-out top-1 as coteach evaluate ($want)" \
  || fail "held-out top-1 $want not in the page"

expect_error "bad manifest path" "no/such/manifest.yaml" -- \
  "$COTEACH" report no/such/manifest.yaml p.yaml --out R4
printf 'robot: robot.yaml\ndemos:\n  - file: demo_000.csv\n    objects: {pile: [0, 0, 0]}\n' \
  > D/bad.yaml
expect_error "manifest without the policy's objects" "D/bad.yaml:3" "demos[0].objects" \
  "truck" -- "$COTEACH" report D/bad.yaml p.yaml --out R4
expect_error "policy that is not a policy" "D/manifest.yaml" -- \
  "$COTEACH" report D/manifest.yaml D/manifest.yaml --out R4
printf 'x' > notadir
expect_error "--out is a file" "--out" -- "$COTEACH" report D/manifest.yaml p.yaml --out notadir
mkdir -p nognuplot
ln -sf "$(command -v dot)" nognuplot/dot
expect_error "no gnuplot" "gnuplot not found" -- env PATH="$WORK/nognuplot" \
  "$COTEACH" report D/manifest.yaml p.yaml --out R5
mkdir -p nodot
ln -sf "$(command -v gnuplot)" nodot/gnuplot
expect_error "no dot" "dot not found" "graphviz" -- env PATH="$WORK/nodot" \
  "$COTEACH" report D/manifest.yaml p.yaml --out R5
[ ! -e R4 ] && [ ! -e R5 ] && pass "failed runs leave no output" || fail "failed run wrote output"
finish
