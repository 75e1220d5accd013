#!/usr/bin/env bash
# Functions for the container demo (scripts/docker-demo.sh) and its e2e test
# (tests/e2e/docker_demo_test.sh); sourced, not run. Each prints what it does on stderr and
# returns non-zero with a message naming what is missing.
#
#   skyarm_docker_engine       a Docker engine answers `docker info`, or one is started
#   skyarm_docker_base_image   debian:bookworm-slim exists, or it is bootstrapped from apt
#   skyarm_docker_build_image  the SkyArm image: compiled in the image, or from a host build
#
# Environment:
#   SKYARM_DOCKERD_ARGS  flags of a dockerd this script starts. Default: no iptables (works
#                        where netfilter is missing; the compose networks need no NAT), and a
#                        realtime budget of 950 ms per second for the containers to share
#                        where the kernel has cgroup v1 realtime group scheduling
#                        (docker/docker-compose.rt.yml gives it to the loop's services). dockerd
#                        picks its storage driver itself: overlay2, or vfs (much slower to
#                        create containers) where overlayfs does not work.
#   SKYARM_DOCKERD_LOG   its log file (default /var/log/skyarm-dockerd.log)
#   SKYARM_IMAGE         image tag (default skyarm:latest)

SKYARM_IMAGE="${SKYARM_IMAGE:-skyarm:latest}"
# The realtime budget exists only with cgroup v1 realtime group scheduling.
if [ -e /sys/fs/cgroup/cpu/cpu.rt_runtime_us ]; then
  SKYARM_DOCKERD_ARGS="${SKYARM_DOCKERD_ARGS:---iptables=false --ip-masq=false --cpu-rt-runtime=950000}"
else
  SKYARM_DOCKERD_ARGS="${SKYARM_DOCKERD_ARGS:---iptables=false --ip-masq=false}"
fi
SKYARM_DOCKERD_LOG="${SKYARM_DOCKERD_LOG:-/var/log/skyarm-dockerd.log}"
# Set to the pid of the dockerd started here (empty when an engine was already running).
SKYARM_DOCKERD_STARTED_PID=""

skyarm_docker_log() { echo "[docker $(date +%T)] $*" >&2; }

skyarm_docker_engine() {
  if ! command -v docker >/dev/null 2>&1; then
    skyarm_docker_log "no docker client: install Debian's docker.io (apt-get install docker.io)"
    return 2
  fi
  if docker info >/dev/null 2>&1; then return 0; fi
  if ! command -v dockerd >/dev/null 2>&1; then
    skyarm_docker_log "no Docker engine answers and dockerd is not installed: apt-get install docker.io"
    return 2
  fi
  if [ "$(id -u)" -ne 0 ]; then
    skyarm_docker_log "no Docker engine answers; start it (sudo systemctl start docker, or as root:" \
      "dockerd $SKYARM_DOCKERD_ARGS), or add yourself to the group docker"
    return 2
  fi
  if [ -d /run/systemd/system ] && systemctl start docker >/dev/null 2>&1 && docker info >/dev/null 2>&1; then
    skyarm_docker_log "started the engine with systemctl"
    return 0
  fi
  skyarm_docker_log "starting dockerd $SKYARM_DOCKERD_ARGS (log: $SKYARM_DOCKERD_LOG)"
  # shellcheck disable=SC2086 # a list of flags
  nohup dockerd $SKYARM_DOCKERD_ARGS >"$SKYARM_DOCKERD_LOG" 2>&1 &
  SKYARM_DOCKERD_STARTED_PID=$!
  local i
  for i in $(seq 1 60); do
    if docker info >/dev/null 2>&1; then return 0; fi
    if ! kill -0 "$SKYARM_DOCKERD_STARTED_PID" 2>/dev/null; then
      skyarm_docker_log "dockerd exited at start; the end of $SKYARM_DOCKERD_LOG:"
      tail -5 "$SKYARM_DOCKERD_LOG" >&2
      SKYARM_DOCKERD_STARTED_PID=""
      return 2
    fi
    sleep 0.5
  done
  skyarm_docker_log "dockerd did not answer within 30 s (log: $SKYARM_DOCKERD_LOG)"
  return 2
}

# Stops the dockerd skyarm_docker_engine started, if it started one.
skyarm_docker_engine_stop() {
  [ -n "$SKYARM_DOCKERD_STARTED_PID" ] || return 0
  kill "$SKYARM_DOCKERD_STARTED_PID" 2>/dev/null || true
  local i
  for i in $(seq 1 40); do
    kill -0 "$SKYARM_DOCKERD_STARTED_PID" 2>/dev/null || break
    sleep 0.5
  done
  SKYARM_DOCKERD_STARTED_PID=""
}

# No registry is needed: without debian:bookworm-slim, a minimal bookworm is bootstrapped with
# mmdebstrap from the host's apt sources and imported under both tags the Dockerfile may use.
skyarm_docker_base_image() {
  if docker image inspect debian:bookworm-slim >/dev/null 2>&1; then return 0; fi
  if docker pull debian:bookworm-slim >/dev/null 2>&1; then return 0; fi
  if ! command -v mmdebstrap >/dev/null 2>&1; then
    skyarm_docker_log "no image debian:bookworm-slim, no registry, and no mmdebstrap to bootstrap one" \
      "(apt-get install mmdebstrap)"
    return 2
  fi
  local tmp
  tmp="$(mktemp -d)"
  skyarm_docker_log "bootstrapping debian:bookworm-slim with mmdebstrap (no registry reachable)"
  if ! mmdebstrap --quiet --variant=apt bookworm "$tmp/rootfs.tar" >&2; then
    rm -rf "$tmp"
    skyarm_docker_log "mmdebstrap failed"
    return 2
  fi
  docker import "$tmp/rootfs.tar" debian:bookworm >/dev/null &&
    docker tag debian:bookworm debian:bookworm-slim
  local rc=$?
  rm -rf "$tmp"
  return $rc
}

# skyarm_docker_build_image ROOT [BUILD_DIR]: without BUILD_DIR, the image's "runtime" target
# (compiles in the image, several minutes); with it, runtime-base plus BUILD_DIR/bin's
# executables (docker/Dockerfile.prebuilt).
skyarm_docker_build_image() {
  local root="$1" build_dir="${2:-}"
  if [ -z "$build_dir" ]; then
    skyarm_docker_log "building $SKYARM_IMAGE (target runtime: compiles SkyArm in the image)"
    docker build --network host -q -f "$root/docker/Dockerfile" --target runtime -t "$SKYARM_IMAGE" "$root" >&2
    return
  fi
  local t missing=() executables=(plant reference observer controller logger monitor bridge skyarm)
  for t in "${executables[@]}"; do
    [ -x "$build_dir/bin/$t" ] || missing+=("$t")
  done
  if [ ${#missing[@]} -gt 0 ]; then
    skyarm_docker_log "$build_dir/bin lacks ${missing[*]} (build them first: scripts/setup.sh)"
    return 2
  fi
  skyarm_docker_log "building $SKYARM_IMAGE from runtime-base and the executables of $build_dir"
  docker build --network host -q -f "$root/docker/Dockerfile" --target runtime-base \
    -t skyarm-base:latest "$root" >&2 || return
  local ctx
  ctx="$(mktemp -d)"
  mkdir "$ctx/bin"
  for t in "${executables[@]}"; do cp "$build_dir/bin/$t" "$ctx/bin/"; done
  strip "$ctx"/bin/* 2>/dev/null || true
  docker build -q -f "$root/docker/Dockerfile.prebuilt" -t "$SKYARM_IMAGE" "$ctx" >&2
  local rc=$?
  rm -rf "$ctx"
  return $rc
}
