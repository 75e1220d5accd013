#!/usr/bin/env bash
# SkyArm on several "hosts" on one machine: Linux network namespaces joined by a veth link.
#
#   host "flight" (10.201.0.1/24): plant, reference, observer, logger (the recorder) [+ monitor]
#   host "ground" (10.201.0.2/24): controller (PT-AFTSMC by default)
#
#   flight:to-ground <==== veth ====> ground:to-flight
#
# The state, reference and estimate (flight -> ground) and the command and controller status
# (ground -> flight) therefore cross one real kernel network link, whose interface counters
# (/sys/class/net/<veth>/statistics) the script reports. Each namespace has its loopback up and
# a multicast route (224.0.0.0/4 via the veth), so Fast DDS's SPDP multicast discovery crosses
# the link. Every process uses the participant profile skyarm_participant_udp (UDPv4 only:
# shared memory would "discover" peers in the other namespace, same /dev/shm, and then carry
# nothing or bypass the link).
#
# Latency injection on the flight-ground link only: --link-netem SPEC gives every process
# `--netem SPEC,dst=<the other host's address>` (common/netem: the user-space ChainingTransport
# decorator; this kernel has no netem qdisc). Datagrams to the own host (loopback, own address)
# and multicast discovery are untouched; the delay applies in BOTH directions, so the plant's
# loop latency (state -> command) rises by twice the delay.
#
# Usage (root; the build's bin directory holds the component executables):
#   deploy/netns/skyarm-netns.sh --bin build/bin --out out/netns [--duration 12] [--domain 0]
#       [--law pt-aftsmc] [--link-netem delay=5ms] [--run-id ID] [--prefix skyarm]
#       [--startup-timeout 30] [--timeout SECONDS] [--monitor] [--plots] [--scenario FILE]
#       [--config-dir DIR]    # component configs (default deploy/config; the plant's is generated)
#   deploy/netns/skyarm-netns.sh --cleanup-stale [--prefix skyarm]   # remove crashed runs' leftovers
#
# Names: namespaces are <prefix>-<run id>-flight and <prefix>-<run id>-ground (the run id is
# random unless given), so parallel runs never collide; the veth ends are created inside the
# namespaces (`ip link add ... netns`), never in the root namespace, so their fixed names
# cannot collide either. Each live run keeps /run/skyarm-netns/<prefix>-<run id>.owner (pid and
# start time of this script). At start, and with --cleanup-stale, namespaces of <prefix> whose
# owner is gone (crashed, SIGKILLed) are removed with the processes inside them.
#
# Cleanup: a trap on EXIT, INT and TERM stops the processes (SIGTERM, then SIGKILL after 3 s),
# kills whatever else runs in the namespaces, deletes them (which deletes the veth pair) and
# the owner file. Interrupted: exit 130 (INT) or 143 (TERM). Only SIGKILL of this script leaves
# anything behind, and the next run (or --cleanup-stale) removes it.
#
# Outputs in --out: logs/<process>.log, logger/ (the logger's CSV, summary.json, scenario.yaml),
# plant.yaml (the plant config used), link_stats.txt (`ip -s link` of the veth and lo in both
# namespaces at the end), netns_run.json (run id, namespaces, addresses, per-process exit codes, the veth
# counters, the netem spec), and monitor_report.json with --monitor. The monitor runs on flight,
# and its per-link latency is receive time minus publish time, so its "command" link crosses
# the flight-ground link and its "state" link does not.
#
# Exit: 0 when every process exited 0; 1 when one failed or the run timed out (the others are
# stopped at the first failure); 2 for bad usage (named); 3 when not root or `ip netns` is
# unavailable (the e2e test skips on that only).
set -euo pipefail

readonly SCRIPT_DIR="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
readonly REPO_DIR="$(cd "$SCRIPT_DIR/../.." && pwd)"
readonly STATE_DIR="/run/skyarm-netns"
readonly FLIGHT_ADDR="10.201.0.1"
readonly GROUND_ADDR="10.201.0.2"
readonly FLIGHT_IF="to-ground"
readonly GROUND_IF="to-flight"

bin_dir=""
out_dir=""
duration="12"
domain="0"
law="pt-aftsmc"
link_netem=""
run_id=""
prefix="skyarm"
startup_timeout="30"
timeout_s=""
with_monitor=0
plots=0
cleanup_stale_only=0
scenario="$REPO_DIR/deploy/scenarios/paper.yaml"
profiles="$REPO_DIR/deploy/qos/skyarm_profiles.xml"
config_dir="$REPO_DIR/deploy/config"

log() { echo "[netns] $*" >&2; }
usage_error() { echo "skyarm-netns: $*" >&2; exit 2; }

need_value() { [ $# -ge 2 ] && [ -n "$2" ] || usage_error "$1 needs a value"; }
while [ $# -gt 0 ]; do
  case "$1" in
    --bin) need_value "$@"; bin_dir="$2"; shift 2 ;;
    --out) need_value "$@"; out_dir="$2"; shift 2 ;;
    --duration) need_value "$@"; duration="$2"; shift 2 ;;
    --domain) need_value "$@"; domain="$2"; shift 2 ;;
    --law) need_value "$@"; law="$2"; shift 2 ;;
    --link-netem) need_value "$@"; link_netem="$2"; shift 2 ;;
    --run-id) need_value "$@"; run_id="$2"; shift 2 ;;
    --prefix) need_value "$@"; prefix="$2"; shift 2 ;;
    --startup-timeout) need_value "$@"; startup_timeout="$2"; shift 2 ;;
    --timeout) need_value "$@"; timeout_s="$2"; shift 2 ;;
    --scenario) need_value "$@"; scenario="$2"; shift 2 ;;
    --config-dir) need_value "$@"; config_dir="$2"; shift 2 ;;
    --monitor) with_monitor=1; shift ;;
    --plots) plots=1; shift ;;
    --cleanup-stale) cleanup_stale_only=1; shift ;;
    -h|--help) sed -n '2,/^set -euo/p' "$0" | sed '$d;s/^# \{0,1\}//'; exit 0 ;;
    *) usage_error "unknown option '$1' (see --help)" ;;
  esac
done

[[ "$prefix" =~ ^[a-z][a-z0-9]{0,15}$ ]] || usage_error "--prefix '$prefix': 1-16 of [a-z0-9], starting with a letter"
if [ -z "$run_id" ]; then run_id="$(printf '%04x%04x' "$(( $$ & 0xffff ))" "$RANDOM")"; fi
[[ "$run_id" =~ ^[a-z0-9]{1,16}$ ]] || usage_error "--run-id '$run_id': 1-16 of [a-z0-9]"

if [ "$(id -u)" -ne 0 ]; then echo "skyarm-netns: needs root (network namespaces)" >&2; exit 3; fi
if ! ip netns list >/dev/null 2>&1; then echo "skyarm-netns: 'ip netns' is unavailable" >&2; exit 3; fi

# ---- leftovers of crashed runs ------------------------------------------------------------
proc_start_time() { awk '{print $22}' "/proc/$1/stat" 2>/dev/null || true; }

owner_alive() {  # $1 = "<prefix>-<run id>"
  local f="$STATE_DIR/$1.owner" pid start
  [ -f "$f" ] || return 1
  read -r pid start < "$f" || return 1
  [ -n "$pid" ] && [ -d "/proc/$pid" ] && [ "$(proc_start_time "$pid")" = "$start" ]
}

delete_namespace() {  # kills everything inside, then deletes it
  local ns="$1" pids
  pids="$(ip netns pids "$ns" 2>/dev/null || true)"
  if [ -n "$pids" ]; then
    kill -TERM $pids 2>/dev/null || true
    for _ in $(seq 30); do
      pids="$(ip netns pids "$ns" 2>/dev/null || true)"
      [ -z "$pids" ] && break
      sleep 0.1
    done
    [ -n "$pids" ] && kill -KILL $pids 2>/dev/null || true
  fi
  ip netns delete "$ns" 2>/dev/null || true
}

cleanup_stale() {
  local ns run
  for ns in $(ip netns list 2>/dev/null | awk '{print $1}'); do
    [[ "$ns" =~ ^${prefix}-([a-z0-9]+)-(flight|ground)$ ]] || continue
    run="$prefix-${BASH_REMATCH[1]}"
    owner_alive "$run" && continue
    log "removing leftover namespace $ns (its run is gone)"
    delete_namespace "$ns"
    rm -f "$STATE_DIR/$run.owner"
  done
}

if [ "$cleanup_stale_only" -eq 1 ]; then cleanup_stale; exit 0; fi

# ---- validate the run's inputs -------------------------------------------------------------
[ -n "$bin_dir" ] || usage_error "--bin DIR is required (the build's bin directory)"
[ -n "$out_dir" ] || usage_error "--out DIR is required"
bin_dir="$(cd "$bin_dir" 2>/dev/null && pwd)" || usage_error "--bin: no such directory"
components=(plant reference observer controller logger)
[ "$with_monitor" -eq 1 ] && components+=(monitor)
for c in "${components[@]}"; do
  [ -x "$bin_dir/$c" ] || usage_error "--bin $bin_dir: no executable '$c'"
done
[[ "$duration" =~ ^[0-9]+([.][0-9]+)?$ ]] || usage_error "--duration '$duration': a number of seconds"
[[ "$domain" =~ ^[0-9]+$ ]] && [ "$domain" -le 232 ] || usage_error "--domain '$domain': 0..232"
[[ "$startup_timeout" =~ ^[0-9]+([.][0-9]+)?$ ]] || usage_error "--startup-timeout '$startup_timeout': seconds"
[ -f "$scenario" ] || usage_error "--scenario $scenario: no such file"
config_names=(controller logger observer reference)
[ "$with_monitor" -eq 1 ] && config_names+=(monitor)
for c in "${config_names[@]}"; do
  [ -f "$config_dir/$c.yaml" ] || usage_error "--config-dir $config_dir: no $c.yaml"
done
if [ -z "$timeout_s" ]; then
  timeout_s="$(awk -v d="$duration" -v s="$startup_timeout" 'BEGIN{printf "%d", 2*d + s + 30}')"
fi
[[ "$timeout_s" =~ ^[0-9]+$ ]] || usage_error "--timeout '$timeout_s': whole seconds"
if [ -n "$link_netem" ]; then
  [[ "$link_netem" != *dst=* ]] || usage_error "--link-netem '$link_netem': no dst= (the script adds the peer's address)"
  # The real parser validates the spec (exit 2 naming the field) before anything is created.
  "$bin_dir/controller" --check --netem "$link_netem,dst=$FLIGHT_ADDR" --scenario "$scenario" \
    --profiles "$profiles" --config "$config_dir/controller.yaml" >/dev/null 2>&1 ||
    usage_error "--link-netem '$link_netem' is rejected: $("$bin_dir/controller" --check \
      --netem "$link_netem" --scenario "$scenario" 2>&1 | tail -1)"
fi
mkdir -p "$out_dir/logs"
out_dir="$(cd "$out_dir" && pwd)"

readonly RUN="$prefix-$run_id"
readonly NS_FLIGHT="$RUN-flight"
readonly NS_GROUND="$RUN-ground"
names=()
pids=()
status=()
created=0

# ---- cleanup on every exit -----------------------------------------------------------------
stop_processes() {
  local i any=0
  for i in "${!pids[@]}"; do
    if kill -0 "${pids[$i]}" 2>/dev/null; then kill -TERM "${pids[$i]}" 2>/dev/null || true; any=1; fi
  done
  [ "$any" -eq 0 ] && return 0
  for _ in $(seq 30); do
    any=0
    for i in "${!pids[@]}"; do kill -0 "${pids[$i]}" 2>/dev/null && any=1; done
    [ "$any" -eq 0 ] && return 0
    sleep 0.1
  done
  for i in "${!pids[@]}"; do kill -KILL "${pids[$i]}" 2>/dev/null || true; done
}

cleanup() {
  trap - EXIT INT TERM
  set +e
  stop_processes
  if [ "$created" -eq 1 ]; then
    delete_namespace "$NS_FLIGHT"
    delete_namespace "$NS_GROUND"
    rm -f "$STATE_DIR/$RUN.owner"
    log "removed namespaces $NS_FLIGHT, $NS_GROUND"
  fi
}
on_signal() { log "interrupted ($1): cleaning up"; cleanup; [ "$1" = INT ] && exit 130; exit 143; }
trap cleanup EXIT
trap 'on_signal INT' INT
trap 'on_signal TERM' TERM

cleanup_stale

# ---- the hosts -----------------------------------------------------------------------------
mkdir -p "$STATE_DIR"
echo "$$ $(proc_start_time $$)" > "$STATE_DIR/$RUN.owner"
created=1
log "run $RUN: hosts $NS_FLIGHT ($FLIGHT_ADDR) and $NS_GROUND ($GROUND_ADDR)"
ip netns add "$NS_FLIGHT"
ip netns add "$NS_GROUND"
ip -n "$NS_FLIGHT" link add "$FLIGHT_IF" type veth peer name "$GROUND_IF" netns "$NS_GROUND"
for spec in "$NS_FLIGHT $FLIGHT_IF $FLIGHT_ADDR" "$NS_GROUND $GROUND_IF $GROUND_ADDR"; do
  read -r ns ifc addr <<< "$spec"
  ip -n "$ns" link set lo up
  ip -n "$ns" addr add "$addr/24" dev "$ifc"
  ip -n "$ns" link set "$ifc" up
  ip -n "$ns" route add 224.0.0.0/4 dev "$ifc"  # SPDP multicast goes out over the link
done
link_up=0
for _ in $(seq 50); do  # veth carrier comes up asynchronously
  if ip -n "$NS_FLIGHT" link show "$FLIGHT_IF" | grep -q 'state UP' &&
     ip -n "$NS_GROUND" link show "$GROUND_IF" | grep -q 'state UP'; then link_up=1; break; fi
  sleep 0.1
done
[ "$link_up" -eq 1 ] || { log "the veth link $FLIGHT_IF <-> $GROUND_IF did not come up in 5 s"; exit 1; }

# ---- the processes -------------------------------------------------------------------------
readers=3  # observer, controller, logger read the state
[ "$with_monitor" -eq 1 ] && readers=4
printf 'plant:\n  min_state_readers: %d\n  duration: %s\n' "$readers" "$duration" > "$out_dir/plant.yaml"

common=(--mode realtime --domain "$domain" --scenario "$scenario" --profiles "$profiles"
        --participant-profile skyarm_participant_udp --startup-timeout "$startup_timeout"
        --log-level info)
flight_netem=()
ground_netem=()
if [ -n "$link_netem" ]; then
  flight_netem=(--netem "$link_netem,dst=$GROUND_ADDR")
  ground_netem=(--netem "$link_netem,dst=$FLIGHT_ADDR")
fi

start() {  # start NAME NAMESPACE ARGS...: `ip netns exec` execs the command, so $! is its pid
  local name="$1" ns="$2"; shift 2
  env -u SKYARM_NETEM ip netns exec "$ns" "$@" > "$out_dir/logs/$name.log" 2>&1 < /dev/null &
  names+=("$name"); pids+=("$!"); status+=("")
  log "started $name on ${ns##*-} (pid $!): $*"
}

logger_args=(--config "$config_dir/logger.yaml" --out "$out_dir/logger")
[ "$plots" -eq 1 ] || logger_args+=(--no-plots)
start logger "$NS_FLIGHT" "$bin_dir/logger" "${common[@]}" "${logger_args[@]}" "${flight_netem[@]}"
if [ "$with_monitor" -eq 1 ]; then
  start monitor "$NS_FLIGHT" "$bin_dir/monitor" "${common[@]}" --config "$config_dir/monitor.yaml" \
    --report "$out_dir/monitor_report.json" "${flight_netem[@]}"
fi
start reference "$NS_FLIGHT" "$bin_dir/reference" "${common[@]}" --config "$config_dir/reference.yaml" \
  "${flight_netem[@]}"
start observer "$NS_FLIGHT" "$bin_dir/observer" "${common[@]}" --config "$config_dir/observer.yaml" \
  "${flight_netem[@]}"
start controller "$NS_GROUND" "$bin_dir/controller" "${common[@]}" --config "$config_dir/controller.yaml" \
  --law "$law" "${ground_netem[@]}"
sleep 0.5
start plant "$NS_FLIGHT" "$bin_dir/plant" "${common[@]}" --config "$out_dir/plant.yaml" "${flight_netem[@]}"

# ---- wait: all exit 0 (the plant ends the run with SIM_SHUTDOWN), or the first failure -----
deadline=$(( SECONDS + timeout_s ))
result=0
while :; do
  running=0
  for i in "${!pids[@]}"; do
    [ -n "${status[$i]}" ] && continue
    if kill -0 "${pids[$i]}" 2>/dev/null; then running=1; continue; fi
    rc=0; wait "${pids[$i]}" || rc=$?
    status[$i]="$rc"
    log "${names[$i]} exited $rc"
    if [ "$rc" -ne 0 ]; then result=1; fi
  done
  [ "$running" -eq 0 ] && break
  if [ "$result" -ne 0 ]; then log "a process failed: stopping the others"; break; fi
  if [ "$SECONDS" -ge "$deadline" ]; then log "the run did not finish in ${timeout_s} s"; result=1; break; fi
  sleep 0.2
done
stop_processes
for i in "${!pids[@]}"; do
  if [ -z "${status[$i]}" ]; then rc=0; wait "${pids[$i]}" || rc=$?; status[$i]="$rc"; fi
done

# ---- collect the link counters while the namespaces still exist ----------------------------
# Quiesce the link first. With every process gone the kernel still sends on its own (IGMP and
# MLD reports repeat at random times up to seconds after a socket leaves a group: CI once saw a
# 54-byte IGMPv3 report land between two reads). A veth end's rx counter is its peer's tx counter,
# so once neither end is up, one end's tx equals the other's rx in every read.
ip -n "$NS_GROUND" link set dev "$GROUND_IF" down 2>/dev/null || true
ip -n "$NS_FLIGHT" link set dev "$FLIGHT_IF" down 2>/dev/null || true
counter() { ip netns exec "$1" cat "/sys/class/net/$2/statistics/$3"; }
{
  echo "== $NS_FLIGHT"; ip -n "$NS_FLIGHT" -s link show "$FLIGHT_IF"; ip -n "$NS_FLIGHT" -s link show lo
  echo "== $NS_GROUND"; ip -n "$NS_GROUND" -s link show "$GROUND_IF"; ip -n "$NS_GROUND" -s link show lo
} > "$out_dir/link_stats.txt"
link_json() {  # host namespace interface address
  printf '"%s": {"namespace": "%s", "interface": "%s", "address": "%s", ' "$1" "$2" "$3" "$4"
  printf '"tx_bytes": %s, "rx_bytes": %s, "tx_packets": %s, "rx_packets": %s}' \
    "$(counter "$2" "$3" tx_bytes)" "$(counter "$2" "$3" rx_bytes)" \
    "$(counter "$2" "$3" tx_packets)" "$(counter "$2" "$3" rx_packets)"
}
{
  printf '{\n  "run": "%s",\n  "result": %d,\n  "duration": %s,\n  "domain": %s,\n' \
    "$RUN" "$result" "$duration" "$domain"
  printf '  "link_netem": "%s",\n  "links": {\n    ' "$link_netem"
  link_json flight "$NS_FLIGHT" "$FLIGHT_IF" "$FLIGHT_ADDR"; printf ',\n    '
  link_json ground "$NS_GROUND" "$GROUND_IF" "$GROUND_ADDR"; printf '\n  },\n  "processes": {'
  sep=""
  for i in "${!names[@]}"; do printf '%s"%s": %s' "$sep" "${names[$i]}" "${status[$i]}"; sep=", "; done
  printf '}\n}\n'
} > "$out_dir/netns_run.json"
log "link $FLIGHT_IF: tx $(counter "$NS_FLIGHT" "$FLIGHT_IF" tx_bytes) B, rx $(counter "$NS_FLIGHT" "$FLIGHT_IF" rx_bytes) B"
log "outputs in $out_dir (result $result)"
exit "$result"
