#!/bin/sh
# The router container between the compose networks "flight" (the observer) and "ground"
# (everything else); IP forwarding is switched on by the compose file's sysctls. DDS does not
# relay samples, so the observer's traffic needs an IP path to the other side, and this is it.
#
# tc netem variant (docker-compose.tc.yml, kernels that have sch_netem): SKYARM_TC_NETEM, e.g.
# "delay 10ms", is applied as a root qdisc on the router's interfaces toward both networks, so
# every path to and from the observer is slowed in both directions (the rest of the system
# shares the "ground" network and is not). Without sch_netem the router exits 1 at start.
set -eu
forward=$(cat /proc/sys/net/ipv4/ip_forward)
if [ "$forward" != 1 ]; then
  echo "router: net.ipv4.ip_forward is $forward (the compose file sets it to 1)" >&2
  exit 1
fi
if [ -n "${SKYARM_TC_NETEM:-}" ]; then
  # A kernel without the netem qdisc (sch_netem) would run the demo without the delay the user
  # asked for: refuse, and say what to use instead.
  if ! tc qdisc add dev lo root netem delay 0ms 2>/tmp/netem-probe; then
    echo "router: SKYARM_TC_NETEM='$SKYARM_TC_NETEM' needs the kernel's netem qdisc (sch_netem)," \
      "which this kernel does not have ($(cat /tmp/netem-probe)); use the user-space" \
      "injection instead: SKYARM_NETEM=delay=10ms without docker-compose.tc.yml" >&2
    exit 1
  fi
  tc qdisc del dev lo root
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
