#!/bin/bash
# Leak detector: runs DDS tests inside a private network namespace that has, besides loopback,
# one veth interface carrying the default route, and asserts that not a single packet left
# through it. A participant configured correctly (loopback only) sends nothing there; one that
# fell back to Fast DDS defaults would multicast discovery on it.
# Usage: test_network_leak.sh TEST_BINARY [GTEST_FILTER]
#        test_network_leak.sh --command PROGRAM [ARGS...]   (any program, e.g. the demo)
set -euo pipefail
if [ "$1" = "--command" ]; then
  shift
  mode=command
else
  mode=gtest
fi
if ! unshare -rn true 2>/dev/null; then
  echo "user + network namespaces unavailable: skipping"
  exit 77
fi
exec unshare -rn bash -s "$mode" "$@" <<'INNER'
set -euo pipefail
mode=$1
shift
ip link set lo up
ip link add v0 type veth peer name v1
ip link set v0 addrgenmode none   # no IPv6 link-local address: the kernel itself stays quiet
ip link set v1 addrgenmode none
ip addr add 10.99.0.1/24 dev v0
ip link set v0 up
ip link set v1 up
ip route add default dev v0       # anything not for loopback would leave through v0
tx() {  # transmitted packets of v0 (the line after the "TX:" header of ip -s)
  ip -s link show v0 | awk '/TX:/ { getline; print $2; exit }'
}
before=$(tx)
unset ROS_DISCOVERY_SERVER FASTRTPS_DEFAULT_PROFILES_FILE
if [ "$mode" = gtest ]; then
  "$1" --gtest_filter="${2:-*}"
else
  "$@"
fi
after=$(tx)
echo "packets sent on the non-loopback interface: $((after - before))"
test "$after" -eq "$before"
INNER
