#!/usr/bin/env bash
# The test command: installs what is missing, builds (Release), runs every test.
#   scripts/test.sh                 all tests (unit, integration, e2e)
#   scripts/test.sh -L unit         a slice, by CTest label (any ctest arguments pass through)
# It also builds the math core and the simulator with SKYARM_WITH_DDS=OFF and runs their unit
# tests there, so the layering stays honest.
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/setup.sh"

skyarm_install_packages
skyarm_build "$SKYARM_BUILD_DIR"
echo "[test] math core without Fast DDS"
skyarm_build "${SKYARM_BUILD_DIR}-nodds" -DSKYARM_WITH_DDS=OFF -DSKYARM_BUILD_BENCH=OFF
ctest --test-dir "${SKYARM_BUILD_DIR}-nodds" --output-on-failure -j"$(nproc)" -L unit
echo "[test] full suite"
ctest --test-dir "$SKYARM_BUILD_DIR" --output-on-failure -j"$(nproc)" "$@"
