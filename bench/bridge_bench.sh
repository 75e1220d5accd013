#!/usr/bin/env bash
# What the Foxglove bridge costs the 1 kHz loop, one command:
#
#   bench/bridge_bench.sh [--seconds S] [--rounds N] [--build DIR] [--domain D] [--rt]
#                         [--conditions "none idle client [client-all] [client-shm]"]
#
# Runs the realtime loop of bench/launch/loop.yaml (plant, reference, observer, PT-AFTSMC
# controller, default transports) for S simulated seconds (default 20), N rounds (default 2)
# of the conditions interleaved, so that drift of a shared machine's load hits all of them:
#   none        no bridge
#   idle        the bridge running, no client (it reads DDS on demand: no reader then), on
#               the UDPv4-only participant like the launch files
#   client      the same bridge with a client subscribed to every channel (the per-step topics
#               at the default relay_rate, 100 Hz, every tenth sample filtered out by the
#               writers; the others at their rate; the 3D at 50 Hz, the tracking series at
#               100 Hz, so a reader of every topic): tests/interop/bridge's `client.mjs sink`
#               over the real @foxglove/ws-protocol client; the loop starts once the client is
#               subscribed
#   client-all  as client, every sample relayed (--relay-rate 0); not in the default list
#   client-shm  as client, the bridge on the default participant (shared memory + UDPv4);
#               not in the default list
# and reports, per condition, the plant's own loop latency (its end-of-run summary: state k
# published -> command from state k received, monotonic clock) p50 and p99, and for the
# bridge its CPU over the run (utime + stime from /proc/PID/stat, in % of one core) and the
# messages it sent and dropped. Writes bench/results/bridge_bench.md (with --rt:
# bridge_bench_rt.md) with the load average before and after. With --rt the loop runs in
# realtime execution (docs/realtime.md: SCHED_FIFO, locked memory; needs root), the bridge and
# the client at normal priority, as the demo runs them. Needs the build's plant, observer, controller, reference, bridge, skyarm
# and bench_loop_pingpong, and node/npm (the client's packages are installed into
# DIR/interop/bridge with npm ci if missing).
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${SKYARM_BUILD_DIR:-$root/build}"
seconds=20
rounds=2
domain=195
conditions="none idle client"
rt=()

usage() { sed -n '2,30p' "$0" | sed 's/^# \{0,1\}//'; }
while [ $# -gt 0 ]; do
  case "$1" in
    --seconds) seconds="$2"; shift 2 ;;
    --rounds) rounds="$2"; shift 2 ;;
    --build) build="$2"; shift 2 ;;
    --domain) domain="$2"; shift 2 ;;
    --conditions) conditions="$2"; shift 2 ;;
    --rt) rt=(--set sched_policy=fifo --set lock_memory=true); shift ;;
    -h|--help) usage; exit 0 ;;
    *) echo "bridge_bench.sh: unknown option '$1' (see --help)" >&2; exit 2 ;;
  esac
done
for v in "$seconds" "$rounds" "$domain"; do
  case "$v" in ''|*[!0-9]*) echo "bridge_bench.sh: --seconds, --rounds and --domain take positive integers, got '$v'" >&2; exit 2 ;; esac
done
for c in $conditions; do
  case "$c" in none|idle|client|client-all|client-shm) ;; *) echo "bridge_bench.sh: unknown condition '$c' (none, idle, client, client-all, client-shm)" >&2; exit 2 ;; esac
done
case " $conditions " in *" none "*) ;; *) echo "bridge_bench.sh: --conditions must include none (the ratios' baseline)" >&2; exit 2 ;; esac
[ "$seconds" -ge 2 ] && [ "$rounds" -ge 1 ] || { echo "bridge_bench.sh: --seconds >= 2 and --rounds >= 1" >&2; exit 2; }
for exe in skyarm bridge plant observer controller reference bench_loop_pingpong; do
  [ -x "$build/bin/$exe" ] || { echo "bridge_bench.sh: $build/bin/$exe not built" >&2; exit 2; }
done
command -v node >/dev/null || { echo "bridge_bench.sh: node (Node.js >= 18) is needed for the client" >&2; exit 2; }
node_dir="$build/interop/bridge"
if [ ! -f "$node_dir/node_modules/@foxglove/ws-protocol/package.json" ]; then
  bash "$root/tests/interop/bridge/run_bridge.sh" npm-ci "$node_dir" "$root/tests/interop/bridge"
fi
cp "$root/tests/interop/bridge/client.mjs" "$node_dir/client.mjs"

work="$(mktemp -d /tmp/skyarm-bridge-bench-XXXXXX)"
bridge_pid=""; client_pid=""
cleanup() {
  for p in $client_pid $bridge_pid; do kill -TERM "$p" 2>/dev/null || true; done
  rm -rf "$work"
}
trap cleanup EXIT
hz="$(getconf CLK_TCK)"
cpu_ticks() { awk '{print $14 + $15}' "/proc/$1/stat"; }
load_before="$(uptime)"
results="$work/results.tsv"
: > "$results"

run_one() {  # condition round
  local cond="$1" r="$2" dir="$work/$1-$2" t0 t1 c0 c1
  mkdir -p "$dir"
  bridge_pid=""; client_pid=""
  if [ "$cond" != none ]; then
    local profile=skyarm_participant_udp
    [ "$cond" = client-shm ] && profile=skyarm_participant
    local relay=()
    [ "$cond" = client-all ] && relay=(--relay-rate 0)
    "$build/bin/bridge" --domain "$domain" --port 0 --participant-profile "$profile" "${relay[@]}" \
      --log-level info > "$dir/bridge.log" 2>&1 &
    bridge_pid=$!
    local port=""
    for _ in $(seq 1 100); do
      port="$(sed -n 's/.*serving foxglove.websocket.v1 on ws:\/\/127.0.0.1:\([0-9]*\).*/\1/p' "$dir/bridge.log" | head -1)"
      [ -n "$port" ] && break
      sleep 0.1
    done
    [ -n "$port" ] || { echo "bridge_bench.sh: the bridge did not start" >&2; cat "$dir/bridge.log" >&2; exit 1; }
    if [ "$cond" != idle ]; then
      node "$node_dir/client.mjs" sink --url "ws://127.0.0.1:$port" --stop "$dir/stop" --mcap none \
        > "$dir/client.log" 2>&1 &
      client_pid=$!
      # The loop starts once the client holds its subscriptions (the bridge reads on demand).
      for _ in $(seq 1 300); do
        grep -q "client: ready" "$dir/client.log" && break
        kill -0 "$client_pid" 2>/dev/null || break
        sleep 0.1
      done
      grep -q "client: ready" "$dir/client.log" || {
        echo "bridge_bench.sh: the client did not get ready" >&2; cat "$dir/client.log" >&2; exit 1; }
    fi
    c0="$(cpu_ticks "$bridge_pid")"
  fi
  t0="$(date +%s.%N)"
  "$build/bin/skyarm" launch "$root/bench/launch/loop.yaml" -q --domain "$domain" --out "$dir" \
    --set seconds="$seconds" "${rt[@]}" > "$dir/loop.log" 2>&1 || {
      echo "bridge_bench.sh: $cond round $r: the loop failed" >&2; tail -20 "$dir/loop.log" >&2; exit 1; }
  t1="$(date +%s.%N)"
  local line p50 p99 cpu="-" sent="-" dropped="-" received="-"
  line="$(grep -h "summary:" "$dir/loop.log" | grep "^\[plant\]" | tail -1)"
  p50="$(sed -n 's/.*loop latency n=[0-9]* p50=\([0-9.]*\) ms.*/\1/p' <<< "$line")"
  p99="$(sed -n 's/.*loop latency n=[0-9]* p50=[0-9.]* ms p99=\([0-9.]*\) ms.*/\1/p' <<< "$line")"
  [ -n "$p50" ] || { echo "bridge_bench.sh: no loop latency in the plant's summary: $line" >&2; exit 1; }
  if [ -n "$bridge_pid" ]; then
    c1="$(cpu_ticks "$bridge_pid")"
    cpu="$(awk -v a="$c0" -v b="$c1" -v hz="$hz" -v t0="$t0" -v t1="$t1" 'BEGIN {printf "%.1f", 100 * (b - a) / hz / (t1 - t0)}')"
    if [ -n "$client_pid" ]; then
      touch "$dir/stop"
      wait "$client_pid" || { echo "bridge_bench.sh: the client failed" >&2; cat "$dir/client.log" >&2; exit 1; }
      received="$(sed -n 's/.*sink: \([0-9]*\) messages.*/\1/p' "$dir/client.log")"
      client_pid=""
    fi
    kill -TERM "$bridge_pid"; wait "$bridge_pid" || true
    sent="$(grep -o "messages sent [0-9]*" "$dir/bridge.log" | tail -1 | awk '{print $3}')"
    dropped="$(grep -o "dropped for slow clients [0-9]*" "$dir/bridge.log" | tail -1 | awk '{print $5}')"
    bridge_pid=""
  fi
  printf '%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\n' "$cond" "$r" "$p50" "$p99" "$cpu" "$sent" "$dropped" "$received" >> "$results"
  echo "[bridge_bench] round $r $cond: loop latency p50 $p50 ms, p99 $p99 ms; bridge CPU $cpu %; sent $sent, dropped $dropped, client received $received"
}

for r in $(seq 1 "$rounds"); do
  for cond in $conditions; do run_one "$cond" "$r"; done
done
load_after="$(uptime)"

out="$root/bench/results/bridge_bench${rt:+_rt}.md"
mkdir -p "$(dirname "$out")"
{
  echo "# Bridge cost (bench/bridge_bench.sh --seconds $seconds --rounds $rounds --conditions \"$conditions\"${rt:+ --rt})"
  echo
  echo "$(date -u '+%Y-%m-%d %H:%M UTC'), $(nproc) cores. Load before: ${load_before#*load average: }; after: ${load_after#*load average: }."
  echo
  echo "| condition | round | loop latency p50 (ms) | p99 (ms) | bridge CPU (% of one core) | sent | dropped | client received |"
  echo "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |"
  while IFS=$'\t' read -r c r a b cpu s d rc; do echo "| $c | $r | $a | $b | $cpu | $s | $d | $rc |"; done < "$results"
  echo
  echo "Per condition, mean over the rounds, and the ratio to \`none\`:"
  echo
  awk -F'\t' -v conds="$conditions" '{n[$1]++; p50[$1]+=$3; p99[$1]+=$4; if ($5 != "-") cpu[$1]+=$5}
    END {
      printf "| condition | p50 (ms) | p50 / none | p99 (ms) | p99 / none | bridge CPU (%%) |\n| --- | ---: | ---: | ---: | ---: | ---: |\n";
      k = split(conds, order, " ");
      for (i = 1; i <= k; i++) { c = order[i]; if (!n[c]) continue;
        a = p50[c] / n[c]; b = p99[c] / n[c]; a0 = p50["none"] / n["none"]; b0 = p99["none"] / n["none"];
        printf "| %s | %.3f | %.2f | %.3f | %.2f | %s |\n", c, a, a / a0, b, b / b0, (c == "none" ? "-" : sprintf("%.1f", cpu[c] / n[c])) } }' "$results"
} > "$out"
cat "$out"
