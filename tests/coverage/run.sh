#!/usr/bin/env bash
# Line and branch coverage of common/ by the unit tier (docs/testing.md, "Coverage"), on demand.
# Needs gcov (with g++) and lcov, both installed by deploy/setup.sh (deploy/debian-packages.txt).
# Builds a Coverage build (gcov instrumentation, CMAKE_BUILD_TYPE=Coverage) in
# build-coverage/, runs `ctest -L unit`, and prints the lcov summary of common/ and the per-file
# table; the filtered tracefile is build-coverage/coverage/common.info, an HTML report with
# --html (build-coverage/coverage/html).
# --core: only common/core and its own tests (tests/coverage/core, build-coverage-core/): minutes
# instead of a full build, a lower bound for the core (other unit tests exercise it too).
#   tests/coverage/run.sh [--core] [--html] [--build-dir DIR] [--jobs N]
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
build=""
jobs=2
html=0
core=0
while [ $# -gt 0 ]; do
  case "$1" in
    --core) core=1 ;;
    --html) html=1 ;;
    --build-dir) build=$(realpath -m "$2"); shift ;;
    --jobs) jobs=$2; shift ;;
    *) echo "usage: $0 [--core] [--html] [--build-dir DIR] [--jobs N]" >&2; exit 2 ;;
  esac
  shift
done
source_dir="$root"
scope="$root/common/*"
if [ "$core" = 1 ]; then
  source_dir="$root/tests/coverage/core"
  scope="$root/common/core/*"
  build=${build:-$root/build-coverage-core}
fi
build=${build:-$root/build-coverage}
for tool in gcov lcov; do
  command -v "$tool" >/dev/null || { echo "$0: $tool not found (run deploy/setup.sh)" >&2; exit 2; }
done
unset ROS_DISCOVERY_SERVER FASTRTPS_DEFAULT_PROFILES_FILE
options=(-DCMAKE_BUILD_TYPE=Coverage)
command -v ccache >/dev/null && options+=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
[ "$core" = 1 ] || options+=(-DCOTEACH_BUILD_BENCH=OFF)
cmake -S "$source_dir" -B "$build" -G Ninja "${options[@]}" >/dev/null
# The unit tier's executables only (the DDS services and browser tiers are not needed).
mapfile -t targets < <(python3 - "$root" "$core" <<'EOF'
import re, sys
from pathlib import Path
root = Path(sys.argv[1])
names = {p.stem for p in (root / "tests" / "unit").glob("test_*.cpp")}
if sys.argv[2] == "1":
    names = {n for n in names if n.startswith("test_core_")}
for cm in ([] if sys.argv[2] == "1" else (root / "tests").rglob("CMakeLists.txt")):
    for m in re.finditer(r"gtest_discover_tests\((\w+)([^)]*)\)", cm.read_text(), re.S):
        if re.search(r"LABELS\s+unit\b", m.group(2)):
            names.add(m.group(1))
print("\n".join(sorted(names)))
EOF
)
cmake --build "$build" -j "$jobs" --target "${targets[@]}"
out="$build/coverage"
mkdir -p "$out"
lcov --quiet --zerocounters --directory "$build"
(cd "$build" && ctest -L unit -j "$jobs" --timeout 600 --output-on-failure)
rc="--rc lcov_branch_coverage=1"
# shellcheck disable=SC2086
lcov --quiet $rc --capture --directory "$build" --output-file "$out/all.info" 2>/dev/null
# shellcheck disable=SC2086
lcov --quiet $rc --extract "$out/all.info" "$scope" --output-file "$out/common.info"
echo "coverage of ${scope#"$root"/} by ctest -L unit:"
# shellcheck disable=SC2086
lcov $rc --summary "$out/common.info" 2>&1 | grep -E "lines|functions|branches"
# shellcheck disable=SC2086
lcov $rc --list "$out/common.info" | sed "s|$root/||"
if [ "$html" = 1 ]; then
  # shellcheck disable=SC2086
  genhtml --quiet $rc --prefix "$root" --output-directory "$out/html" "$out/common.info"
  echo "HTML report: $out/html/index.html"
fi
