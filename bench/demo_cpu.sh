#!/bin/bash
# CPU per process of the realtime demo (deploy/launch/demo.yaml: plant, reference, observer,
# PT-AFTSMC controller, monitor, logger), as a share of one core: utime + stime from
# /proc/PID/stat over a window of the closed loop (from the plant's first command, for
# WINDOW_S seconds of wall time), divided by the window.
#
#   bench/demo_cpu.sh [BUILD_DIR] [WINDOW_S] [DOMAIN] [--set KEY=VALUE ...]
#
# The extra arguments go to `skyarm launch` (e.g. --set monitor_participant_profile=
# skyarm_participant to measure the monitor on shared memory + UDPv4). The scenario runs
# WINDOW_S + 5 s. Prints one line per process and the load average. Results:
# bench/RESULTS.md, section "Demo CPU".
set -euo pipefail
BUILD=${1:-$(dirname "$0")/../build}
WINDOW=${2:-20}
DOMAIN=${3:-181}
shift $(( $# < 3 ? $# : 3 ))
SRC=$(cd "$(dirname "$0")/.." && pwd)
OUT=$(mktemp -d /tmp/skyarm_demo_cpu.XXXXXX)
trap 'kill $LAUNCH 2>/dev/null || true; wait 2>/dev/null || true; rm -rf "$OUT"' EXIT
sed -E "s/^duration:.*/duration: $((WINDOW + 5))/" "$SRC/deploy/scenarios/paper.yaml" > "$OUT/scenario.yaml"
"$BUILD/bin/skyarm" launch "$SRC/deploy/launch/demo.yaml" --out "$OUT/out" --domain "$DOMAIN" \
  --set "scenario=$OUT/scenario.yaml" "$@" > "$OUT/launch.log" 2>&1 &
LAUNCH=$!
for _ in $(seq 600); do grep -q "loop closed" "$OUT/launch.log" && break; sleep 0.1; done
grep -q "loop closed" "$OUT/launch.log" || { echo "demo_cpu.sh: the loop did not close" >&2; cat "$OUT/launch.log" >&2; exit 1; }
HZ=$(getconf CLK_TCK)
declare -A PID T0
for name in plant reference observer controller monitor logger; do
  PID[$name]=$(pgrep -P "$LAUNCH" -x "$name" | head -1)
  T0[$name]=$(awk '{print $14 + $15}' "/proc/${PID[$name]}/stat")
done
W0=$(date +%s.%N)
sleep "$WINDOW"
W1=$(date +%s.%N)
total=0
for name in plant reference observer controller monitor logger; do
  t1=$(awk '{print $14 + $15}' "/proc/${PID[$name]}/stat")
  pct=$(echo "scale=1; 100 * ($t1 - ${T0[$name]}) / $HZ / ($W1 - $W0)" | bc)
  printf "%-10s %5s %% of one core\n" "$name" "$pct"
done
echo "window $(echo "$W1 - $W0" | bc) s; $(uptime | sed 's/.*load/load/')"
wait $LAUNCH || true
