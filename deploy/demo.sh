#!/usr/bin/env bash
# The main job on the embedded default: simulate expert demonstrations with the 1/14-scale
# excavator, segment them, train the instruction policy, and replay held-out demonstrations
# through it. Outputs go to out/demo (or $COTEACH_DEMO_DIR).
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
"$root/deploy/setup.sh" >/dev/null
bin="$root/build/services/cli/coteach"
out=${COTEACH_DEMO_DIR:-$root/out/demo}
mkdir -p "$out"

echo "== 1. simulate expert demonstrations (training: seed 1, held-out: seed 1001)"
"$bin" --log-level warn simulate --demos 6 --seed 1 --out "$out/train"
"$bin" --log-level warn simulate --demos 3 --seed 1001 --out "$out/heldout"
echo "== 2. action-primitive segmentation"
"$bin" --log-level warn segment "$out/train/manifest.yaml" --out "$out/segments.csv"
gnuplot -e "demo='$out/train/demo_000.csv'; segments='$out/segments.csv'; name='demo_000'; tmax=30; out='$out/segmentation.png'" \
  "$root/deploy/plots/segmentation.gp"
echo "   plot of the first 30 s of demo_000: $out/segmentation.png"
echo "== 3. DPMIRL subgoals + instruction policy"
"$bin" --log-level warn train "$out/train/manifest.yaml" --out "$out/policy.yaml"
echo "== 4. replay the held-out demonstrations through the policy"
"$bin" --log-level warn instruct "$out/policy.yaml" "$out/heldout/manifest.yaml" \
  --out "$out/instructions.jsonl"
"$bin" --log-level warn evaluate "$out/policy.yaml" "$out/heldout/manifest.yaml"
echo
echo "policy: $out/policy.yaml   (coteach inspect $out/policy.yaml)"
