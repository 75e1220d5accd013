#!/usr/bin/env bash
# The compose demo against the native demo, in one run (docker/README.md, "Measured"):
#
#   bench/docker_vs_native.sh [--build DIR] [--rounds N] [--variants "native docker ..."] [--out DIR]
#
# Each round runs, one after the other, the paper scenario (20 s) as:
#   native        deploy/launch/demo.yaml, every process on this host (the README's demo)
#   docker        scripts/docker-demo.sh --prebuilt DIR: the compose demo as shipped
#   docker-nort   the same with realtime execution off (SKYARM_SCHED_POLICY=other)
# and prints, per run, the plant's loop latency p50/p99/max, its timer lateness p99, owner
# changes, HOLDING steps, the logger's lost samples and the monitor's verdict, with the p50 and
# p99 ratios against the native run of the same round. Results: OUT/docker_vs_native.md
# (default bench/results). Needs root and a Docker engine (scripts/docker-lib.sh starts one).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="$root/build" rounds=1 variants="native docker docker-nort" out="$root/bench/results"
while [ $# -gt 0 ]; do
  case "$1" in
    --build) build="$(cd "$2" && pwd)"; shift 2 ;;
    --rounds) [[ "$2" =~ ^[1-9][0-9]*$ ]] || { echo "--rounds needs a positive integer" >&2; exit 2; }; rounds="$2"; shift 2 ;;
    --variants) variants="$2"; shift 2 ;;
    --out) out="$2"; shift 2 ;;
    *) echo "docker_vs_native: unknown argument '$1'" >&2; exit 2 ;;
  esac
done
for v in $variants; do
  case "$v" in native|docker|docker-nort) ;; *) echo "unknown variant '$v'" >&2; exit 2 ;; esac
done
load_before="$(cut -d' ' -f1-3 /proc/loadavg)"
work="$(mktemp -d /tmp/skyarm-docker-bench.XXXXXX)"
trap 'rm -rf "$work"' EXIT
mkdir -p "$out"

# figures LOG: one table row's cells from a run's logs (plant summary, logger, monitor).
figures() {
  /usr/bin/python3 - "$1" <<'PY'
import re, sys
text = open(sys.argv[1], errors="replace").read()
plant = [l for l in text.splitlines() if "summary: steps" in l]
p = plant[-1] if plant else ""
def g(pat, s=p, d="?"):
    m = re.search(pat, s)
    return m.group(1) if m else d
lat = re.search(r"loop latency n=\d+ p50=([0-9.]+) ms p99=([0-9.]+) ms max=([0-9.]+) ms", p)
logger = [l for l in text.splitlines() if "summary: samples" in l and "recorded" in l]
lost = g(r"lost (\d+)", logger[-1]) if logger else "?"
held = g(r"all promises held \(paper band\): (\w+)", text)
print("\t".join([lat.group(1) if lat else "?", lat.group(2) if lat else "?", lat.group(3) if lat else "?",
                 g(r"timer lateness n=\d+ p50=[0-9.]+ ms p99=([0-9.]+) ms"), g(r"owner changes (\d+)"),
                 g(r"holding (\d+) steps"), lost, held]))
PY
}

rows=()
for r in $(seq 1 "$rounds"); do
  native_p50="" native_p99=""
  for v in $variants; do
    log="$work/$v-$r.log"
    echo "[bench] round $r: $v" >&2
    case "$v" in
      native)
        "$build/bin/skyarm" launch "$root/deploy/launch/demo.yaml" --out "$work/native-$r" \
          > "$log" 2>&1 || echo "[bench] native run exited $?" >&2 ;;
      docker|docker-nort)
        policy=fifo lock=true
        [ "$v" = docker-nort ] && policy=other lock=false
        SKYARM_SCHED_POLICY=$policy SKYARM_LOCK_MEMORY=$lock SKYARM_IMAGE=skyarm-bench:latest \
          "$root/scripts/docker-demo.sh" --prebuilt "$build" --project skyarm-bench --out "$work/$v-$r" \
          > "$log" 2>&1 || echo "[bench] $v run exited $?" >&2
        cat "$work/$v-$r/compose.log" >> "$log" 2>/dev/null || true
        cpu="$(tr '\n' ';' < "$work/$v-$r/cpu.txt" 2>/dev/null | tr -s ' ')" ;;
    esac
    IFS=$'\t' read -r p50 p99 max lat owners holding lost held <<<"$(figures "$log")"
    if [ "$v" = native ]; then native_p50=$p50 native_p99=$p99; cpu="-"; fi
    ratio() { [ -n "$2" ] && [ "$2" != "?" ] && [ "$1" != "?" ] && awk -v a="$1" -v b="$2" 'BEGIN { printf "%.2f", a / b }' || echo "-"; }
    rows+=("| $r | $v | $p50 | $p99 | $max | $(ratio "$p50" "$native_p50") | $(ratio "$p99" "$native_p99") | $lat | $owners | $holding | $lost | $held | ${cpu:--} |")
  done
done

{
  echo "# Compose demo against the native demo"
  echo
  echo "\`bench/docker_vs_native.sh --rounds $rounds --variants \"$variants\"\`, $(date -u '+%Y-%m-%d %H:%M UTC'),"
  echo "$(nproc) cores, load average before: $load_before, after: $(cut -d' ' -f1-3 /proc/loadavg). Paper scenario, 20 s."
  echo "Ratios: p50 and p99 against the native run of the same round."
  echo
  echo "| round | run | loop p50 ms | loop p99 ms | loop max ms | p50 / native | p99 / native | timer lateness p99 ms | owner changes | HOLDING steps | logger lost | promises held | CPU per service (% of one core) |"
  echo "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"
  printf '%s\n' "${rows[@]}"
} | tee "$out/docker_vs_native.md"
