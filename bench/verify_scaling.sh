#!/usr/bin/env bash
# skyarm verify scaling (docs/verification.md; results in bench/RESULTS.md):
#   1. throughput: N runs of the 20 s paper scenario with --jobs 1 and --jobs 2 (runs/s, ratio)
#   2. memory: max RSS (GNU time -v) for 10^2 and 10^4 runs of a 0.5 s scenario
#   3. 10^4 runs of the 20 s paper scenario: measured when FULL=1, else estimated from (1)
# Heavy work runs under nice -n ${NICE:-19}; the load average is printed before each step.
# On a machine busy with un-niced work, nice 19 gets no CPU at all (bench/RESULTS.md says when
# NICE=0 was used instead). User CPU seconds are printed too: runs per CPU-second does not
# depend on the load, wall-clock runs/s does.
#   bench/verify_scaling.sh [build dir]       (env: N_THROUGHPUT=40, FULL=0, NICE=19)
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
build="${1:-$root/build}"
skyarm="$build/bin/skyarm"
out="${OUT:-$(mktemp -d /tmp/skyarm-verify-bench.XXXXXX)}"
n="${N_THROUGHPUT:-40}"
[ -x "$skyarm" ] || { echo "no $skyarm (build the skyarm target)" >&2; exit 2; }
echo "# $(date -u '+%F %T UTC'), $(nproc) cores, outputs in $out"

run() {  # label, then skyarm verify arguments
  local label="$1"; shift
  echo "## $label: load $(cut -d' ' -f1-3 /proc/loadavg)"
  nice -n "${NICE:-19}" /usr/bin/time -v "$skyarm" verify "$@" --no-plots 2>"$out/$label.time" | grep -E "runs/s|held" || true
  grep -E "Maximum resident|Elapsed \(wall|User time" "$out/$label.time" | sed 's/^\s*/  /'
  echo "  runs/s (timing.json): $(sed -n 's/.*"runs_per_second": \([0-9.e+-]*\).*/\1/p' "${@: -1}/timing.json")"
}

run paper-jobs1 --config "$root/bench/verify_paper.yaml" --runs "$n" --jobs 1 --out "$out/paper-jobs1"
run paper-jobs2 --config "$root/bench/verify_paper.yaml" --runs "$n" --jobs 2 --out "$out/paper-jobs2"
cmp -s "$out/paper-jobs1/runs.csv" "$out/paper-jobs2/runs.csv" && echo "  runs.csv identical for --jobs 1 and 2"
r1=$(sed -n 's/.*"runs_per_second": \([0-9.e+-]*\).*/\1/p' "$out/paper-jobs1/timing.json")
r2=$(sed -n 's/.*"runs_per_second": \([0-9.e+-]*\).*/\1/p' "$out/paper-jobs2/timing.json")
echo "## speedup jobs 2 / jobs 1: $(awk -v a="$r1" -v b="$r2" 'BEGIN { printf "%.2f", b / a }')"
echo "## 10^4 paper runs at the --jobs 2 rate: $(awk -v b="$r2" 'BEGIN { printf "%.0f s (%.1f min), estimated", 1e4 / b, 1e4 / b / 60 }')"

run short-1e2 --config "$root/bench/verify_short.yaml" --runs 100 --jobs 2 --out "$out/short-1e2"
run short-1e4 --config "$root/bench/verify_short.yaml" --runs 10000 --jobs 2 --out "$out/short-1e4"

if [ "${FULL:-0}" = 1 ]; then
  run paper-1e4 --config "$root/bench/verify_paper.yaml" --runs 10000 --jobs 2 --out "$out/paper-1e4"
fi
echo "## done: load $(cut -d' ' -f1-3 /proc/loadavg)"
