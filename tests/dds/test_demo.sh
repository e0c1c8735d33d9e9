#!/bin/bash
# The demo (deploy/run-demo.sh: every service as its own process on loopback DDS) run end to end
# with one guided cycle; asserts on what it reports. Run by ctest inside test_network_leak.sh, so
# it also proves that the whole system sends nothing off loopback.
# Usage: test_demo.sh SOURCE_DIR BUILD_DIR
set -euo pipefail
src=$1
build=$2
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
log=$out/demo.txt
COTEACH_DEMO_DOMAIN=228 COTEACH_DEMO_CYCLES=1 COTEACH_DEMO_SPEED=8 \
  bash "$src/deploy/run-demo.sh" "$build" "$out/demo" | tee "$log"
fail() { echo "FAIL: $*" >&2; exit 1; }
grep -q "byte-identical to offline" "$log" || fail "DDS-trained policy differs from coteach train"
grep -Eq "^   policy_version: [1-9]" "$log" || fail "no policy version was served"
grep -Eq "^   cycles_completed: [1-9]" "$log" || fail "the novice completed no cycle"
grep -Eq "^   instructions_per_second: [1-9]" "$log" || fail "no instructions arrived"
grep -q "all stopped cleanly" "$log" || fail "a service did not stop cleanly"
test -s "$out/demo/segmentation.png" || fail "no segmentation plot"
echo "demo ok"
