#!/usr/bin/env bash
# Loop latency of the real distributed loop vs a bare Fast DDS ping-pong, one command.
#
#   bench/loop_latency.sh [--seconds S] [--variants "default shm udp"] [--rt "off on"] [--hops N]
#       [--build DIR] [--domain-base D] [--report NAME] [--dds-priority N]
#
# For each transport variant (bench/qos_variant.py):
#   default  the shipped profiles: builtin transports (shared memory + UDPv4), data-sharing AUTO
#   shm      shared-memory transport only, data-sharing OFF
#   udp      UDPv4 only (skyarm_participant_udp), data-sharing OFF
#   secure   the shipped profiles, every process secured (DDS Security) with a fresh keystore
#            of the default governance (per-topic, docs/security.md)
#   secure_all  the same with `--governance encrypt-all` (every protection kind ENCRYPT)
#   secure_shm  secured (per-topic) with every process on shared memory only (as `shm`)
#            (a secured participant on the builtin transports runs on UDPv4 only, so `secure`
#            is UDPv4: docs/security.md, "What protection costs")
# it runs, one after the other, on loopback at 1 kHz for S seconds (default 60):
#   real      bench/launch/loop.yaml: plant, reference, observer, PT-AFTSMC controller; the
#             plant's own measurement (state k published -> command with state_seq = k
#             received, its monotonic clock), as its end-of-run summary and PlantStatus report
#   baseline  bench/launch/pingpong.yaml: bench_loop_pingpong with the same hops (default 3:
#             state -> observer -> estimate -> controller -> command, the real controller's
#             critical path), types, payload sizes, XML profiles and participant profile,
#             relays answering in the DDS listener
#   handoff   (first variant only) the same ping-pong with relays that latch in the listener and
#             publish from a loop thread, the components' pattern: isolates what that costs
# Each of those runs twice by default (--rt "off on"): without realtime execution, and with
# every process SCHED_FIFO and memory locked (docs/realtime.md; needs root, else each process
# says it was refused and runs without). --dds-priority N sets Fast DDS's own threads' priority
# in the real loop and the ping-pong alike (default: the launch files', 0 = the process's priority; 40 puts them below the loop). Next to every run, bench/proc_cpu.py measures the CPU
# of each process from 3 s after its launch to 2 s before its end (a process that has exited
# cannot be sampled).
# The secured variants run the real loop only (no probe and no ping-pong: the bench tool has
# no identity) and are compared with the `default` real loop of the same run (goal p50 <= 1.5x).
# It writes bench/results/NAME.md (default NAME loop_latency; the secured comparison is kept as
# loop_latency_secure) (ratios real/baseline in the same run; goals p50 <=
# 1.1x, p99 <= 1.2x; CPU per process) plus the raw JSON next to it. Needs a build with the
# components and bench_loop_pingpong (default build dir: $SKYARM_BUILD_DIR or build/).
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${SKYARM_BUILD_DIR:-$root/build}"
seconds=60
variants="default shm udp"
report=loop_latency
rt_modes="off on"
hops=3
dds_priority=""
domain_base=80  # 80-91; the tests take their domains from a lock file per id (tests/common/test_domain.h)

usage() { sed -n '2,34p' "$0" | sed 's/^# \{0,1\}//'; }
while [ $# -gt 0 ]; do
  case "$1" in
    --seconds) seconds="$2"; shift 2 ;;
    --variants) variants="$2"; shift 2 ;;
    --rt) rt_modes="$2"; shift 2 ;;
    --hops) hops="$2"; shift 2 ;;
    --build) build="$2"; shift 2 ;;
    --domain-base) domain_base="$2"; shift 2 ;;
    --report) report="$2"; shift 2 ;;
    --dds-priority) dds_priority="$2"; shift 2 ;;
    -h|--help) usage; exit 0 ;;
    *) echo "loop_latency.sh: unknown option '$1' (see --help)" >&2; exit 2 ;;
  esac
done
case "$seconds" in ''|*[!0-9]*) echo "loop_latency.sh: --seconds must be a positive integer, got '$seconds'" >&2; exit 2 ;; esac
[ "$seconds" -ge 8 ] || { echo "loop_latency.sh: --seconds must be >= 8 (CPU is measured from 3 s to S - 2 s)" >&2; exit 2; }
for r in $rt_modes; do
  case "$r" in off|on) ;; *) echo "loop_latency.sh: --rt takes off and/or on, got '$r'" >&2; exit 2 ;; esac
done
case "$report" in ''|*[!A-Za-z0-9_-]*) echo "loop_latency.sh: --report must be a file name of letters, digits, '_' and '-', got '$report'" >&2; exit 2 ;; esac
case "$domain_base" in ''|*[!0-9]*) echo "loop_latency.sh: --domain-base must be a non-negative integer, got '$domain_base'" >&2; exit 2 ;; esac
[ "$domain_base" -le 212 ] || { echo "loop_latency.sh: --domain-base must be <= 212 (a run uses up to 20 domains from it)" >&2; exit 2; }
case "$hops" in 2|3) ;; *) echo "loop_latency.sh: --hops must be 2 or 3, got '$hops'" >&2; exit 2 ;; esac
for v in $variants; do
  case "$v" in default|shm|udp|secure|secure_all|secure_shm) ;; *) echo "loop_latency.sh: unknown variant '$v' (default, shm, udp, secure, secure_all, secure_shm)" >&2; exit 2 ;; esac
done
skyarm="$build/bin/skyarm"
for exe in skyarm bench_loop_pingpong plant observer controller reference; do
  [ -x "$build/bin/$exe" ] || { echo "loop_latency.sh: $build/bin/$exe not built" >&2; exit 2; }
done

results_dir="$root/bench/results"
mkdir -p "$results_dir"
work="$(mktemp -d /tmp/skyarm-loop-latency-XXXXXX)"
trap 'rm -rf "$work"' EXIT
for v in default shm udp secure secure_all secure_shm; do rm -f "$results_dir/${report}_${v}_rt"*; done
py=/usr/bin/python3

# The secured real loop: bench/launch/loop.yaml without the probe (the bench tool has no
# identity), with the paths its ${launch_dir} would have given.
secure_launch="$work/loop_secure.yaml"
"$py" - "$root/bench/launch/loop.yaml" "$secure_launch" <<'EOF'
import sys, yaml
launch = yaml.safe_load(open(sys.argv[1]))
launch["processes"] = [p for p in launch["processes"] if p["name"] != "probe"]
yaml.safe_dump(launch, open(sys.argv[2], "w"), sort_keys=False)
EOF

# run NAME LAUNCH DOMAIN LOG [--set ...]: one launch, with the CPU of its processes measured.
run() {
  local name="$1" launch="$2" domain="$3" log="$4"; shift 4
  "$py" "$root/bench/proc_cpu.py" --domain "$domain" --delay 3 --window $((seconds - 5)) \
    --out "$work/$name.cpu.json" &
  local cpu_pid=$!
  if ! "$skyarm" launch "$launch" -q --domain "$domain" --out "$work/$name" --set seconds="$seconds" "$@" > "$log" 2>&1; then
    kill "$cpu_pid" 2>/dev/null || true
    echo "[loop_latency] $name failed:" >&2; tail -20 "$log" >&2; exit 1
  fi
  wait "$cpu_pid" || { echo "[loop_latency] $name: CPU sampling failed" >&2; exit 1; }
}

i=0
for v in $variants; do
  participant=skyarm_participant
  [ "$v" = udp ] && participant=skyarm_participant_udp
  profiles="$work/$v.xml"
  qos=$v
  case "$v" in secure|secure_all) qos=default ;; secure_shm) qos=shm ;; esac
  "$py" "$root/bench/qos_variant.py" "$root/deploy/qos/skyarm_profiles.xml" "$profiles" "$qos"
  for r in $rt_modes; do
    policy=other; lock=false
    [ "$r" = on ] && { policy=fifo; lock=true; }
    tag="${v}_rt${r}"
    mkdir -p "$work/$tag" "$work/${tag}_baseline" "$work/${tag}_handoff"
    common=(--set profiles="$profiles" --set participant_profile="$participant" --set sched_policy="$policy" --set lock_memory="$lock")
    [ -n "$dds_priority" ] && common+=(--set dds_priority="$dds_priority")
    case "$v" in
      secure*)
        governance=per-topic
        [ "$v" = secure_all ] && governance=encrypt-all
        keystore="$work/keystore_$v"
        [ -d "$keystore" ] || "$skyarm" keystore create "$keystore" --governance "$governance" > "$work/$tag/keystore.log" 2>&1 \
          || { echo "[loop_latency] $v: keystore create failed:" >&2; cat "$work/$tag/keystore.log" >&2; exit 1; }
        echo "[loop_latency] $v, realtime execution $r: secured real loop (governance $governance), ${seconds} s"
        SKYARM_SECURITY="$keystore" run "$tag" "$secure_launch" $((domain_base + i)) "$work/$tag/real.log" "${common[@]}" \
          --set scenario="$root/deploy/scenarios/paper.yaml" --set config_dir="$root/deploy/config"
        ;;
      *)
        echo "[loop_latency] $v, realtime execution $r: real loop, ${seconds} s"
        run "$tag" "$root/bench/launch/loop.yaml" $((domain_base + i)) "$work/$tag/real.log" "${common[@]}"
        ;;
    esac
    grep -h "summary:" "$work/$tag/real.log" | grep "^\[plant\]" > "$work/$tag/plant_summary.txt" || true
    cp "$work/$tag/plant_summary.txt" "$results_dir/${report}_${tag}_plant_summary.txt"
    cp "$work/$tag.cpu.json" "$results_dir/${report}_${tag}_cpu.json"
    case "$v" in secure*) i=$((i + 2)); continue ;; esac
    echo "[loop_latency] $v, realtime execution $r: baseline ping-pong ($hops hops), ${seconds} s"
    run "${tag}_baseline" "$root/bench/launch/pingpong.yaml" $((domain_base + i + 1)) "$work/$tag/baseline.log" \
      "${common[@]}" --set hops="$hops"
    if [ "$i" -eq 0 ]; then
      echo "[loop_latency] $v, realtime execution $r: baseline ping-pong with thread hand-off ($hops hops), ${seconds} s"
      run "${tag}_handoff" "$root/bench/launch/pingpong.yaml" $((domain_base + i + 1)) "$work/$tag/handoff.log" \
        "${common[@]}" --set hops="$hops" --set handoff=true
      cp "$work/${tag}_handoff/baseline.json" "$results_dir/${report}_${tag}_handoff.json"
    fi
    cp "$work/$tag/loop.json" "$results_dir/${report}_${tag}_real.json"
    cp "$work/${tag}_baseline/baseline.json" "$results_dir/${report}_${tag}_baseline.json"
    cp "$work/${tag}_baseline.cpu.json" "$results_dir/${report}_${tag}_baseline_cpu.json"
    i=$((i + 2))
  done
done

"$py" - "$results_dir" "$seconds" "$hops" "$variants" "$rt_modes" "$report" <<'EOF'
import json, os, platform, re, sys, time
results, seconds, hops, variants, rt_modes, report = sys.argv[1], sys.argv[2], sys.argv[3], sys.argv[4].split(), sys.argv[5].split(), sys.argv[6]
LOOP = ("plant", "reference", "observer", "controller")

def load(name):
    path = os.path.join(results, "%s_%s.json" % (report, name))
    return json.load(open(path)) if os.path.exists(path) else None

def cpu(name):
    # Keyed by executable (proc_cpu.py adds ":<law>" to a controller's name): sum per executable.
    c = load(name + "_cpu")
    out = {}
    for key, value in (c["cpu_percent_of_one_core"] if c else {}).items():
        exe = key.split(":")[0].split("#")[0]
        out[exe] = out.get(exe, 0.0) + value
    return out

def summary_figures(summary):
    f = {}
    m = re.search(r"loop latency n=(\d+) p50=([0-9.]+) ms p99=([0-9.]+) ms max=([0-9.]+) ms", summary)
    if m:
        f["real"] = {"count": int(m.group(1)), "p50_s": float(m.group(2)) * 1e-3,
                     "p99_s": float(m.group(3)) * 1e-3, "max_s": float(m.group(4)) * 1e-3}
    m = re.search(r"timer lateness n=\d+ p50=([0-9.]+) ms p99=([0-9.]+) ms max=([0-9.]+) ms", summary)
    if m:
        f["lateness"] = "%s / %s / %s" % m.groups()
    m = re.search(r"command \(reader\) (\d+)", summary)
    if m:
        f["command_misses"] = int(m.group(1))
    m = re.search(r"; scheduling ([^;]*)", summary)
    f["scheduling"] = m.group(1).strip() if m else "?"
    return f

ms = lambda s: "%.3f" % (s * 1e3)
lines = [
    "# Loop latency and CPU: distributed SkyArm loop vs bare Fast DDS ping-pong",
    "",
    "Generated by `bench/loop_latency.sh --seconds %s --hops %s --variants \"%s\" --rt \"%s\"%s` on %s (%s, %d cores)."
    % (seconds, hops, " ".join(variants), " ".join(rt_modes),
       "" if report == "loop_latency" else " --report " + report, time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
       platform.platform(), os.cpu_count()),
    "Load average at the end: %s." % " ".join(open("/proc/loadavg").read().split()[:3]),
    "",
    "Loop latency = state k published -> command computed from state k received, on the plant's "
    "monotonic clock, at 1 kHz for %s s. *real*: the plant's own measurement (its end-of-run summary, "
    "whole run; plant, reference, observer, PT-AFTSMC controller, each its own process). *baseline*: "
    "bench_loop_pingpong through the same %s hops with the same types, payload sizes, XML profiles "
    "and participant profile, relays answering in the DDS listener (*thread hand-off*: relays latch in "
    "the listener and publish from a loop thread). *rt on*: every process SCHED_FIFO (plant 50, observer "
    "and controller 48, reference 46) with memory locked; *rt off*: SCHED_OTHER. Histogram bins: 1.2 %% "
    "(runtime::LatencyHistogram, both sides). *secure*, *secure_all*: the real loop with every process "
    "secured (governance per-topic, resp. encrypt-all; docs/security.md; UDPv4 only); *secure_shm*: per-topic "
    "with every process on shared memory only; each compared with the *default* real "
    "loop of the same run and rt mode. CPU: percent of one core from 3 s after start to 2 s before the end of "
    "the run, from /proc/PID/stat (bench/proc_cpu.py)." % (seconds, hops),
    "",
    "| transport | rt | system | samples | p50 ms | p99 ms | max ms | p50 ratio | p99 ratio | goals (1.1x / 1.2x) | CPU % of one core |",
    "|---|---|---|---|---|---|---|---|---|---|---|",
]
notes, summaries, real_by_tag = [], [], {}
for v in variants:
    for r in rt_modes:
        tag = "%s_rt%s" % (v, r)
        real, base, handoff = load(tag + "_real"), load(tag + "_baseline"), load(tag + "_handoff")
        secured = v.startswith("secure")
        summary = open(os.path.join(results, "%s_%s_plant_summary.txt" % (report, tag))).read().strip()
        summaries.append("- %s, rt %s: `%s`" % (v, r, summary or "(no summary line found)"))
        f = summary_figures(summary)
        real = f.get("real", real)  # the plant's whole-run summary; the probe's last status as fallback
        if real is None:
            sys.exit("loop_latency.sh: %s: no plant summary and no probe result" % tag)
        real_by_tag[tag] = real
        rc, bc = cpu(tag), cpu(tag + "_baseline")
        loop_cpu = sum(rc.get(n, 0.0) for n in LOOP)
        per = ", ".join("%s %.1f" % (n, rc.get(n, float("nan"))) for n in LOOP)
        if secured:
            u = real_by_tag.get("default_rt%s" % r)
            if u:
                r50, r99 = real["p50_s"] / u["p50_s"], real["p99_s"] / u["p99_s"]
                lines.append("| %s | %s | real, secured (vs default real) | %d | %s | %s | %s | %.2f | %.2f | p50 <= 1.5x: %s | %.1f (%s) |"
                             % (v, r, real["count"], ms(real["p50_s"]), ms(real["p99_s"]), ms(real["max_s"]), r50, r99,
                                "met" if r50 <= 1.5 else "NOT met", loop_cpu, per))
            else:
                lines.append("| %s | %s | real, secured | %d | %s | %s | %s | | | (no default variant before it) | %.1f (%s) |"
                             % (v, r, real["count"], ms(real["p50_s"]), ms(real["p99_s"]), ms(real["max_s"]), loop_cpu, per))
            notes.append("- %s, rt %s: timer lateness p50/p99/max %s ms, command-reader deadline misses %s; %s"
                         % (v, r, f.get("lateness", "?"), f.get("command_misses", "?"), f.get("scheduling", "?")))
            continue
        r50 = real["p50_s"] / base["p50_s"] if base["p50_s"] > 0 else float("inf")
        r99 = real["p99_s"] / base["p99_s"] if base["p99_s"] > 0 else float("inf")
        goals = "%s / %s" % ("met" if r50 <= 1.1 else "NOT met", "met" if r99 <= 1.2 else "NOT met")
        lines.append("| %s | %s | real | %d | %s | %s | %s | %.2f | %.2f | %s | %.1f (%s) |"
                     % (v, r, real["count"], ms(real["p50_s"]), ms(real["p99_s"]), ms(real["max_s"]), r50, r99,
                        goals, loop_cpu, per))
        lines.append("| %s | %s | baseline | %d (lost %d) | %s | %s | %s | | | | %.1f |"
                     % (v, r, base["count"], base["lost"], ms(base["p50_s"]), ms(base["p99_s"]), ms(base["max_s"]),
                        sum(bc.values())))
        if handoff:
            hc = cpu(tag + "_handoff")
            lines.append("| %s | %s | baseline, thread hand-off | %d (lost %d) | %s | %s | %s | %.2f | %.2f | (vs baseline) | %s |"
                         % (v, r, handoff["count"], handoff["lost"], ms(handoff["p50_s"]), ms(handoff["p99_s"]),
                            ms(handoff["max_s"]), handoff["p50_s"] / base["p50_s"], handoff["p99_s"] / base["p99_s"],
                            "%.1f" % sum(hc.values()) if hc else ""))
        notes.append("- %s, rt %s: timer lateness p50/p99/max %s ms, command-reader deadline misses %s; %s"
                     % (v, r, f.get("lateness", "?"), f.get("command_misses", "?"), f.get("scheduling", "?")))
lines += ["", "Plant timer and scheduling (its end-of-run summary):", ""] + notes
lines += ["", "Plant end-of-run summaries (whole run):", ""] + summaries + [""]
open(os.path.join(results, report + ".md"), "w").write("\n".join(lines))
print("\n".join(lines))
EOF
echo "[loop_latency] wrote $results_dir/$report.md"
