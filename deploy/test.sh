#!/usr/bin/env bash
# Installs what is missing, builds, and runs every test (ctest). Extra arguments go to ctest,
# e.g. deploy/test.sh -L unit   or   deploy/test.sh -R Segmentation
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
"$root/deploy/setup.sh"
# Tests never inherit a site's DDS discovery settings.
unset ROS_DISCOVERY_SERVER FASTRTPS_DEFAULT_PROFILES_FILE
cd "$root/build"
ctest --output-on-failure -j 2 --timeout 600 "$@"
