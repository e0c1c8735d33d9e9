#!/usr/bin/env bash
# The main job on the embedded default: the whole coteach system as separate processes on
# loopback DDS. Simulated expert demonstrations of the 1/14-scale excavator go through ingest ->
# segmenter -> trainer -> policy server; a simulated novice then loads the truck guided by the
# instructions; the script prints what happened and stops everything.
# Usage: deploy/demo.sh [--keep-running]   (outputs in out/demo, or $COTEACH_DEMO_DIR)
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
"$root/deploy/setup.sh" >/dev/null
exec "$root/deploy/run-demo.sh" "$root/build" "${COTEACH_DEMO_DIR:-$root/out/demo}" "$@"
