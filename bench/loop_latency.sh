#!/usr/bin/env bash
# Loop latency of the real distributed loop vs a bare Fast DDS ping-pong, one command.
#
#   bench/loop_latency.sh [--seconds S] [--variants "default shm udp"] [--hops N] [--build DIR]
#       [--domain-base D]
#
# For each transport variant (bench/qos_variant.py):
#   default  the shipped profiles: builtin transports (shared memory + UDPv4), data-sharing AUTO
#   shm      shared-memory transport only, data-sharing OFF
#   udp      UDPv4 only (skyarm_participant_udp), data-sharing OFF
#   secure   the shipped profiles, every process secured (DDS Security) with a fresh keystore
#            of the default governance (per-topic, docs/security.md)
#   secure_all  the same with `--governance encrypt-all` (every protection kind ENCRYPT)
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
# and writes bench/results/loop_latency.md (ratios real/baseline; goals p50 <= 1.3x,
# p99 <= 1.5x) plus the raw JSON next to it. The secured variants run the real loop only (no
# probe, no ping-pong: the bench tool has no identity) and are compared with the `default`
# real loop of the same run (goal: p50 <= 1.5x). Every real loop also reports the CPU of each
# process (bench/proc_cpu.py: /proc/PID/stat after a 3 s settle), and the load average. Needs a build with the components and
# bench_loop_pingpong (default build dir: $SKYARM_BUILD_DIR or build/).
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${SKYARM_BUILD_DIR:-$root/build}"
seconds=60
variants="default shm udp"
hops=3
domain_base=80  # 80-89: clear of the tests (60-69 e2e, 100-232 integration)

usage() { sed -n '2,29p' "$0" | sed 's/^# \{0,1\}//'; }
while [ $# -gt 0 ]; do
  case "$1" in
    --seconds) seconds="$2"; shift 2 ;;
    --variants) variants="$2"; shift 2 ;;
    --hops) hops="$2"; shift 2 ;;
    --build) build="$2"; shift 2 ;;
    --domain-base) domain_base="$2"; shift 2 ;;
    -h|--help) usage; exit 0 ;;
    *) echo "loop_latency.sh: unknown option '$1' (see --help)" >&2; exit 2 ;;
  esac
done
case "$seconds" in ''|*[!0-9]*) echo "loop_latency.sh: --seconds must be a positive integer, got '$seconds'" >&2; exit 2 ;; esac
[ "$seconds" -ge 1 ] || { echo "loop_latency.sh: --seconds must be >= 1" >&2; exit 2; }
case "$domain_base" in ''|*[!0-9]*) echo "loop_latency.sh: --domain-base must be a non-negative integer, got '$domain_base'" >&2; exit 2 ;; esac
[ "$domain_base" -le 222 ] || { echo "loop_latency.sh: --domain-base must be <= 222" >&2; exit 2; }
case "$hops" in 2|3) ;; *) echo "loop_latency.sh: --hops must be 2 or 3, got '$hops'" >&2; exit 2 ;; esac
for v in $variants; do
  case "$v" in default|shm|udp|secure|secure_all) ;; *) echo "loop_latency.sh: unknown variant '$v' (default, shm, udp, secure, secure_all)" >&2; exit 2 ;; esac
done
skyarm="$build/bin/skyarm"
for exe in skyarm bench_loop_pingpong plant observer controller reference; do
  [ -x "$build/bin/$exe" ] || { echo "loop_latency.sh: $build/bin/$exe not built" >&2; exit 2; }
done

results_dir="$root/bench/results"
mkdir -p "$results_dir"
work="$(mktemp -d /tmp/skyarm-loop-latency-XXXXXX)"
trap 'rm -rf "$work"' EXIT
rm -f "$results_dir"/loop_latency_*.json "$results_dir"/loop_latency_*_plant_summary.txt
py=/usr/bin/python3
uptime > "$work/load_before.txt"

# The secured real loop: bench/launch/loop.yaml without the probe (the bench tool has no
# identity), with the paths its ${launch_dir} would have given.
secure_launch="$work/loop_secure.yaml"
"$py" - "$root/bench/launch/loop.yaml" "$secure_launch" <<'EOF'
import sys, yaml
launch = yaml.safe_load(open(sys.argv[1]))
launch["processes"] = [p for p in launch["processes"] if p["name"] != "probe"]
yaml.safe_dump(launch, open(sys.argv[2], "w"), sort_keys=False)
EOF

i=0
for v in $variants; do
  participant=skyarm_participant
  [ "$v" = udp ] && participant=skyarm_participant_udp
  profiles="$work/$v.xml"
  qos=$v
  case "$v" in secure|secure_all) qos=default ;; esac
  "$py" "$root/bench/qos_variant.py" "$root/deploy/qos/skyarm_profiles.xml" "$profiles" "$qos"
  mkdir -p "$work/$v"
  domain=$((domain_base + 2 * i))
  "$py" "$root/bench/proc_cpu.py" --domain "$domain" --out "$work/$v/cpu.json" &
  sampler=$!
  case "$v" in
    secure|secure_all)
      governance=per-topic
      [ "$v" = secure_all ] && governance=encrypt-all
      "$skyarm" keystore create "$work/keystore_$v" --governance "$governance" > "$work/$v/keystore.log" 2>&1 \
        || { echo "[loop_latency] $v: keystore create failed:" >&2; cat "$work/$v/keystore.log" >&2; exit 1; }
      echo "[loop_latency] $v: secured real loop (governance $governance), ${seconds} s"
      SKYARM_SECURITY="$work/keystore_$v" "$skyarm" launch "$secure_launch" -q --domain "$domain" --out "$work/$v" \
        --set seconds="$seconds" --set profiles="$profiles" --set participant_profile="$participant" \
        --set scenario="$root/deploy/scenarios/paper.yaml" --set config_dir="$root/deploy/config" \
        > "$work/$v/real.log" 2>&1 || { echo "[loop_latency] $v: secured real loop failed:" >&2; tail -20 "$work/$v/real.log" >&2; exit 1; }
      ;;
    *)
      echo "[loop_latency] $v: real loop, ${seconds} s"
      "$skyarm" launch "$root/bench/launch/loop.yaml" -q --domain "$domain" --out "$work/$v" \
        --set seconds="$seconds" --set profiles="$profiles" --set participant_profile="$participant" \
        > "$work/$v/real.log" 2>&1 || { echo "[loop_latency] $v: real loop failed:" >&2; tail -20 "$work/$v/real.log" >&2; exit 1; }
      ;;
  esac
  kill -TERM "$sampler" 2>/dev/null || true
  wait "$sampler" || true
  cp "$work/$v/cpu.json" "$results_dir/loop_latency_${v}_cpu.json"
  grep -h "summary:" "$work/$v/real.log" | grep "^\[plant\]" > "$work/$v/plant_summary.txt" || true
  cp "$work/$v/plant_summary.txt" "$results_dir/loop_latency_${v}_plant_summary.txt"
  case "$v" in secure|secure_all) i=$((i + 1)); continue ;; esac
  echo "[loop_latency] $v: baseline ping-pong ($hops hops), ${seconds} s"
  "$skyarm" launch "$root/bench/launch/pingpong.yaml" -q --domain $((domain + 1)) --out "$work/$v" \
    --set seconds="$seconds" --set hops="$hops" --set profiles="$profiles" --set participant_profile="$participant" \
    > "$work/$v/baseline.log" 2>&1 || { echo "[loop_latency] $v: baseline failed:" >&2; tail -20 "$work/$v/baseline.log" >&2; exit 1; }
  if [ "$i" -eq 0 ]; then
    echo "[loop_latency] $v: baseline ping-pong with thread hand-off ($hops hops), ${seconds} s"
    "$skyarm" launch "$root/bench/launch/pingpong.yaml" -q --domain $((domain + 1)) --out "$work/$v" \
      --set seconds="$seconds" --set hops="$hops" --set profiles="$profiles" --set participant_profile="$participant" \
      --set handoff=true --set result=handoff.json \
      > "$work/$v/handoff.log" 2>&1 || { echo "[loop_latency] $v: hand-off baseline failed:" >&2; tail -20 "$work/$v/handoff.log" >&2; exit 1; }
    cp "$work/$v/handoff.json" "$results_dir/loop_latency_${v}_handoff.json"
  fi
  cp "$work/$v/loop.json" "$results_dir/loop_latency_${v}_real.json"
  cp "$work/$v/baseline.json" "$results_dir/loop_latency_${v}_baseline.json"
  i=$((i + 1))
done
uptime > "$work/load_after.txt"

"$py" - "$results_dir" "$seconds" "$hops" "$variants" "$(cat "$work/load_before.txt")" "$(cat "$work/load_after.txt")" <<'EOF'
import json, os, platform, re, subprocess, sys, time
results, seconds, hops, variants = sys.argv[1], sys.argv[2], sys.argv[3], sys.argv[4].split()
load_before, load_after = sys.argv[5].strip(), sys.argv[6].strip()
SECURE = ("secure", "secure_all")
rows = []
for v in variants:
    summary = open(os.path.join(results, "loop_latency_%s_plant_summary.txt" % v)).read().strip()
    real = None
    real_path = os.path.join(results, "loop_latency_%s_real.json" % v)
    if os.path.exists(real_path):
        real = json.load(open(real_path))
    # The plant's end-of-run summary covers the whole run exactly; the probe's last PlantStatus
    # (up to 0.2 s older) is the fallback (secured runs have no probe).
    m = re.search(r"loop latency n=(\d+) p50=([0-9.]+) ms p99=([0-9.]+) ms max=([0-9.]+) ms", summary)
    if m:
        real = {"count": int(m.group(1)), "p50_s": float(m.group(2)) * 1e-3,
                "p99_s": float(m.group(3)) * 1e-3, "max_s": float(m.group(4)) * 1e-3}
    if real is None:
        sys.exit("loop_latency.sh: variant %s: no plant summary and no probe result" % v)
    base = None
    if v not in SECURE:
        base = json.load(open(os.path.join(results, "loop_latency_%s_baseline.json" % v)))
    handoff_path = os.path.join(results, "loop_latency_%s_handoff.json" % v)
    handoff = json.load(open(handoff_path)) if os.path.exists(handoff_path) else None
    cpu_path = os.path.join(results, "loop_latency_%s_cpu.json" % v)
    cpu = json.load(open(cpu_path)) if os.path.exists(cpu_path) else {}
    rows.append((v, real, base, summary, handoff, cpu))
ms = lambda s: "%.3f" % (s * 1e3)
unsecured = next((r for r in rows if r[0] == "default"), None)
lines = [
    "# Loop latency: distributed SkyArm loop vs bare Fast DDS ping-pong",
    "",
    "Generated by `bench/loop_latency.sh --seconds %s --hops %s --variants \"%s\"` on %s (%s, %d cores). "
    "Load average before: `%s`; after: `%s`."
    % (seconds, hops, " ".join(variants), time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
       platform.platform(), os.cpu_count(), load_before, load_after),
    "",
    "Loop latency = state k published -> command computed from state k received, on the plant's "
    "monotonic clock, at 1 kHz for %s s. *real*: the plant's own measurement (its end-of-run summary, "
    "whole run; plant, reference, observer, PT-AFTSMC controller, each its own process). *baseline*: "
    "bench_loop_pingpong through the same %s hops with the same types, payload sizes, XML profiles "
    "and participant profile, relays answering in the DDS listener (*thread hand-off*: relays latch in "
    "the listener and publish from a loop thread, the components' pattern). *secure*, *secure_all*: the "
    "real loop with every process secured (governance per-topic, resp. encrypt-all; "
    "docs/security.md), compared with the *default* real loop of this run (goal p50 <= 1.5x). "
    "Histogram bins: 1.2 %% (runtime::LatencyHistogram, both sides)." % (seconds, hops),
    "",
    "| transport | system | latency samples | p50 ms | p99 ms | max ms | p50 ratio | p99 ratio | goals |",
    "|---|---|---|---|---|---|---|---|---|",
]
best = None
for v, real, base, _, handoff, _ in rows:
    if base is None:
        if unsecured:
            u = unsecured[1]
            r50 = real["p50_s"] / u["p50_s"] if u["p50_s"] > 0 else float("inf")
            r99 = real["p99_s"] / u["p99_s"] if u["p99_s"] > 0 else float("inf")
            goals = "p50 <= 1.5x unsecured: %s" % ("met" if r50 <= 1.5 else "NOT met")
            lines.append("| default | %s real (vs default real) | %d | %s | %s | %s | %.2f | %.2f | %s |"
                         % (v, real["count"], ms(real["p50_s"]), ms(real["p99_s"]), ms(real["max_s"]), r50, r99, goals))
        else:
            lines.append("| default | %s real | %d | %s | %s | %s | | | (no default variant in this run) |"
                         % (v, real["count"], ms(real["p50_s"]), ms(real["p99_s"]), ms(real["max_s"])))
        continue
    r50 = real["p50_s"] / base["p50_s"] if base["p50_s"] > 0 else float("inf")
    r99 = real["p99_s"] / base["p99_s"] if base["p99_s"] > 0 else float("inf")
    goals = "1.3x / 1.5x: %s / %s" % ("met" if r50 <= 1.3 else "NOT met", "met" if r99 <= 1.5 else "NOT met")
    lines.append("| %s | real | %d | %s | %s | %s | %.2f | %.2f | %s |"
                 % (v, real["count"], ms(real["p50_s"]), ms(real["p99_s"]), ms(real["max_s"]), r50, r99, goals))
    lines.append("| %s | baseline | %d (lost %d) | %s | %s | %s | | | |"
                 % (v, base["count"], base["lost"], ms(base["p50_s"]), ms(base["p99_s"]), ms(base["max_s"])))
    if handoff:
        lines.append("| %s | baseline, thread hand-off | %d (lost %d) | %s | %s | %s | %.2f | %.2f | (vs baseline) |"
                     % (v, handoff["count"], handoff["lost"], ms(handoff["p50_s"]), ms(handoff["p99_s"]),
                        ms(handoff["max_s"]), handoff["p50_s"] / base["p50_s"], handoff["p99_s"] / base["p99_s"]))
    if best is None or real["p50_s"] < best[1]["p50_s"]:
        best = (v, real)
if best:
    lines += ["", "Lowest unsecured real-loop p50: **%s**." % best[0]]
names = ["plant", "reference", "observer", "controller"]
lines += ["", "CPU of each real-loop process, percent of one core (bench/proc_cpu.py, /proc/PID/stat, "
          "after a 3 s settle to the end of the run):", "",
          "| variant | " + " | ".join(names) + " | sum |", "|---|" + "---|" * (len(names) + 1)]
for v, _, _, _, _, cpu in rows:
    vals = [cpu.get(n, {}).get("cpu_percent") for n in names]
    total = sum(x for x in vals if x is not None)
    lines.append("| %s | %s | %.1f |" % (v, " | ".join("%.1f" % x if x is not None else "-" for x in vals), total))
lines += ["", "Plant end-of-run summaries (whole run):", ""]
for v, _, _, summary, _, _ in rows:
    lines.append("- %s: `%s`" % (v, summary or "(no summary line found)"))
lines.append("")
open(os.path.join(results, "loop_latency.md"), "w").write("\n".join(lines))
print("\n".join(lines))
EOF
echo "[loop_latency] wrote $results_dir/loop_latency.md"
