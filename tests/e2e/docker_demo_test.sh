#!/usr/bin/env bash
# The compose demo on a real Docker engine (CTest docker_demo_e2e, label docker):
#
#   docker_demo_test.sh SOURCE_DIR BUILD_DIR DOMAIN
#
# Builds the image from runtime-base and BUILD_DIR's executables (docker/Dockerfile.prebuilt),
# runs the compose demo with the monitor for 25 s of plant time, stops the active controller
# 10 s after the loop closed (`docker stop` of its container) and checks, from the recordings
# volume and the services' logs:
#   - every service exited 0, the plant ran every step (25 s: the standby re-arms the promise at
#     the takeover, due by t0 + Tc2 + Tc3 = 20 s, and the monitor checks it after that);
#   - the standby owning the command stream at the end, by a failover, and every owner
#     change's applied command step within the blend's bound;
#   - the monitor: the observer's promise held, the standby's promise (re-armed at the
#     takeover) tracked and not lost (within the operational tolerance), unless the plant's own
#     timer was stalled by the host for more than a deadline and the monitor names the host as
#     the cause (printed then);
#   - the logger recorded an MCAP into the volume, and `skyarm info` reads it.
# What depends on spare CPU (owner changes before the stop, lost samples, the paper-band
# verdict of every control promise) is printed, not asserted: bench/docker_vs_native.sh
# measures it, docker/README.md reports it.
#   - the kernel netem override: where this kernel lacks sch_netem, the demo stops at start
#     with the router's message (and runs where it has it).
# Exit 77 (CTest SKIP_RETURN_CODE) with the reason when no Docker engine answers or can be
# started here. A dockerd this test started is stopped at the end; the compose project, its
# volume and the test image are removed, also on failure.
set -uo pipefail
if [ $# -ne 3 ]; then echo "usage: docker_demo_test.sh SOURCE_DIR BUILD_DIR DOMAIN" >&2; exit 2; fi
source_dir="$(cd "$1" && pwd)" build_dir="$(cd "$2" && pwd)" domain="$3"
# DOMAIN auto: the tests' allocation (tests/common/test_domain.h): the first id in [1, 232] whose
# lock file no other live process holds, from a pid-derived start; held until this shell exits.
if [ "$domain" = auto ]; then
  mkdir -p /tmp/skyarm-test-domains
  for i in $(seq 0 231); do
    candidate=$(( 1 + ($$ + i) % 232 ))
    exec {domain_fd}>>"/tmp/skyarm-test-domains/$candidate.lock"
    if flock -n "$domain_fd"; then domain=$candidate; break; fi
    exec {domain_fd}>&-
  done
  [ "$domain" != auto ] || { echo "FAIL: no free DDS test domain"; exit 1; }
fi
# shellcheck source=scripts/docker-lib.sh
source "$source_dir/scripts/docker-lib.sh"

export SKYARM_IMAGE="skyarm-test:$$"
project="skyarm-test-$$"
work="$(mktemp -d /tmp/skyarm-docker-test.XXXXXX)"
cleanup() {
  docker-compose -f "$source_dir/docker/docker-compose.yml" -p "$project" --profile monitor \
    down -v --remove-orphans >/dev/null 2>&1 || true
  docker image rm "$SKYARM_IMAGE" >/dev/null 2>&1 || true
  skyarm_docker_engine_stop
  rm -rf "$work"
}
trap cleanup EXIT

# Bad usage is refused before anything is installed, started or built (no engine needed).
for bad in "--duration abc" "--domain 999" "--netem delay=1ms --tc-netem delay1ms" "--no-such-flag"; do
  # shellcheck disable=SC2086 # a list of arguments
  "$source_dir/scripts/docker-demo.sh" $bad > "$work/usage.log" 2>&1
  rc=$?
  if [ $rc -ne 2 ] || ! grep -q "^docker-demo: " "$work/usage.log"; then
    echo "FAIL scripts/docker-demo.sh $bad: exit $rc, expected 2 with a docker-demo: message"
    cat "$work/usage.log"; exit 1
  fi
done
echo "ok   bad usage of scripts/docker-demo.sh exits 2 naming what was wrong"

if ! command -v docker-compose >/dev/null 2>&1; then
  echo "SKIPPED: docker-compose is not installed (apt-get install docker-compose)"
  exit 77
fi
if ! skyarm_docker_engine; then
  echo "SKIPPED: no Docker engine answers here and none could be started (see above)"
  exit 77
fi

"$source_dir/scripts/docker-demo.sh" --prebuilt "$build_dir" --project "$project" --domain "$domain" \
  --duration 25 --stop-controller-after 10 --out "$work/out"
rc=$?
if [ $rc -ne 0 ]; then
  echo "FAIL: scripts/docker-demo.sh exited $rc; the services' logs:"
  tail -60 "$work/out/compose.log" 2>/dev/null
  exit 1
fi

/usr/bin/python3 - "$work/out" "$build_dir" <<'EOF'
import json, os, re, subprocess, sys

out, build = sys.argv[1], sys.argv[2]
failures = []
def check(ok, what):
    print(("ok   " if ok else "FAIL ") + what)
    if not ok:
        failures.append(what)

log = open(os.path.join(out, "compose.log"), errors="replace").read()
plant = [l for l in log.splitlines() if l.startswith("plant") and "summary: steps" in l]
check(len(plant) == 1, "the plant logged its end-of-run summary")
line = plant[0] if plant else ""
m = re.search(r"steps (\d+) \(t = ([0-9.]+) s\)", line)
check(m is not None and int(m.group(1)) == 25000, "the plant ran 25000 steps (%s)" % (m.group(1) if m else "?"))
# The switches: from, to, t, cause, applied jump, unblended jump, bound.
sw = re.findall(r"switch \d+ '([^']*)' -> '([^']*)' at t = ([0-9.]+) s \((\w+)\): time [0-9.]+ ms, gap [0-9.]+ ms "
                r"\(\d+ steps\), jump ([0-9.e+-]+) \(unblended ([0-9.e+-]+), bound ([0-9.e+-]+)\)", line)
m = re.search(r"owner changes (\d+)", line)
print("     owner changes: %s (0 expected before the stop only on a host with CPU to spare: docker/README.md)"
      % (m.group(1) if m else "?"))
# After the stop the standby must own the stream: by a failover then, or already (a stalled
# primary is demoted below it, docs/failover.md).
print("     owner changes from t = 9 s: %s" % [x[:4] for x in sw if float(x[2]) >= 9.0][:4])
check(bool(sw) and sw[-1][1] == "controller/standby" and sw[-1][3] == "failover",
      "the standby owns the command stream at the end, by a failover (last change %s)" % (str(sw[-1][:4]) if sw else "none",))
check(all(float(x[4]) <= float(x[6]) * (1 + 1e-6) + 1e-9 for x in sw),
      "every owner change's applied command step stays within the blend's bound (%d changes)" % len(sw))
m = re.search(r"loop latency ([^;]*)", line)
print("     loop latency: %s" % (m.group(1) if m else "?"))

rec = os.path.join(out, "run")
summary = json.load(open(os.path.join(rec, "summary.json")))
recording = summary.get("distributed", {}).get("recording", {})
mcap = os.path.join(rec, os.path.basename(recording.get("mcap", "") or "none"))
check(os.path.isfile(mcap) and recording.get("messages_written", 0) > 0,
      "the logger recorded an MCAP into the volume (%s, %s messages)" % (mcap, recording.get("messages_written")))
info = subprocess.run([os.path.join(build, "bin", "skyarm"), "info", mcap], capture_output=True, text=True)
check(info.returncode == 0, "skyarm info reads it (exit %d%s)"
      % (info.returncode, "" if info.returncode == 0 else ": " + info.stderr.strip()[-200:]))
print("     logger: %s received, %s lost (0 lost expected only with CPU to spare)"
      % (recording.get("received"), recording.get("lost")))

report = json.load(open(os.path.join(out, "monitor_report.json")))
promises = report.get("promises", [])
obs = [p for p in promises if p.get("kind") == "observer"]
check(bool(obs) and obs[-1].get("verdict") == "held", "the monitor: the observer's promise held (%s)"
      % (obs[-1].get("verdict") if obs else "none"))
standby = [p for p in promises if p.get("subject") == "controller/standby" and not p.get("superseded")]
check(bool(standby), "the monitor: the standby's promise, re-armed at the takeover, is tracked")
if standby:
    # The paper's band is a timing verdict (printed); within the operational tolerance is what a
    # loaded 2-core host still keeps.
    p = standby[-1]
    # Unless the host stopped the plant itself for longer than a command deadline (its own
    # FIFO timer late by more than 5 ms: seen once, 24.6 ms, on this shared VM) and the monitor
    # names the host as the cause: then the loss is the host's, told truthfully, and printed.
    m = re.search(r"timer lateness n=\d+ p50=[0-9.]+ ms p99=[0-9.]+ ms max=([0-9.]+) ms", line)
    timer_max_ms = float(m.group(1)) if m else 0.0
    what = "the standby's promise (paper band %s, level %s, cause %s; the plant's timer late by %.1f ms at most)" % (
        p.get("verdict"), p.get("level"), p.get("cause"), timer_max_ms)
    if p.get("level") == "lost" and p.get("cause") == "host_timing" and timer_max_ms > 5.0:
        print("     the monitor: %s: lost on a host stall, not asserted (docker/README.md)" % what)
    else:
        check(p.get("level") != "lost", "the monitor: %s is not lost" % what)
print("     monitor: all held (paper band) %s" % report.get("all_held"))
sys.exit(1 if failures else 0)
EOF
[ $? -eq 0 ] || exit 1

# The kernel netem variant: where this kernel has no sch_netem, the router must refuse at start
# (exit 1, saying so) and the demo stop, instead of running without the delay.
probe_ns="skyarm-netem-probe-$$"
if ! ip netns add "$probe_ns" 2>/dev/null; then
  echo "ok   (the tc netem variant not checked: probing the kernel for sch_netem needs root)"
  exit 0
fi
has_netem=0
ip netns exec "$probe_ns" tc qdisc add dev lo root netem delay 1ms 2>/dev/null && has_netem=1
ip netns del "$probe_ns"
"$source_dir/scripts/docker-demo.sh" --prebuilt "$build_dir" --project "$project" --domain "$domain" \
  --duration 2 --no-monitor --tc-netem "delay 5ms" --out "$work/tc" > "$work/tc.log" 2>&1
rc=$?
if [ $has_netem = 1 ]; then
  if [ $rc -eq 0 ]; then echo "ok   the tc netem variant ran (this kernel has sch_netem)"
  else echo "FAIL the tc netem variant exited $rc on a kernel with sch_netem"; tail -20 "$work/tc.log"; exit 1; fi
elif [ $rc -ne 0 ] && grep -q "needs the kernel's netem qdisc" "$work/tc.log"; then
  echo "ok   without sch_netem the tc variant stops at start, saying so (exit $rc)"
else
  echo "FAIL without sch_netem the tc variant exited $rc without the router's refusal:"
  tail -20 "$work/tc.log"
  exit 1
fi
