#!/usr/bin/env bash
# Installs the Debian packages SkyArm needs (only the missing ones), configures and builds.
# Safe to re-run. Sourced by scripts/demo.sh and scripts/test.sh; also usable alone:
#   scripts/setup.sh [extra cmake -D options]
# Environment: SKYARM_BUILD_DIR (default build), SKYARM_BUILD_TYPE (default Release).
set -euo pipefail

SKYARM_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
SKYARM_BUILD_DIR="${SKYARM_BUILD_DIR:-$SKYARM_ROOT/build}"
SKYARM_BUILD_TYPE="${SKYARM_BUILD_TYPE:-Release}"

skyarm_packages=(
  cmake ninja-build g++ pkg-config
  libeigen3-dev libyaml-cpp-dev libspdlog-dev libcli11-dev nlohmann-json3-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  libfastrtps-dev libfastcdr-dev fastddsgen openjdk-17-jre-headless  # fastddsgen runs on java
  python3 python3-numpy python3-matplotlib
  libzstd-dev zlib1g-dev libssl-dev iproute2 openssl procps
  libwebsocketpp-dev libasio-dev  # components/bridge: the Foxglove WebSocket server (header-only)
  docker-compose  # tests/integration/docker_config_test.py: `docker-compose config` (no engine needed)
  docker.io mmdebstrap  # the docker e2e test: an engine, and a base image bootstrapped from apt
)

# skyarm_apt_install PKG...: installs those of the packages that are missing.
skyarm_apt_install() {
  local missing=() p
  for p in "$@"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  [ ${#missing[@]} -eq 0 ] && return 0
  local sudo=""
  if [ "$(id -u)" -ne 0 ]; then sudo="sudo"; fi
  echo "[setup] installing: ${missing[*]}"
  $sudo apt-get update -qq
  $sudo env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}"
}

skyarm_install_packages() {
  local extra=()
  # tests/interop/mcap: an independent MCAP reader from the npm registry needs Node.js >= 18;
  # Debian's nodejs (18) and npm unless a node is already on PATH.
  if ! command -v node >/dev/null 2>&1; then extra+=(nodejs npm); fi
  skyarm_apt_install "${skyarm_packages[@]}" "${extra[@]}"
}

skyarm_build() {
  local build_dir="$1"; shift
  local generator=()
  if [ ! -f "$build_dir/CMakeCache.txt" ]; then generator=(-G Ninja); fi
  cmake -S "$SKYARM_ROOT" -B "$build_dir" "${generator[@]}" \
    -DCMAKE_BUILD_TYPE="$SKYARM_BUILD_TYPE" "$@"
  cmake --build "$build_dir" -j"$(nproc)"
}

if [ "${BASH_SOURCE[0]}" = "$0" ]; then
  skyarm_install_packages
  skyarm_build "$SKYARM_BUILD_DIR" "$@"
fi
