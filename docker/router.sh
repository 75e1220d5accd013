#!/bin/sh
# The router container between the compose networks "flight" and "ground" (IP forwarding is
# switched on by the compose file's sysctls). DDS does not relay: a container attached to both
# networks (the plant) talks to both sides itself, but the observer (flight only) and the
# controllers (ground only) need an IP path between them, and this is it.
#
# tc netem variant (docker-compose.tc.yml, kernels that have sch_netem): SKYARM_TC_NETEM, e.g.
# "delay 10ms", is applied as a root qdisc on the router's interfaces toward both networks, so
# the observer-controller link is slowed in both directions (and nothing else: the plant,
# reference and logger reach the controllers directly over "ground").
set -eu
forward=$(cat /proc/sys/net/ipv4/ip_forward)
if [ "$forward" != 1 ]; then
  echo "router: net.ipv4.ip_forward is $forward (the compose file sets it to 1)" >&2
  exit 1
fi
if [ -n "${SKYARM_TC_NETEM:-}" ]; then
  for subnet in $SKYARM_ROUTER_SUBNETS; do
    dev=$(ip -o -4 addr show to "$subnet" | awk '{print $2; exit}')
    if [ -z "$dev" ]; then
      echo "router: no interface in $subnet" >&2
      exit 1
    fi
    # shellcheck disable=SC2086 # SKYARM_TC_NETEM is a list of netem arguments
    tc qdisc replace dev "$dev" root netem $SKYARM_TC_NETEM
    echo "router: $dev ($subnet): $(tc qdisc show dev "$dev")" >&2
  done
fi
echo "router: forwarding between $SKYARM_ROUTER_SUBNETS" >&2
exec sleep infinity
