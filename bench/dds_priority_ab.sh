#!/bin/bash
# What scheduling.dds_priority buys (docs/realtime.md, "Fast DDS's own threads"), measured in
# one demo run so that the VM's drift from hour to hour cancels: the demo launch
# (deploy/launch/demo.yaml with --set dds_priority=40: Fast DDS's threads of plant, reference,
# observer and controller at 40) runs ROUNDS x 2 windows; before each window the script puts those threads at their
# process's priority (mode "same", as with --set dds_priority=0) or back at 40 (mode "below"),
# waits 1 s, and measures the CPU of each process over WINDOW_S from /proc/PID/stat. Prints
# one line per window and the mean per mode. Needs root (chrt). Results: bench/RESULTS.md,
# "Demo CPU".
#
#   bench/dds_priority_ab.sh [BUILD_DIR] [ROUNDS] [WINDOW_S] [DOMAIN]
set -euo pipefail
BUILD=${1:-$(dirname "$0")/../build}
ROUNDS=${2:-8}
WINDOW=${3:-4}
DOMAIN=${4:-185}
SRC=$(cd "$(dirname "$0")/.." && pwd)
OUT=$(mktemp -d /tmp/skyarm_dds_ab.XXXXXX)
trap 'kill $LAUNCH 2>/dev/null || true; wait 2>/dev/null || true; rm -rf "$OUT"' EXIT
sed -E "s/^duration:.*/duration: $((ROUNDS * 2 * (WINDOW + 2) + 40))/" "$SRC/deploy/scenarios/paper.yaml" > "$OUT/scenario.yaml"
"$BUILD/bin/skyarm" launch "$SRC/deploy/launch/demo.yaml" --out "$OUT/out" --domain "$DOMAIN" \
  --set "scenario=$OUT/scenario.yaml" --set dds_priority=40 > "$OUT/launch.log" 2>&1 &
LAUNCH=$!
for _ in $(seq 600); do grep -q "loop closed" "$OUT/launch.log" && break; sleep 0.1; done
grep -q "loop closed" "$OUT/launch.log" || { echo "dds_priority_ab.sh: the loop did not close" >&2; cat "$OUT/launch.log" >&2; exit 1; }
sleep 2
declare -A PID PRIO TIDS
PRIO[plant]=50; PRIO[observer]=48; PRIO[controller]=48; PRIO[reference]=46  # deploy/launch/demo.yaml
LOW=40
for name in plant reference observer controller; do
  PID[$name]=$(pgrep -P "$LAUNCH" -x "$name" | head -1)
  TIDS[$name]=""
  for t in /proc/${PID[$name]}/task/*; do
    [ "$(awk '{print -$18 - 1}' "$t/stat")" = "$LOW" ] && TIDS[$name]="${TIDS[$name]} ${t##*/}"
  done
  [ -n "${TIDS[$name]}" ] || { echo "dds_priority_ab.sh: no thread of $name at priority $LOW" >&2; exit 1; }
done
set_mode() {
  for name in plant reference observer controller; do
    local p=$LOW
    [ "$1" = same ] && p=${PRIO[$name]}
    for t in ${TIDS[$name]}; do chrt -f -p "$p" "$t"; done
  done
}
HZ=$(getconf CLK_TCK)
declare -A SUM
for _ in $(seq "$ROUNDS"); do
  for mode in same below; do
    set_mode $mode
    sleep 1
    declare -A T0
    for name in plant observer controller; do T0[$name]=$(awk '{print $14 + $15}' "/proc/${PID[$name]}/stat"); done
    W0=$(date +%s.%N); sleep "$WINDOW"; W1=$(date +%s.%N)
    loop=0; line=""
    for name in plant observer controller; do
      t1=$(awk '{print $14 + $15}' "/proc/${PID[$name]}/stat")
      pct=$(echo "scale=1; 100 * ($t1 - ${T0[$name]}) / $HZ / ($W1 - $W0)" | bc)
      line="$line $name $pct"; loop=$(echo "$loop + $pct" | bc)
      SUM[$mode.$name]=$(echo "${SUM[$mode.$name]:-0} + $pct" | bc)
    done
    SUM[$mode.loop]=$(echo "${SUM[$mode.loop]:-0} + $loop" | bc)
    printf "%-5s loop %5s %%:%s\n" "$mode" "$loop" "$line"
  done
done
for mode in same below; do
  printf "mean %-5s loop %5s %%: plant %s observer %s controller %s (the reference: ~0)\n" "$mode" \
    "$(echo "scale=1; ${SUM[$mode.loop]} / $ROUNDS" | bc)" "$(echo "scale=1; ${SUM[$mode.plant]} / $ROUNDS" | bc)" \
    "$(echo "scale=1; ${SUM[$mode.observer]} / $ROUNDS" | bc)" "$(echo "scale=1; ${SUM[$mode.controller]} / $ROUNDS" | bc)"
done
echo "$(uptime | sed 's/.*load/load/')"
