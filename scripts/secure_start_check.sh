#!/usr/bin/env bash
# How reliably does a secured SkyArm start? N secured launches of the demo, one after the other,
# each counted as started only if it closed the loop.
#
#   scripts/secure_start_check.sh [--runs N] [--seconds S] [--domains FIRST-LAST] [--keystore DIR]
#       [--governance KIND] [--launch FILE] [--startup-timeout S] [--no-security] [--build DIR]
#       [--keep DIR] [--set KEY=VALUE ...]
#
# Each run is `SKYARM_SECURITY=DIR skyarm launch FILE --domain D` (default FILE
# deploy/launch/demo.yaml: logger, monitor, reference, observer, PT-AFTSMC controller and the
# plant, six secured participants started together) with the paper scenario shortened to S
# seconds (default 4; the scenario file is copied with only `duration` changed) and the
# logger's PNG plots off (a copy of deploy/config with `plots: false`). The domain id
# cycles through FIRST..LAST (default 160-169). A run STARTED when no component hit its
# startup timeout, the plant applied commands (its summary line "commands applied N", N > 0)
# and its loop did not diverge (no "DIVERGED" in that line: the loop closed and stayed
# closed). Per run it prints the launch's exit code (a started run can still exit non-zero,
# e.g. a logger that recorded too little: its error lines are shown), the slowest
# component's "startup: all peers present after X s", how many components re-created their
# participant after a stalled secured start ("secured start stalled", --startup-retry),
# commands applied, how many of the plant's states the logger recorded, and (for S >= 10,
# when the monitor judges them) whether both promises held.
#
# Without --keystore a fresh keystore is made in a temporary directory (`skyarm keystore create
# --governance KIND`, default: the keystore's default). --no-security runs the same launches
# unsecured (the comparison). Exit 0 only if every run started and every launch exited 0. --keep DIR keeps every run's
# log and outputs in DIR/run_<i>/. --set passes KEY=VALUE to every `skyarm launch` (e.g.
# profiles=FILE to try other Fast DDS settings).
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${SKYARM_BUILD_DIR:-$root/build}"
runs=20
seconds=4
domains="160-169"
keystore=""
governance=""
launch="$root/deploy/launch/demo.yaml"
startup_timeout=30
secure=1
keep=""
extra_set=()

usage() { awk 'NR > 1 && /^#/ { sub(/^# ?/, ""); print; next } NR > 1 { exit }' "$0"; }
die() { echo "secure_start_check.sh: $*" >&2; exit 2; }
while [ $# -gt 0 ]; do
  case "$1" in
    --runs) runs="${2:-}"; shift 2 ;;
    --seconds) seconds="${2:-}"; shift 2 ;;
    --domains) domains="${2:-}"; shift 2 ;;
    --keystore) keystore="${2:-}"; shift 2 ;;
    --governance) governance="${2:-}"; shift 2 ;;
    --launch) launch="${2:-}"; shift 2 ;;
    --startup-timeout) startup_timeout="${2:-}"; shift 2 ;;
    --no-security) secure=0; shift ;;
    --build) build="${2:-}"; shift 2 ;;
    --keep) keep="${2:-}"; shift 2 ;;
    --set) extra_set+=(--set "${2:-}"); shift 2 ;;
    -h|--help) usage; exit 0 ;;
    *) die "unknown option '$1' (see --help)" ;;
  esac
done
is_uint() { case "$1" in ''|*[!0-9]*) return 1 ;; *) return 0 ;; esac; }
is_uint "$runs" && [ "$runs" -ge 1 ] || die "--runs must be a positive integer, got '$runs'"
is_uint "$seconds" && [ "$seconds" -ge 1 ] || die "--seconds must be a positive integer, got '$seconds'"
is_uint "$startup_timeout" && [ "$startup_timeout" -ge 1 ] || die "--startup-timeout must be a positive integer, got '$startup_timeout'"
first="${domains%-*}"; last="${domains#*-}"
is_uint "$first" && is_uint "$last" && [ "$first" -le "$last" ] && [ "$last" -le 232 ] \
  || die "--domains must be FIRST-LAST with 0 <= FIRST <= LAST <= 232, got '$domains'"
[ -f "$launch" ] || die "--launch '$launch': no such file"
[ -z "$keystore" ] || [ -d "$keystore" ] || die "--keystore '$keystore': not a directory"
[ -z "$keystore" ] || [ -z "$governance" ] || die "--governance applies to the keystore this script makes; not with --keystore"
skyarm="$build/bin/skyarm"
for exe in skyarm plant reference observer controller logger monitor; do
  [ -x "$build/bin/$exe" ] || die "$build/bin/$exe not built (scripts/setup.sh)"
done

work="$(mktemp -d /tmp/skyarm-secure-start-XXXXXX)"
trap 'rm -rf "$work"' EXIT
scenario="$work/scenario.yaml"
sed "s/^duration: .*/duration: $seconds.0/" "$root/deploy/scenarios/paper.yaml" > "$scenario"
grep -q "^duration: $seconds.0" "$scenario" || die "could not set the duration in a copy of deploy/scenarios/paper.yaml"
# The components' configs as shipped, but the logger writes no PNG plots (minutes of
# matplotlib on a loaded machine, and nothing to do with the start).
cp -r "$root/deploy/config" "$work/config"
sed -i 's/^\(  plots:\) true/\1 false/' "$work/config/logger.yaml"
grep -q "^  plots: false" "$work/config/logger.yaml" || die "could not turn the plots off in a copy of deploy/config/logger.yaml"

env_security=()
if [ "$secure" -eq 1 ]; then
  if [ -z "$keystore" ]; then
    keystore="$work/keystore"
    gov_args=()
    [ -z "$governance" ] || gov_args=(--governance "$governance")
    "$skyarm" keystore create "$keystore" "${gov_args[@]}" > "$work/keystore.log" 2>&1 \
      || { cat "$work/keystore.log" >&2; die "skyarm keystore create failed"; }
  fi
  keystore="$(cd "$keystore" && pwd)"
  env_security=(SKYARM_SECURITY="$keystore")
fi

echo "[secure_start] $runs launches of $(basename "$launch"), ${seconds} s each, domains $domains," \
     "$([ "$secure" -eq 1 ] && echo "secured (keystore $keystore)" || echo "UNSECURED"); $(uptime | sed 's/.*load/load/')"
started=0
exited_ok=0
retries_all=0
held=0
judged=0
slowest_all=0
for i in $(seq 1 "$runs"); do
  domain=$((first + (i - 1) % (last - first + 1)))
  out="$work/run_$i"
  mkdir -p "$out"
  t0=$(date +%s.%N)
  set +e
  env "${env_security[@]}" "$skyarm" launch "$launch" -q --domain "$domain" --out "$out" \
    ${extra_set[@]+"${extra_set[@]}"} --set scenario="$scenario" --set config_dir="$work/config" --set startup_timeout="$startup_timeout" > "$out/launch.log" 2>&1
  rc=$?
  set -e
  wall=$(echo "$(date +%s.%N) - $t0" | bc)
  applied=$(grep -h "^\[plant\].*summary:" "$out/launch.log" | sed -n 's/.*commands applied \([0-9]*\).*/\1/p' | tail -1 || true)
  applied="${applied:-0}"
  timeouts=$(grep -c "startup timeout" "$out/launch.log" || true)
  slowest=$(sed -n 's/.*startup: all peers present after \([0-9.]*\) s.*/\1/p' "$out/launch.log" | sort -g | tail -1 || true)
  slowest="${slowest:--}"
  promises=""
  if [ "$seconds" -ge 10 ] && grep -q "all promises held:" "$out/launch.log"; then
    judged=$((judged + 1))
    if grep -q "all promises held: yes" "$out/launch.log"; then promises="promises held"; held=$((held + 1)); else
      promises="promises BROKEN: $(grep -h "promise .*broken" "$out/launch.log" | sed 's/.*\] //' | tr '\n' ' ' || true)"; fi
  fi
  diverged=$(grep -h "^\[plant\].*summary:" "$out/launch.log" | grep -o "DIVERGED at t = [0-9.]* s" || true)
  retries=$(grep -c "secured start stalled" "$out/launch.log" || true)
  steps=$(grep -h "^\[plant\].*summary:" "$out/launch.log" | sed -n 's/.*summary: steps \([0-9]*\).*/\1/p' | tail -1 || true)
  recorded=$(grep -h "^\[logger\].*summary:" "$out/launch.log" | sed -n 's/.*samples: state \([0-9]*\),.*/\1/p' | tail -1 || true)
  recording="logger recorded ${recorded:-?} of ${steps:-?} states"
  retries_all=$((retries_all + retries))
  [ "$rc" -ne 0 ] || exited_ok=$((exited_ok + 1))
  if [ "$timeouts" -eq 0 ] && [ "$applied" -gt 0 ] && [ -z "$diverged" ]; then
    started=$((started + 1)); verdict="started"
  elif [ "$timeouts" -eq 0 ] && [ "$applied" -gt 0 ] && [ -n "$diverged" ]; then
    verdict="FAILED: started, then the loop $diverged (too slow: load?)"
  else
    verdict="FAILED"
  fi
  if [ "$slowest" != "-" ] && [ "$(echo "$slowest > $slowest_all" | bc)" -eq 1 ]; then slowest_all="$slowest"; fi
  printf '[secure_start] run %2d/%d domain %d: %s (exit %d, slowest startup wait %s s, participants re-created %d, commands applied %s, %s, %.1f s wall) %s\n' \
    "$i" "$runs" "$domain" "$verdict" "$rc" "$slowest" "$retries" "$applied" "$recording" "$wall" "$promises"
  if [ "$retries" -gt 0 ]; then
    { grep -h "secured start stalled" "$out/launch.log" || true; } | cut -c1-400 | sed 's/^/    /' || true
  fi
  if [ "$verdict" = FAILED ] || [ "$rc" -ne 0 ]; then
    { grep -h -i "startup timeout\|error\|REJECTED" "$out/launch.log" || true; } | head -5 | sed 's/^/    /' || true
  fi
  if [ -n "$keep" ]; then mkdir -p "$keep"; rm -rf "$keep/run_$i"; cp -r "$out" "$keep/run_$i"; fi
  rm -rf "$out"
done
summary="$started of $runs launches started and closed the loop (slowest startup wait ${slowest_all} s, $retries_all participant(s) re-created after a stalled start); $exited_ok of $runs exited 0"
[ "$judged" -eq 0 ] || summary="$summary; both promises held in $held of $judged judged runs"
echo "[secure_start] $summary; $(uptime | sed 's/.*load/load/')"
[ "$started" -eq "$runs" ] && [ "$exited_ok" -eq "$runs" ]
