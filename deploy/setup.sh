#!/usr/bin/env bash
# Installs the Debian packages listed in deploy/debian-packages.txt (only those missing; apt-get
# update only when something is missing), then configures and builds coteach into build/.
# Idempotent: a second run installs nothing and rebuilds only what changed.
#
# Output: one line per step it has to take ("installing N Debian packages", "configuring",
# "building") and the build's progress: a live line on a terminal, a line every 10 % otherwise.
# With nothing to do (packages present, build up to date) it prints one line. What apt-get, cmake
# and the compiler print goes to a log file, $COTEACH_SETUP_LOG (default build/setup.log), whose
# path is printed when a step fails, with the part of it that shows the error.
# Usage: deploy/setup.sh [--verbose]   (--verbose: the tools' output too, as it comes)
# Environment: COTEACH_BUILD_TYPE (Release), COTEACH_SETUP_LOG.
set -euo pipefail
shopt -s lastpipe  # the progress readers at the end of pipelines run in this shell
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
verbose=0
case "${1:-}" in
  "") ;;
  -v | --verbose) verbose=1 ;;
  -h | --help) sed -n '2,12s/^# \{0,1\}//p' "${BASH_SOURCE[0]}"; exit 0 ;;
  *) echo "setup: unknown argument '$1' (usage: deploy/setup.sh [--verbose])" >&2; exit 2 ;;
esac
log=${COTEACH_SETUP_LOG:-$root/build/setup.log}
mkdir -p "$(dirname "$log")"
log=$(cd "$(dirname "$log")" && pwd)/$(basename "$log")
: >"$log"
exec 3>>"$log"
live=0
[ -t 1 ] && live=1
did=0  # a step had work to do

say() { echo "setup: $*"; }
shown=0  # a live line is on the terminal
clear_line() { [ "$shown" -eq 0 ] || printf '\r\033[K'; shown=0; }
show_live() {  # TEXT: the live line, cut to the terminal's width
  local cols
  cols=$(tput cols 2>/dev/null || echo "${COLUMNS:-80}")
  local text=$1
  [ "${#text}" -lt "$cols" ] || text=${text:0:$((cols - 1))}
  printf '\r\033[K%s' "$text"
  shown=1
}
elapsed() {  # SECONDS_SINCE: "3 min 07 s" / "42 s"
  local s=$(($(date +%s) - $1))
  if [ "$s" -ge 60 ]; then
    printf '%d min %02d s' $((s / 60)) $((s % 60))
  else
    printf '%d s' "$s"
  fi
}
failed() {  # WHAT EXCERPT_COMMAND...: the step failed; show where to look
  local what=$1
  shift
  clear_line
  echo "setup: $what failed; full log: $log" >&2
  "$@" >&2 || true
  exit 1
}
log_tail() { tail -n 25 "$log" | sed -e 's/^/  | /'; }
first_build_error() {
  if grep -q '^FAILED: ' "$log"; then
    grep -m 1 -A 30 '^FAILED: ' "$log" | sed -e 's/^/  | /'
  else
    log_tail
  fi
}

# --- Debian packages -----------------------------------------------------------------------
mapfile -t wanted < <(sed -e 's/#.*//' -e 's/[[:space:]]//g' "$root/deploy/debian-packages.txt" | grep -v '^$')
missing=()
for p in "${wanted[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed' || missing+=("$p")
done
apt_progress() {  # reads apt-get install's output: downloads (Get:) and set-ups count
  local line total=0 gets=0 setups=0 decile=0 pct
  while IFS= read -r line; do
    printf '%s\n' "$line" >&3
    [ "$verbose" -eq 0 ] || printf '%s\n' "$line"
    if [[ $line =~ ([0-9]+)\ newly\ installed ]]; then
      total=${BASH_REMATCH[1]}
      [ "$total" -eq 0 ] || say "  $total packages with their dependencies"
      continue
    fi
    case "$line" in
      Get:*) gets=$((gets + 1)) ;;
      "Setting up "*) setups=$((setups + 1)) ;;
      *) continue ;;
    esac
    [ "$total" -gt 0 ] || continue
    pct=$(((gets + setups) * 100 / (2 * total)))
    [ "$pct" -le 100 ] || pct=100
    if [ "$live" -eq 1 ]; then
      show_live "setup:   $pct % ${line%% ...}"
    elif [ $((pct / 10)) -gt "$decile" ]; then
      decile=$((pct / 10))
      say "  packages $((decile * 10)) % (downloaded $gets, set up $setups of $total)"
    fi
  done
  clear_line
}
if [ ${#missing[@]} -gt 0 ]; then
  did=1
  t0=$(date +%s)
  noun=packages
  [ ${#missing[@]} -ne 1 ] || noun=package
  say "installing ${#missing[@]} Debian $noun (apt-get update, then install; log: $log)…"
  echo "setup: missing: ${missing[*]}" >&3
  sudo_cmd=()
  if [ "$(id -u)" -ne 0 ]; then
    sudo_cmd=(sudo)
    sudo -n true 2>/dev/null || say "apt-get needs root: sudo asks for your password"
  fi
  # env inside sudo: sudo's env_reset would drop an exported DEBIAN_FRONTEND.
  apt=("${sudo_cmd[@]}" env DEBIAN_FRONTEND=noninteractive apt-get)
  "${apt[@]}" update -q </dev/null >&3 2>&1 || failed "apt-get update" log_tail
  if ! "${apt[@]}" install -y -q --no-install-recommends "${missing[@]}" </dev/null 2>&1 \
      | apt_progress; then
    failed "apt-get install" log_tail
  fi
  say "packages installed in $(elapsed "$t0")"
fi

# --- configure -----------------------------------------------------------------------------
build_type=${COTEACH_BUILD_TYPE:-Release}
fresh=0
if [ ! -f "$root/build/build.ninja" ]; then
  did=1
  fresh=1
  say "configuring (cmake -G Ninja, $build_type)…"
  if [ "$verbose" -eq 1 ]; then
    cmake -S "$root" -B "$root/build" -G Ninja -DCMAKE_BUILD_TYPE="$build_type" 2>&1 \
      | tee -a "$log" || failed "configuring" log_tail
  else
    cmake -S "$root" -B "$root/build" -G Ninja -DCMAKE_BUILD_TYPE="$build_type" >&3 2>&1 \
      || failed "configuring" log_tail
  fi
fi

# --- build ---------------------------------------------------------------------------------
# Ninja's status lines "[done/total] what" (NINJA_STATUS fixed here) become the progress. Every
# run starts with "Re-checking globbed directories" (CONFIGURE_DEPENDS globs): that is no work.
built=0
build_progress() {
  local line n total what decile=0 t0 broke=0
  t0=$(date +%s)
  while IFS= read -r line; do
    printf '%s\n' "$line" >&3
    [ "$verbose" -eq 0 ] || printf '%s\n' "$line"
    case "$line" in "FAILED: "* | "ninja: build stopped"*) broke=1 ;; esac
    [[ $line =~ ^\[([0-9]+)/([0-9]+)\]\ (.*)$ ]] || continue
    n=${BASH_REMATCH[1]} total=${BASH_REMATCH[2]} what=${BASH_REMATCH[3]}
    case "$what" in
      "Re-checking globbed directories"*) continue ;;
      "Re-running CMake"*)
        did=1
        say "configuring (the CMake files changed)…"
        continue ;;
    esac
    if [ "$built" -eq 0 ]; then
      did=1
      if [ "$fresh" -eq 1 ] || [ "$total" -ge 300 ]; then
        say "building $total steps (from scratch this takes about 15 min on 2 cores)…"
      else
        say "building $total steps…"
      fi
    fi
    built=$total
    if [ "$live" -eq 1 ]; then
      show_live "setup:   [$n/$total] $((n * 100 / total)) % $what"
    elif [ $((n * 10 / total)) -gt "$decile" ] && [ "$n" -lt "$total" ]; then
      decile=$((n * 10 / total))
      say "  build $((decile * 10)) % ($n/$total steps, $(elapsed "$t0"))"
    fi
  done
  clear_line
  [ "$built" -eq 0 ] || [ "$broke" -eq 1 ] || say "built $built steps in $(elapsed "$t0")"
}
if ! NINJA_STATUS='[%f/%t] ' cmake --build "$root/build" -j 2 2>&1 | build_progress; then
  failed "the build" first_build_error
fi

[ "$did" -eq 1 ] || say "packages present, build up to date"
