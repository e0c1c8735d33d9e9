#!/usr/bin/env bash
# Installs what is missing, builds, and runs every test (ctest). Extra arguments go to ctest,
# e.g. deploy/test.sh -L unit   or   deploy/test.sh -R Segmentation
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
"$root/deploy/setup.sh"
# Browser tests (tests/browser): playwright-core pinned by its lockfile, into
# tests/browser/node_modules. Idempotent and offline-safe: nothing is fetched when the installed
# version is the locked one. It drives Debian's /usr/bin/chromium and downloads no browser.
browser="$root/tests/browser"
want=$(node -p "require('$browser/package-lock.json').packages['node_modules/playwright-core'].version" 2>/dev/null || true)
have=$(node -p "require('$browser/node_modules/playwright-core/package.json').version" 2>/dev/null || true)
if [ -n "$want" ] && [ "$want" != "$have" ]; then
  if ! command -v npm >/dev/null; then
    # Debian's nodejs comes without npm (a NodeSource nodejs bundles it and conflicts with it).
    sudo_cmd=()
    [ "$(id -u)" -eq 0 ] || sudo_cmd=(sudo)
    export DEBIAN_FRONTEND=noninteractive
    "${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends npm
  fi
  (cd "$browser" && npm ci --no-audit --no-fund)
fi
# Tests never inherit a site's DDS discovery settings.
unset ROS_DISCOVERY_SERVER FASTRTPS_DEFAULT_PROFILES_FILE
cd "$root/build"
ctest --output-on-failure -j 2 --timeout 600 "$@"
