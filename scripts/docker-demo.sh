#!/usr/bin/env bash
# The demo in containers: one container per process (docker/docker-compose.yml), the paper
# scenario in realtime, PT-AFTSMC with a standby controller in shadow. Starts what is missing
# (the Debian packages docker.io, docker-compose and mmdebstrap; a Docker engine; a
# debian:bookworm-slim base image bootstrapped from apt when no registry is reachable), builds
# the image, runs the compose demo to its end, copies the recordings volume to --out and prints
# the logger's and the monitor's verdicts. docker/README.md says what each service does.
#
#   scripts/docker-demo.sh [--prebuilt BUILD_DIR] [--duration S] [--out DIR] [--project NAME]
#                          [--domain N] [--netem SPEC | --tc-netem SPEC] [--stop-controller-after S]
#                          [--no-monitor] [--build-only]
#
#   --prebuilt BUILD_DIR       put the executables of a host build into the image instead of
#                              compiling them in it (seconds instead of minutes)
#   --duration S               plant seconds (default: the scenario's 20)
#   --out DIR                  where the recordings go (default out/docker)
#   --project NAME             compose project name (default skyarm)
#   --domain N                 DDS domain id inside the containers (default 0)
#   --netem SPEC               user-space latency on the observer-controller link, e.g.
#                              delay=10ms,jitter=1ms (the SKYARM_NETEM syntax of the README)
#   --tc-netem SPEC            kernel netem on the router instead (docker-compose.tc.yml), e.g.
#                              "delay 10ms"; stops with an error where the kernel lacks sch_netem
#   --stop-controller-after S  `docker stop` of the controller's container S seconds after the plant's
#                              loop starts: the standby takes over (the failover demo)
#   --no-monitor               without the guarantee monitor service
#   --build-only               build the image and stop
# Exit status: 0 when the run ended and every service exited 0, 1 otherwise, 2 on bad usage or
# a missing engine.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/.." && pwd)"
# shellcheck source=scripts/setup.sh
source "$here/setup.sh"  # skyarm_apt_install
# shellcheck source=scripts/docker-lib.sh
source "$here/docker-lib.sh"

usage() { sed -n '2,/^set -euo/p' "${BASH_SOURCE[0]}" | sed '$d' | sed 's/^# \{0,1\}//' >&2; exit 2; }
number() { [[ "$2" =~ ^[0-9]+([.][0-9]+)?$ ]] || { echo "docker-demo: $1 needs a number of seconds, got '$2'" >&2; exit 2; }; }

prebuilt="" duration="" out="$root/out/docker" project="skyarm" domain=0 stop_after="" monitor=1 build_only=0
netem="" tc_netem=""
while [ $# -gt 0 ]; do
  case "$1" in
    --prebuilt) [ $# -ge 2 ] || usage; prebuilt="$(cd "$2" && pwd)"; shift 2 ;;
    --duration) [ $# -ge 2 ] || usage; number "$1" "$2"; duration="$2"; shift 2 ;;
    --out) [ $# -ge 2 ] || usage; out="$2"; shift 2 ;;
    --project) [ $# -ge 2 ] || usage; project="$2"; shift 2 ;;
    --domain) [ $# -ge 2 ] || usage
      [[ "$2" =~ ^[0-9]+$ ]] && [ "$2" -le 232 ] || { echo "docker-demo: --domain must be 0..232, got '$2'" >&2; exit 2; }
      domain="$2"; shift 2 ;;
    --stop-controller-after) [ $# -ge 2 ] || usage; number "$1" "$2"; stop_after="$2"; shift 2 ;;
    --netem) [ $# -ge 2 ] || usage; netem="$2"; shift 2 ;;
    --tc-netem) [ $# -ge 2 ] || usage; tc_netem="$2"; shift 2 ;;
    --no-monitor) monitor=0; shift ;;
    --build-only) build_only=1; shift ;;
    -h|--help) usage ;;
    *) echo "docker-demo: unknown argument '$1'" >&2; usage ;;
  esac
done
if [ -n "$netem" ] && [ -n "$tc_netem" ]; then echo "docker-demo: --netem and --tc-netem exclude each other" >&2; exit 2; fi

skyarm_apt_install docker.io docker-compose mmdebstrap
skyarm_docker_engine || exit 2
skyarm_docker_base_image || exit 2
skyarm_docker_build_image "$root" "$prebuilt" || { skyarm_docker_log "the image did not build"; exit 1; }
[ "$build_only" = 1 ] && { skyarm_docker_log "image $SKYARM_IMAGE built"; exit 0; }

compose=(docker-compose -f "$root/docker/docker-compose.yml" -p "$project")
[ -n "$tc_netem" ] && compose+=(-f "$root/docker/docker-compose.tc.yml")
# cgroup v1 with realtime group scheduling: the loop's containers need their realtime shares.
[ -e /sys/fs/cgroup/cpu/cpu.rt_runtime_us ] && compose+=(-f "$root/docker/docker-compose.rt.yml")
export SKYARM_NETEM="$netem" SKYARM_TC_NETEM="$tc_netem"
# The plant's first step waits for every reader of the state (observer, both controllers,
# logger, and the monitor) and of the truth (logger, monitor).
export SKYARM_MIN_STATE_READERS=4 SKYARM_MIN_TRUTH_READERS=1
if [ "$monitor" = 1 ]; then
  compose+=(--profile monitor)
  SKYARM_MIN_STATE_READERS=5 SKYARM_MIN_TRUTH_READERS=2
fi
export SKYARM_IMAGE SKYARM_DOMAIN="$domain"
[ -n "$duration" ] && export SKYARM_DURATION="$duration"

# The compose networks have fixed subnets (the discovery peers name fixed addresses): a second
# project up at the same time would share them, and the two systems would talk to each other.
for net in $(docker network ls -q --filter driver=bridge); do
  info="$(docker network inspect -f '{{index .Labels "com.docker.compose.project"}} {{range .IPAM.Config}}{{.Subnet}} {{end}}' "$net")"
  other="${info%% *}"
  if [ -n "$other" ] && [ "$other" != "$project" ] && [[ "$info" == *172.28.[12].0/24* ]]; then
    skyarm_docker_log "the compose project '$other' is up with the same subnets (172.28.1.0/24, 172.28.2.0/24):" \
      "stop it first (docker-compose -p $other down -v)"
    exit 2
  fi
done

cleanup() { "${compose[@]}" down -v --remove-orphans >/dev/null 2>&1 || true; }
trap cleanup EXIT
trap 'exit 130' INT TERM
cleanup
skyarm_docker_log "starting the services (project $project, domain $domain)"
"${compose[@]}" up -d --no-build >&2

# Container ids by compose label: `docker-compose ps` takes seconds to start on a busy host.
container() {
  docker ps -aq --filter "label=com.docker.compose.project=$project" \
    --filter "label=com.docker.compose.service=$1" | head -1
}
plant="$(container plant)"
controller="$(container controller)"
router="$(container router)"
mkdir -p "$out"
# The router refuses at start what it cannot do (a tc netem without sch_netem): stop then.
sleep 2
if [ "$(docker inspect -f '{{.State.Running}}' "$router")" != true ]; then
  skyarm_docker_log "the router exited $(docker inspect -f '{{.State.ExitCode}}' "$router"):"
  docker logs "$router" 2>&1 | tail -5 >&2
  exit 1
fi
# CPU per service while the loop runs: every container's cgroup CPU time (cgroup v1
# cpuacct.usage or v2 cpu.stat usage_usec),
# sampled every second into $out/cpu_samples.txt; the table at the end is each service's CPU
# time from the loop's first command to its last sample, in % of one core.
running() { [ "$(docker inspect -f '{{.State.Running}}' "$1" 2>/dev/null)" = true ]; }
# loop_start: the wall time (s since the epoch) of the plant's first command, from its log line
# "[HH:MM:SS.mmm] [plant] [info] loop closed: ..."; waits for it while the plant runs.
loop_start() {
  local line _
  for _ in $(seq 1 600); do
    # grep reads to the end (no -q): with pipefail, an early exit would fail the pipeline (SIGPIPE)
    line="$(docker logs "$plant" 2>&1 | grep "loop closed: first command" | head -1)" || true
    if [ -n "$line" ]; then
      date -d "$(sed 's/^\[\([0-9:.]*\)\].*/\1/' <<<"$line")" +%s.%N
      return 0
    fi
    running "$plant" || return 1
    sleep 0.5
  done
  return 1
}
sample_cpu() {
  local ids id name
  # One docker call per second for the ids and names (each call costs a few hundred ms), then
  # the cgroup files directly.
  ids="$(docker ps --no-trunc --filter "label=com.docker.compose.project=$project" \
           --format '{{.ID}} {{.Label "com.docker.compose.service"}}')"
  while running "$plant"; do
    while read -r id name; do
      local v1="/sys/fs/cgroup/cpuacct/docker/$id/cpuacct.usage" v2 ns=""
      if [ -r "$v1" ]; then
        ns="$(cat "$v1" 2>/dev/null)"
      else  # cgroup v2: cpu.stat's usage_usec, under either cgroup driver
        for v2 in "/sys/fs/cgroup/system.slice/docker-$id.scope/cpu.stat" "/sys/fs/cgroup/docker/$id/cpu.stat"; do
          [ -r "$v2" ] && { ns="$(awk '/^usage_usec/ {printf "%d", $2 * 1000}' "$v2" 2>/dev/null)"; break; }
        done
      fi
      [ -n "$ns" ] && echo "$(date +%s.%N) $name $ns"
    done <<<"$ids"
    sleep 1
  done > "$out/cpu_samples.txt"
}
skyarm_docker_log "the services are up"
sample_cpu &
sampler=$!
if [ -n "$stop_after" ]; then
  if t0="$(loop_start)"; then
    # From the loop's first command, not from now: starting the containers takes seconds.
    sleep "$(awk -v t0="$t0" -v d="$stop_after" -v now="$(date +%s.%N)" 'BEGIN { w = t0 + d - now; print (w > 0 ? w : 0) }')"
    # `docker stop` of its container, what `docker-compose stop controller` does, with the
    # service's stop_grace_period: on a host whose CPU the loop's SCHED_FIFO threads take,
    # docker-compose itself (python, SCHED_OTHER) needed 15-19 s to get there, the docker CLI
    # 0.1-1.4 s (docker/README.md).
    skyarm_docker_log "stopping the active controller (docker stop -t 5 of its container), $stop_after s after the loop closed"
    docker stop -t 5 "$controller" >/dev/null
    skyarm_docker_log "the controller's container stopped"
  else
    skyarm_docker_log "the loop never closed: the controller is not stopped"
  fi
fi
skyarm_docker_log "waiting for the plant to end its run"
docker wait "$plant" >/dev/null
status=0
services=(plant reference observer controller controller-standby logger)
[ "$monitor" = 1 ] && services+=(monitor)
# The others exit on the plant's SIM_SHUTDOWN: 90 s for all of them together, then they are
# reported and stopped with the project.
deadline=$(( $(date +%s) + 90 ))
for s in "${services[@]}"; do
  id="$(container "$s")"
  [ -n "$id" ] || { skyarm_docker_log "$s: no container"; status=1; continue; }
  left=$(( deadline - $(date +%s) )); [ $left -gt 0 ] || left=1
  timeout "$left" docker wait "$id" >/dev/null || { skyarm_docker_log "$s did not exit within 90 s of the plant"; status=1; continue; }
  code="$(docker inspect -f '{{.State.ExitCode}}' "$id")"
  # The controller stopped on purpose exits as `docker stop` makes it (0 on SIGTERM).
  if [ "$code" != 0 ]; then skyarm_docker_log "$s exited $code"; status=1; fi
done
wait "$sampler" 2>/dev/null || true
"${compose[@]}" logs --no-color > "$out/compose.log" 2>&1 || true
if [ -s "$out/cpu_samples.txt" ] && t0="$(loop_start)"; then
  awk -v start="$t0" '$1 >= start && NF == 3 { if (!($2 in t0)) { t0[$2] = $1; c0[$2] = $3 } t1[$2] = $1; c1[$2] = $3 }
       END { for (s in t0) if (t1[s] > t0[s])
               printf "%-20s %6.1f %% of one core\n", s, 100 * (c1[s] - c0[s]) / 1e9 / (t1[s] - t0[s]) }' \
    "$out/cpu_samples.txt" | sort > "$out/cpu.txt"
  skyarm_docker_log "CPU per service while the loop ran ($out/cpu.txt):"
  cat "$out/cpu.txt" >&2
fi
logger="$(container logger)"
docker cp "$logger:/recordings/." "$out/" || { skyarm_docker_log "could not copy /recordings"; status=1; }
skyarm_docker_log "recordings and the services' logs in $out"
# The verdicts, short: the plant's loop figures, the recorder's losses, the monitor's promise.
plant_line="$(grep -h "plant.*summary: steps" "$out/compose.log" | tail -1)"
for field in "steps [0-9]* (t = [0-9.]* s)" "holding [0-9]* steps, safe [0-9]* steps" \
             "loop latency [^;]*" "owner changes [0-9]*" "timer lateness [^;]*"; do
  echo "[docker] plant: $(grep -o "$field" <<<"$plant_line" | head -1)" >&2
done
grep -h "logger.*summary:" "$out/compose.log" | grep -o "recorded [0-9]* samples on [0-9]* topics, lost [0-9]*" |
  sed 's/^/[docker] logger: /' >&2 || true
grep -h "all promises held" "$out/compose.log" | sed 's/.*\] /[docker] monitor: /' >&2 || true
exit $status
