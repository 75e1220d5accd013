#!/bin/sh
# Entrypoint of every SkyArm container (docker/Dockerfile, docker/docker-compose.yml):
#
#   1. SKYARM_ROUTES: routes to add before the process starts, ';'-separated `ip route`
#      arguments, e.g. "172.28.2.0/24 via 172.28.1.2". The observer (network "flight" only)
#      and the controllers ("ground" only) reach each other through the router container;
#      needs cap_add NET_ADMIN (the compose file gives it to exactly those services).
#   2. Latency injection on the observer-controller link: when SKYARM_LINK_NETEM is set (the
#      compose file passes the host's SKYARM_NETEM into it), SKYARM_NETEM becomes
#      "$SKYARM_LINK_NETEM,dst=<a>,dst=<b>..." with the addresses in SKYARM_NETEM_DST, so the
#      process (common/netem, user-space) delays only its datagrams to the other side of the
#      link. Unset or empty: SKYARM_NETEM is unset, no latency injection.
#   3. Drops root (uid/gid 10001, user "skyarm") unless SKYARM_RUN_AS_ROOT=1 (the router, which
#      configures `tc` in the netem override), keeping CAP_SYS_NICE and CAP_IPC_LOCK where the
#      service has them (realtime execution), then execs the command: the component is PID 1
#      and gets SIGTERM from `docker stop` directly.
# A bad route or a failing `ip` exits 2 naming the route.
set -eu

if [ -n "${SKYARM_ROUTES:-}" ]; then
  old_ifs=$IFS
  IFS=';'
  for route in $SKYARM_ROUTES; do
    IFS=$old_ifs
    # shellcheck disable=SC2086 # the route is a list of ip arguments
    if ! ip route replace $route; then
      echo "entrypoint: SKYARM_ROUTES: 'ip route replace $route' failed" >&2
      exit 2
    fi
    echo "entrypoint: route $route" >&2
    IFS=';'
  done
  IFS=$old_ifs
fi

if [ -n "${SKYARM_LINK_NETEM:-}" ]; then
  spec=$SKYARM_LINK_NETEM
  for dst in ${SKYARM_NETEM_DST:-}; do spec="$spec,dst=$dst"; done
  SKYARM_NETEM=$spec
  export SKYARM_NETEM
  echo "entrypoint: SKYARM_NETEM=$SKYARM_NETEM" >&2
else
  unset SKYARM_NETEM
fi

if [ "$#" -eq 0 ]; then
  echo "entrypoint: no command" >&2
  exit 2
fi
if [ "$(id -u)" = 0 ] && [ "${SKYARM_RUN_AS_ROOT:-0}" != 1 ]; then
  # Of the container's capabilities, the unprivileged process keeps (as ambient capabilities)
  # only CAP_SYS_NICE and CAP_IPC_LOCK, and only when the service was given them (cap_add):
  # SCHED_FIFO and mlockall for realtime execution. Bits 23 and 14 of the bounding set.
  bounding=$(awk '/^CapBnd/ {print $2}' /proc/self/status)
  keep=""
  if [ $(( (0x$bounding >> 23) & 1 )) = 1 ]; then keep="$keep,+sys_nice"; fi
  if [ $(( (0x$bounding >> 14) & 1 )) = 1 ]; then keep="$keep,+ipc_lock"; fi
  if [ -n "$keep" ]; then
    exec setpriv --reuid=10001 --regid=10001 --clear-groups --inh-caps="-all$keep" \
      --ambient-caps="${keep#,}" -- "$@"
  fi
  exec setpriv --reuid=10001 --regid=10001 --clear-groups --inh-caps=-all -- "$@"
fi
exec "$@"
