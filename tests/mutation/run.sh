#!/usr/bin/env bash
# The mutation check of the core, on demand (docs/testing.md): every mutant of
# tests/mutation/mutants.txt built in a scratch copy of the tree and run against the unit tier.
# Takes about an hour on the 2-core machine. Arguments go to mutate.py, e.g.
#   tests/mutation/run.sh --list
#   tests/mutation/run.sh --only hysteresis-sign-flipped,ranked-depth-2
#   tests/mutation/run.sh --scratch /tmp/mut --json /tmp/mut/results.json
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
unset ROS_DISCOVERY_SERVER FASTRTPS_DEFAULT_PROFILES_FILE
exec python3 "$here/mutate.py" "$@"
