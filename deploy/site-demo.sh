#!/usr/bin/env bash
# The three-host site, secured, in network namespaces (root): trains on `server`, serves and
# displays in `cab`, a simulated novice works on `robot`, an intruder fails; then tears
# everything down. Builds first (deploy/setup.sh). Usage: deploy/site-demo.sh [OUT_DIR]
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
"$root/deploy/setup.sh"
unset ROS_DISCOVERY_SERVER FASTRTPS_DEFAULT_PROFILES_FILE
exec python3 "$root/deploy/site_demo.py" "$root/build" "$root" "$@"
