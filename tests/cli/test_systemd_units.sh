#!/usr/bin/env bash
# deploy/systemd: the service and discovery-server units pass `systemd-analyze verify` (every
# instance the site uses), and keep the hardening docs/deployment.md promises.
source "$(dirname "$0")/lib.sh"
cd "$WORK"
if ! command -v systemd-analyze >/dev/null; then
  echo "systemd-analyze not found: skipped"
  exit 77
fi
units="$SRC/deploy/systemd"
for i in ingest segmenter trainer policy-server display sim; do
  cp "$units/coteach@.service" "coteach@$i.service"
  # The binaries are not installed here: that one complaint is expected, any other is a defect.
  out=$(systemd-analyze verify --man=no "./coteach@$i.service" 2>&1 \
        | grep -v "Command /usr/local/bin/coteach-$i is not executable" || true)
  [ -z "$out" ] && pass "coteach@$i.service verifies" || fail "coteach@$i.service: $out"
done
for k in 0 1; do
  cp "$units/coteach-discovery@.service" "coteach-discovery@$k.service"
  out=$(systemd-analyze verify --man=no "./coteach-discovery@$k.service" 2>&1 || true)
  [ -z "$out" ] && pass "coteach-discovery@$k.service verifies" || fail "discovery@$k: $out"
done
for key in NoNewPrivileges=yes ProtectSystem=strict StateDirectory=coteach/%i Restart=on-failure \
           "UnsetEnvironment=ROS_DISCOVERY_SERVER FASTRTPS_DEFAULT_PROFILES_FILE"; do
  grep -qxF "$key" "$units/coteach@.service" && pass "coteach@.service has $key" \
    || fail "coteach@.service lacks $key"
done
grep -qxF "KillSignal=SIGINT" "$units/coteach-discovery@.service" \
  && pass "discovery servers stop with SIGINT (clients re-register when they return)" \
  || fail "discovery server unit does not stop with SIGINT"
finish
