#!/usr/bin/env bash
# Every kind of bad input gives one clear message naming file, line and field, a non-zero exit,
# and no output file.
source "$(dirname "$0")/lib.sh"
cd "$WORK"
"$COTEACH" --log-level warn simulate --demos 2 --seed 9 --cycles 1 --out good >/dev/null
"$COTEACH" --log-level warn train good/manifest.yaml --out good.yaml >/dev/null

# case NAME: a copy of the good dataset to break
case_dir() { rm -rf "$1"; cp -r good "$1"; }
no_output() { [ ! -e "$1" ] && pass "$2: no output written" || fail "$2: output $1 exists"; }

case_dir missing_col
cut -d, -f1,3- good/demo_000.csv > missing_col/demo_000.csv   # drops swing.pos
expect_error "missing column" "demo_000.csv:1" "swing.pos" -- \
  "$COTEACH" train missing_col/manifest.yaml --out missing_col.yaml
no_output missing_col.yaml "missing column"

case_dir non_numeric
awk -F, -v OFS=, 'NR==5 {$3="abc"} {print}' good/demo_000.csv > non_numeric/demo_000.csv
expect_error "non-numeric field" "demo_000.csv:5" "boom.pos" -- \
  "$COTEACH" segment non_numeric/manifest.yaml --out non_numeric.csv
no_output non_numeric.csv "non-numeric field"

case_dir nan_value
awk -F, -v OFS=, 'NR==7 {$4="nan"} {print}' good/demo_001.csv > nan_value/demo_001.csv
expect_error "NaN" "demo_001.csv:7" "arm.pos" -- \
  "$COTEACH" train nan_value/manifest.yaml --out nan.yaml
no_output nan.yaml "NaN"

case_dir inf_value
awk -F, -v OFS=, 'NR==9 {$6="inf"} {print}' good/demo_001.csv > inf_value/demo_001.csv
expect_error "inf" "demo_001.csv:9" "swing.vel" -- \
  "$COTEACH" train inf_value/manifest.yaml --out inf.yaml

case_dir time_back
awk -F, -v OFS=, 'NR==12 {$1="0.0"} {print}' good/demo_000.csv > time_back/demo_000.csv
expect_error "non-increasing time" "demo_000.csv:12" "time" -- \
  "$COTEACH" train time_back/manifest.yaml --out time_back.yaml

case_dir too_few
head -3 good/demo_000.csv > too_few/demo_000.csv
expect_error "too few samples" "demo_000.csv" "time" -- \
  "$COTEACH" train too_few/manifest.yaml --out too_few.yaml

case_dir missing_file
rm missing_file/demo_001.csv
expect_error "manifest names a missing file" "manifest.yaml" "demos[1].file" -- \
  "$COTEACH" train missing_file/manifest.yaml --out missing_file.yaml
no_output missing_file.yaml "missing file"

case_dir unknown_object
awk '/demo_001.csv/ {seen=1} seen && /pile/ && !done {sub(/pile/, "tub"); done=1} {print}' \
  good/manifest.yaml > unknown_object/manifest.yaml
expect_error "unknown object" "manifest.yaml" "demos[1].objects" -- \
  "$COTEACH" train unknown_object/manifest.yaml --out unknown_object.yaml

# A policy trained for another robot.
"$COTEACH" --log-level warn simulate --robot "$SRC/config/robots/wheel_loader.yaml" --demos 2 \
  --cycles 1 --seed 2 --out loader >/dev/null
"$COTEACH" --log-level warn train loader/manifest.yaml --out loader.yaml >/dev/null
expect_error "policy for another robot" "loader.yaml" "robot" -- \
  "$COTEACH" evaluate loader.yaml good/manifest.yaml
expect_error "policy for another robot (instruct)" "loader.yaml" -- \
  "$COTEACH" instruct loader.yaml good/manifest.yaml --out other.jsonl
no_output other.jsonl "policy for another robot"

# A truncated policy file.
head -c $(($(wc -c < good.yaml) / 2)) good.yaml > truncated.yaml
expect_error "truncated policy" "truncated.yaml" -- "$COTEACH" inspect truncated.yaml
# A policy with one number changed (content hash no longer matches).
sed '0,/members: [0-9]*/s//members: 999/' good.yaml > tampered.yaml
expect_error "tampered policy" "tampered.yaml" "content_hash" -- "$COTEACH" inspect tampered.yaml

# Bad parameters.
expect_error "eta out of range" "eta" -- "$COTEACH" train good/manifest.yaml --eta 1.5 --out x.yaml
printf 'segmentation:\n  eta: 0.5\n  colour: red\n' > bad_config.yaml
expect_error "unknown config key" "bad_config.yaml:3" "colour" -- \
  "$COTEACH" train good/manifest.yaml --config bad_config.yaml --out y.yaml
no_output y.yaml "unknown config key"
finish
