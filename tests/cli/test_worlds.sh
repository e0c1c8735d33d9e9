#!/usr/bin/env bash
# `simulate --world`: the backhoe world end to end with the real binary, and bad world names.
source "$(dirname "$0")/lib.sh"
cd "$WORK"

"$COTEACH" --log-level warn simulate --world backhoe --demos 3 --cycles 2 --seed 5 --out a \
  >/dev/null
"$COTEACH" --log-level warn simulate --world backhoe --demos 3 --cycles 2 --seed 5 --out b \
  >/dev/null
[ -f a/manifest.yaml ] && [ -f a/ground_truth.yaml ] && [ -f a/demo_002.labels.csv ] \
  && pass "backhoe dataset written" || fail "backhoe outputs missing"
cmp -s a/robot.yaml "$SRC/config/robots/backhoe.yaml" \
  && pass "robot.yaml is the shipped backhoe description" || fail "robot.yaml differs"
diff -r a b >/dev/null && pass "same seed, same bytes" || fail "backhoe output not deterministic"
head -1 a/demo_000.csv | grep -q "^time,swing.pos,boom.pos,arm.pos,bucket.pos,swing.vel" \
  && pass "demo CSV header" || fail "demo CSV header: $(head -1 a/demo_000.csv)"
# 30 Hz: the second sample is at 1/30 s.
sed -n 3p a/demo_000.csv | grep -q "^0.0333333333," && pass "30 Hz samples" \
  || fail "sample time: $(sed -n 3p a/demo_000.csv | cut -d, -f1)"
"$COTEACH" --log-level warn train a/manifest.yaml --out policy.yaml >/dev/null \
  && grep -q "name: backhoe-compact" policy.yaml \
  && pass "trains on backhoe data" || fail "training on backhoe data"

# The default world is unchanged by the option.
"$COTEACH" --log-level warn simulate --demos 1 --cycles 1 --seed 2 --out ex1 >/dev/null
"$COTEACH" --log-level warn simulate --world excavator --demos 1 --cycles 1 --seed 2 --out ex2 \
  >/dev/null
diff -r ex1 ex2 >/dev/null && pass "--world excavator is the default" || fail "default world"

expect_error "unknown world" "--world" "bulldozer" "excavator, backhoe" -- \
  "$COTEACH" simulate --world bulldozer --demos 1 --out x
expect_error "--robot with the backhoe world" "--robot" "backhoe" -- \
  "$COTEACH" simulate --world backhoe --robot "$SRC/config/robots/excavator.yaml" --demos 1 \
  --out y
[ ! -e x ] && [ ! -e y ] && pass "nothing written on bad input" || fail "output left behind"
finish
