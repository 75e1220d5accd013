#!/bin/bash
# Recorder CPU benchmark: the logger recording EVERY topic of the realtime 1 kHz loop
# to MCAP, against a bare subscriber of the same topics (bench_recorder_baseline: the same raw
# readers and profiles, samples taken and dropped) running in the SAME run. For each, CPU time
# (utime + stime from /proc/PID/stat) over the plant's run, as a share of one core
# (CPU s / wall s), plus the logger's losses per topic (summary.json distributed.recording).
# The logger and the baseline run on the UDPv4-only participant, as the realtime launch files
# run the recorder; a second bare subscriber runs on the default shared-memory + UDPv4
# participant: it shows why (its non-data-sharing readers get every sample twice).
#
#   bench/recorder_bench.sh [BUILD_DIR] [DURATION_S] [DOMAIN] [datasharing]
#
# datasharing: the experiment of giving the recorder data-sharing instead (bench/qos_variant.py
# recorder_datasharing; the logger on the default participant). The second bare subscriber
# then reads with data-sharing too.
#
# Results: bench/RESULTS.md, section "Recorder".
set -euo pipefail
BUILD=${1:-$(dirname "$0")/../build}
DUR=${2:-20}
DOMAIN=${3:-97}
VARIANT=${4:-}
SRC=$(cd "$(dirname "$0")/.." && pwd)
B=$BUILD/bin
OUT=$(mktemp -d /tmp/skyarm_recorder_bench.XXXXXX)
trap 'kill $(jobs -p) 2>/dev/null || true; rm -rf "$OUT"' EXIT
PROFILES=$SRC/deploy/qos/skyarm_profiles.xml
LOGGER_PARTICIPANT=skyarm_participant_udp
case "$VARIANT" in
  "") ;;
  datasharing)
    /usr/bin/python3 "$SRC/bench/qos_variant.py" "$PROFILES" "$OUT/profiles.xml" recorder_datasharing
    PROFILES=$OUT/profiles.xml
    LOGGER_PARTICIPANT=skyarm_participant ;;
  *) echo "recorder_bench.sh: unknown variant '$VARIANT' (datasharing)" >&2; exit 2 ;;
esac
C=(--mode realtime --domain "$DOMAIN" --profiles "$PROFILES"
   --scenario "$SRC/deploy/scenarios/paper.yaml" --startup-timeout 60)
ticks() { awk '{print $14 + $15}' "/proc/$1/stat"; }   # utime + stime, clock ticks
HZ=$(getconf CLK_TCK)

"$B/logger" "${C[@]}" --participant-profile "$LOGGER_PARTICIPANT" --out "$OUT/out" --no-plots --mcap "$OUT/run.mcap" > "$OUT/logger.log" 2>&1 &
LOGGER=$!
"$B/bench_recorder_baseline" --mode realtime --domain "$DOMAIN" --profiles "$PROFILES" \
  > "$OUT/baseline.log" 2>&1 &
BASE=$!
"$B/bench_recorder_baseline" --mode realtime --domain "$DOMAIN" --profiles "$PROFILES" \
  --participant-profile skyarm_participant > "$OUT/baseline_shm.log" 2>&1 &
SHM=$!
"$B/observer" "${C[@]}" > "$OUT/observer.log" 2>&1 &
"$B/reference" "${C[@]}" > "$OUT/reference.log" 2>&1 &
"$B/controller" "${C[@]}" --law pt-aftsmc > "$OUT/controller.log" 2>&1 &
sleep 1
"$B/plant" "${C[@]}" --duration "$DUR" > "$OUT/plant.log" 2>&1 &
PLANT=$!
# Measure from the plant's first step to its SIM_SHUTDOWN.
until grep -q "startup: all peers present" "$OUT/plant.log" 2>/dev/null; do sleep 0.05; done
L0=$(ticks $LOGGER); B0=$(ticks $BASE); S0=$(ticks $SHM); T0=$(date +%s.%N)
LAST_L=$L0; LAST_B=$B0; LAST_S=$S0
while kill -0 $PLANT 2>/dev/null; do
  LAST_L=$(ticks $LOGGER 2>/dev/null || echo $LAST_L); LAST_B=$(ticks $BASE 2>/dev/null || echo $LAST_B)
  LAST_S=$(ticks $SHM 2>/dev/null || echo $LAST_S)
  T1=$(date +%s.%N)
  sleep 0.1
done
wait $LOGGER || echo "logger exited $?"
wait $BASE || true
wait $SHM || true
python3 - "$L0" "$LAST_L" "$B0" "$LAST_B" "$T0" "$T1" "$HZ" "$OUT/out/summary.json" "$(nproc)" "$(cut -d' ' -f1-3 /proc/loadavg)" "$S0" "$LAST_S" "$VARIANT" <<'PY'
import json, sys
l0, l1, b0, b1 = map(float, sys.argv[1:5]); t0, t1 = float(sys.argv[5]), float(sys.argv[6]); hz = float(sys.argv[7])
s0, s1 = float(sys.argv[11]), float(sys.argv[12])
wall = t1 - t0
lg = (l1 - l0) / hz / wall; bs = (b1 - b0) / hz / wall; sh = (s1 - s0) / hz / wall
rec = json.load(open(sys.argv[8]))["distributed"]["recording"]
print(f"wall {wall:.2f} s, {sys.argv[9]} cores, load {sys.argv[10]}")
ds = sys.argv[13] == "datasharing"
print(f"logger (MCAP of every topic + CSV rebuild): {100*lg:.1f} % of one core"
      + (" (data-sharing readers, default participant)" if ds else " (UDPv4 participant)"))
print(f"bare subscriber of the same topics:          {100*bs:.1f} % of one core (UDPv4 participant)")
print(f"the same on shared memory + UDPv4:            {100*sh:.1f} % of one core (ratio to UDPv4 {sh/bs:.2f})"
      + (" with data-sharing readers" if ds else ""))
base = sh if ds else bs
print(f"ratio logger / baseline on its participant: {lg/base:.2f}; recording cost over receiving: "
      f"{100*(lg-base):.1f} % of one core")
print(f"messages recorded {rec['messages_written']}, lost {rec['lost']}")
for t, v in rec["topics"].items():
    print(f"  {t:30s} received {v['received']:6d}  lost {v['lost']:3d}  dds_lost {v['dds_lost']:3d}  writers {v['writers']}")
PY
tail -1 "$OUT/logger.log"
ls -la "$OUT/run.mcap"
