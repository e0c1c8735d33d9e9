#!/usr/bin/env bash
# The main job on the embedded default: the whole coteach system as separate processes on
# loopback DDS. Simulated expert demonstrations of the 1/14-scale excavator go through ingest ->
# segmenter -> trainer -> policy server; a simulated novice then loads the truck guided by the
# instructions; the script prints what happened and stops everything.
# First deploy/setup.sh: it installs the missing Debian packages and builds, one line per step
# and the build's progress (on a fresh machine about 15 min; one line when there is nothing to do).
# Usage: deploy/demo.sh [--keep-running]   (outputs in out/demo, or $COTEACH_DEMO_DIR)
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
case "${1:-}" in
  -h | --help)
    sed -n '2,8s/^# \{0,1\}//p' "${BASH_SOURCE[0]}"
    "$root/deploy/run-demo.sh" --help | sed -n '/^Environment:/,$p'  # they apply here too
    exit 0 ;;
  "" | --keep-running) ;;
  *) echo "demo.sh: unknown argument '$1' (usage: deploy/demo.sh [--keep-running])" >&2; exit 2 ;;
esac
"$root/deploy/setup.sh"
exec "$root/deploy/run-demo.sh" "$root/build" "${COTEACH_DEMO_DIR:-$root/out/demo}" "$@"
