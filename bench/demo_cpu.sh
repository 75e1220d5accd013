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
# WINDOW_S + 5 s. Then, as the same-run baseline, the bare Fast DDS ping-pong of the loop
# (bench/launch/pingpong.yaml: 3 processes, 3 hops at 1 kHz, the same profiles, realtime on as
# in the demo) for WINDOW_S + 5 s, measured over WINDOW_S by bench/proc_cpu.py: this VM's speed
# drifts by a third from hour to hour, the ratio does not. Prints one line per process, the
# loop's four together, the ping-pong and the ratio, and the load average. Results:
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
loop=0
for name in plant reference observer controller monitor logger; do
  t1=$(awk '{print $14 + $15}' "/proc/${PID[$name]}/stat")
  pct=$(echo "scale=1; 100 * ($t1 - ${T0[$name]}) / $HZ / ($W1 - $W0)" | bc)
  printf "%-10s %5s %% of one core\n" "$name" "$pct"
  case $name in plant|reference|observer|controller) loop=$(echo "$loop + $pct" | bc) ;; esac
done
echo "window $(echo "$W1 - $W0" | bc) s; $(uptime | sed 's/.*load/load/')"
wait $LAUNCH || true
# The same-run baseline: the bare ping-pong, after the demo (domain + 1).
python3 "$SRC/bench/proc_cpu.py" --domain $((DOMAIN + 1)) --delay 3 --window "$WINDOW" --out "$OUT/pingpong.json" &
CPU=$!
"$BUILD/bin/skyarm" launch "$SRC/bench/launch/pingpong.yaml" -q --domain $((DOMAIN + 1)) --out "$OUT/pingpong" \
  --set seconds=$((WINDOW + 5)) --set sched_policy=fifo --set lock_memory=true > "$OUT/pingpong.log" 2>&1 \
  || { echo "demo_cpu.sh: the ping-pong failed" >&2; tail -20 "$OUT/pingpong.log" >&2; exit 1; }
wait $CPU || { echo "demo_cpu.sh: CPU sampling of the ping-pong failed" >&2; exit 1; }
pingpong=$(python3 -c 'import json,sys; print(round(sum(json.load(open(sys.argv[1]))["cpu_percent_of_one_core"].values()), 1))' "$OUT/pingpong.json")
printf "%-10s %5s %% of one core (plant + reference + observer + controller)\n" "loop" "$loop"
printf "%-10s %5s %% of one core (bare ping-pong, 3 processes, same run); loop / ping-pong %s\n" "ping-pong" \
  "$pingpong" "$(echo "scale=2; $loop / $pingpong" | bc)"
