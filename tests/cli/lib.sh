# Helpers for the command-line tests: each test script gets the coteach binary and the source dir.
set -euo pipefail
COTEACH=$1
SRC=$2
WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT
failures=0
passes=0
pass() { passes=$((passes + 1)); echo "ok: $*"; }
fail() { failures=$((failures + 1)); echo "FAIL: $*"; }
# expect_error NAME PATTERN... -- CMD...: CMD must exit non-zero and stderr must contain every
# pattern (fixed strings).
expect_error() {
  local name=$1; shift
  local patterns=()
  while [ "$1" != "--" ]; do patterns+=("$1"); shift; done
  shift
  local err="$WORK/stderr.txt" rc=0
  "$@" >/dev/null 2>"$err" || rc=$?
  if [ "$rc" -eq 0 ]; then fail "$name: exit 0, expected an error"; return; fi
  for p in "${patterns[@]}"; do
    if ! grep -qF -- "$p" "$err"; then fail "$name: message lacks '$p': $(cat "$err")"; return; fi
  done
  pass "$name (exit $rc): $(head -c 200 "$err")"
}
finish() {
  echo "$passes passed, $failures failed"
  [ "$failures" -eq 0 ]
}
