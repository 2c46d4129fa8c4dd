#!/usr/bin/env bash
# DDS across hosts: rt_sim and the reader in two network namespaces joined by
# a veth pair that this test makes and removes. UDPv4 only (no shared
# memory), unicast discovery between the two addresses: discovery and
# delivery must cross the veth. Needs root and network namespaces: skipped
# (exit 77) with the reason otherwise.
set -uo pipefail
BUILD=$1
SRC=$2
if [ "$(id -u)" -ne 0 ]; then echo "SKIP: needs root to create network namespaces"; exit 77; fi
A="xva$$"; B="xvb$$"; VA="xvva$$"; VB="xvvb$$"
cleanup() { ip netns del "$A" 2>/dev/null; ip netns del "$B" 2>/dev/null; rm -rf "$OUT"; }
OUT=$(mktemp -d)
trap cleanup EXIT
if ! ip netns add "$A" 2>"$OUT/err"; then echo "SKIP: ip netns add failed: $(head -1 "$OUT/err")"; exit 77; fi
ip netns add "$B" || exit 1
ip link add "$VA" type veth peer name "$VB" || { echo "SKIP: veth unsupported"; exit 77; }
ip link set "$VA" netns "$A" && ip link set "$VB" netns "$B" || exit 1
ip -n "$A" addr add 10.213.7.1/24 dev "$VA" && ip -n "$A" link set "$VA" up && ip -n "$A" link set lo up || exit 1
ip -n "$B" addr add 10.213.7.2/24 dev "$VB" && ip -n "$B" link set "$VB" up && ip -n "$B" link set lo up || exit 1
PART="it_netns_$$"

ip netns exec "$B" "$BUILD/hil_server/xvert_listen" --topic frames --partition "$PART" \
  --qos "$SRC/config/dds/xvert_qos.xml" --no-shm --peer 10.213.7.1 --duration 40 --until-unmatched \
  --expect-count 600 >"$OUT/listen.txt" 2>&1 &
LISTEN=$!
ip netns exec "$A" "$BUILD/rt_sim/xvert_rt_sim" --mode sil --duration 3 --partition "$PART" --no-shm \
  --peer 10.213.7.2 --wait-readers 1 --quiet >"$OUT/rt_sim.txt" 2>&1
rc_sim=$?
rc=0
wait "$LISTEN" || rc=$?
cat "$OUT/rt_sim.txt" "$OUT/listen.txt"
[ "$rc_sim" -eq 0 ] || { echo "FAIL: rt_sim exited $rc_sim"; exit 1; }
exit "$rc"
