# Override: kernel `tc netem` on the router instead of the user-space decorator, for hosts
# whose kernel has sch_netem (the development VM's has not: there the router exits 1 at start,
# saying so, and scripts/docker-demo.sh stops).
#
#   SKYARM_TC_NETEM="delay 10ms 1ms" docker-compose -f docker/docker-compose.yml \
#       -f docker/docker-compose.tc.yml up
#
# The router gets NET_ADMIN and puts a root netem qdisc on its interfaces toward both
# networks (docker/router.sh), so every path to and from the observer (the paths that go
# through the router) is slowed, both ways; the user-space injection is switched off.
version: "3.9"
services:
  router:
    cap_add: [NET_ADMIN]
    environment:
      SKYARM_TC_NETEM: ${SKYARM_TC_NETEM:-delay 10ms}
    healthcheck:
      test: ["CMD-SHELL", "test \"$$(cat /proc/sys/net/ipv4/ip_forward)\" = 1 && tc qdisc show | grep -q netem"]
  observer:
    environment:
      SKYARM_LINK_NETEM: ""
  controller:
    environment:
      SKYARM_LINK_NETEM: ""
  controller-standby:
    environment:
      SKYARM_LINK_NETEM: ""
