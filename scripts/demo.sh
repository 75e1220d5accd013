#!/usr/bin/env bash
# The demo: installs what is missing, builds (Release), then runs the paper's scenario as the
# distributed system (every process on this host, realtime at 1 kHz, Fast DDS on loopback:
# deploy/launch/demo.yaml) with the PT-AFTSMC controller. The logger writes the CSV time
# series, the JSON summary and the plots from what the processes published, to out/demo/
# (override with SKYARM_OUT). For comparison the in-process simulator's result (all three
# laws, no DDS) goes to the sibling folder out/demo-in-process/.
#   SKYARM_DEMO_LAW=ftsmc|aftsmc|pt-aftsmc   controller of the distributed run (default pt-aftsmc)
#   SKYARM_DOMAIN=N                          DDS domain id (default 0)
# Extra arguments go to `skyarm sim` (the in-process run).
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/setup.sh"

skyarm_install_packages
skyarm_build "$SKYARM_BUILD_DIR"
out="${SKYARM_OUT:-$SKYARM_ROOT/out/demo}"
out="${out%/}"
"$SKYARM_BUILD_DIR/bin/skyarm" sim --scenario "$SKYARM_ROOT/deploy/scenarios/paper.yaml" \
  --law all --out "$out-in-process" "$@"
echo "[demo] in-process simulator results in $out-in-process"
"$SKYARM_BUILD_DIR/bin/skyarm" launch "$SKYARM_ROOT/deploy/launch/demo.yaml" \
  --domain "${SKYARM_DOMAIN:-0}" --out "$out" --set law="${SKYARM_DEMO_LAW:-pt-aftsmc}"
echo "[demo] distributed run (realtime, every process over Fast DDS) results in $out"
