#!/usr/bin/python3
"""Failover under SIGKILL, counted (docs/failover.md, README "Hot swap and failover").

Each run starts observer, reference, two controllers and the plant (realtime, paper scenario,
this host), kills the owner with SIGKILL after --kill-at s of the loop, lets the plant finish
and reads its summary: the owner change after the kill (failover time, gap, applied jump,
unblended jump, the plant's bound) and the run's p99 step change. Two cases:

  other  FTSMC (strength 30, killed) -> PT-AFTSMC (20): another law, after the confirmation time
  same   PT-AFTSMC pt-a (30, killed) -> PT-AFTSMC pt-b (20): hot standby, at the deadline

    /usr/bin/python3 bench/failover_kills.py --runs 20 --cases other,same --domain 170 \
        --out bench/results/failover

A run counts as failed over when the plant's last owner change away from the killed controller
(it never comes back) goes to the standby and is a failover (no request). Prints one line per run and a summary; writes <out>/failover_kills.json.
"""
import argparse
import json
import os
import re
import shutil
import signal
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

CASES = {
    "other": [("ftsmc", "ftsmc", 30, True), ("pt-aftsmc", "pt-aftsmc", 20, False)],
    "same": [("pt-a", "pt-aftsmc", 30, True), ("pt-b", "pt-aftsmc", 20, False)],
}

SWITCH = re.compile(r"switch \d+ '([^']*)' -> '([^']*)' at t = ([0-9.]+) s \((failover|request \d+)\): "
                    r"time ([0-9.-]+) ms, gap ([0-9.]+) ms \((\d+) steps\), jump ([0-9.eE+-]+) "
                    r"\(unblended ([0-9.eE+-]+), bound ([0-9.eE+-]+)\)")
STEP = re.compile(r"command step change p50 ([0-9.eE+-]+) p99 ([0-9.eE+-]+)")


def common_args(binary, domain):
    return [os.path.join(ROOT, "build", "bin", binary), "--mode", "realtime", "--domain", str(domain),
            "--profiles", os.path.join(ROOT, "deploy/qos/skyarm_profiles.xml"),
            "--scenario", os.path.join(ROOT, "deploy/scenarios/paper.yaml"),
            "--startup-timeout", "20", "--log-level", "info"]


def wait_for(path, text, timeout):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        try:
            with open(path, encoding="utf-8", errors="replace") as f:
                if text in f.read():
                    return True
        except FileNotFoundError:
            pass
        time.sleep(0.02)
    return False


def one_run(case, domain, kill_at, duration, tmp, blend_time):
    procs = {}
    logs = {}

    def start(name, argv):
        logs[name] = os.path.join(tmp, name + ".log")
        procs[name] = subprocess.Popen(argv, stdout=open(logs[name], "w"), stderr=subprocess.STDOUT,
                                       start_new_session=True)

    plant_cfg = os.path.join(tmp, "plant.yaml")
    with open(plant_cfg, "w") as f:
        f.write("plant:\n  min_state_readers: 3\n")
        if blend_time is not None:
            f.write(f"hotswap:\n  blend_time: {blend_time}\n")
    try:
        start("observer", common_args("observer", domain))
        start("reference", common_args("reference", domain))
        victim = None
        for name, law, strength, killed in CASES[case]:
            extra = ["--law", law, "--id", "controller/" + name, "--strength", str(strength)]
            if killed:
                extra.append("--no-shared-memory")  # a killed process must not hold shared-memory locks
                victim = name
            start(name, common_args("controller", domain) + extra)
        start("plant", common_args("plant", domain) + ["--config", plant_cfg, "--duration", str(duration)])
        if not wait_for(logs["plant"], "loop closed", 40):
            return {"error": "the loop did not close"}
        time.sleep(kill_at)
        procs[victim].send_signal(signal.SIGKILL)
        t_kill_wall = time.monotonic()
        for name, p in procs.items():
            if name == victim:
                p.wait()
                continue
            try:
                p.wait(timeout=duration + 30)
            except subprocess.TimeoutExpired:
                return {"error": name + " did not exit"}
        with open(logs["plant"], encoding="utf-8", errors="replace") as f:
            text = f.read()
        changes = [m.groups() for m in SWITCH.finditer(text)]
        step = STEP.search(text)
        standby = "controller/" + CASES[case][1][0]
        # The killed controller never comes back: the last change away from it is the failover.
        away = [c for c in changes if c[0] == "controller/" + victim]
        if not away:
            return {"error": "no owner change away from the killed controller", "changes": changes}
        c = away[-1]
        return {
            "to": c[1], "failed_over": c[1] == standby and c[3] == "failover",
            "t": float(c[2]), "time_ms": float(c[4]), "gap_ms": float(c[5]), "gap_steps": int(c[6]),
            "jump": float(c[7]), "unblended": float(c[8]), "bound": float(c[9]),
            "step_p50": float(step.group(1)) if step else None, "step_p99": float(step.group(2)) if step else None,
            "owner_changes": len(changes),
        }
    finally:
        for p in procs.values():
            if p.poll() is None:
                p.kill()
                p.wait()


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--runs", type=int, default=20)
    ap.add_argument("--cases", default="other,same")
    ap.add_argument("--domain", type=int, default=170)
    ap.add_argument("--kill-at", type=float, default=1.5, help="s after the loop closed")
    ap.add_argument("--duration", type=float, default=3.5, help="plant duration, s of sim time")
    ap.add_argument("--out", default=os.path.join(ROOT, "bench/results/failover"))
    ap.add_argument("--blend-time", type=float, default=None,
                    help="s, the plant's hotswap.blend_time (default: the plant's own, as in deploy/config/plant.yaml)")
    ap.add_argument("--keep-logs", default="", help="copy each run's process logs to DIR/<case>-<run>/")
    a = ap.parse_args()
    cases = [c for c in a.cases.split(",") if c]
    for c in cases:
        if c not in CASES:
            sys.exit(f"failover_kills: unknown case '{c}' (known: {', '.join(CASES)})")
    if a.runs < 1:
        sys.exit("failover_kills: --runs must be >= 1")
    if not os.path.exists(os.path.join(ROOT, "build", "bin", "plant")):
        sys.exit("failover_kills: build/bin/plant missing: build first (scripts/setup.sh)")
    load_before = os.getloadavg()
    report = {"load_before": load_before, "runs": a.runs, "blend_time": a.blend_time, "cases": {}}
    for case in cases:
        results = []
        for i in range(a.runs):
            with tempfile.TemporaryDirectory(prefix="skyarm-failover-") as tmp:
                r = one_run(case, a.domain, a.kill_at, a.duration, tmp, a.blend_time)
                if a.keep_logs:
                    shutil.copytree(tmp, os.path.join(a.keep_logs, f"{case}-{i + 1}"), dirs_exist_ok=True)
            r["load"] = os.getloadavg()[0]
            results.append(r)
            if "error" in r:
                print(f"{case} run {i + 1}: ERROR {r['error']} {r.get('changes', '')}", flush=True)
            else:
                print(f"{case} run {i + 1}: -> {r['to']} time {r['time_ms']:.2f} ms gap {r['gap_steps']} steps, "
                      f"jump {r['jump']:.4g} (unblended {r['unblended']:.4g}, bound {r['bound']:.4g}; "
                      f"step p99 {r['step_p99']:.4g}: {r['jump'] / r['step_p99']:.2f}x), "
                      f"load {r['load']:.2f}", flush=True)
        ok = [r for r in results if r.get("failed_over")]
        summary = {"failed_over": len(ok), "of": len(results)}
        if ok:
            times = [r["time_ms"] for r in ok]
            ratios = [r["jump"] / r["step_p99"] for r in ok if r["step_p99"]]
            summary.update({
                "time_ms_min": min(times), "time_ms_median": statistics.median(times), "time_ms_max": max(times),
                "jump_max": max(r["jump"] for r in ok), "unblended_median": statistics.median(r["unblended"] for r in ok),
                "jump_over_p99_median": statistics.median(ratios) if ratios else None,
                "jump_over_p99_max": max(ratios) if ratios else None,
                "within_bound": sum(1 for r in ok if r["jump"] <= r["bound"] * (1 + 1e-6) + 1e-9),
            })
        report["cases"][case] = {"summary": summary, "results": results}
        print(f"{case}: failed over in {summary['failed_over']} of {summary['of']} SIGKILLs; " +
              (f"time {summary['time_ms_min']:.2f} / {summary['time_ms_median']:.2f} / {summary['time_ms_max']:.2f} ms "
               f"(min/median/max), applied jump / run's p99 step change median {summary['jump_over_p99_median']:.2f}x, "
               f"max {summary['jump_over_p99_max']:.2f}x, within the bound {summary['within_bound']}/{len(ok)}"
               if ok else ""), flush=True)
    report["load_after"] = os.getloadavg()
    os.makedirs(a.out, exist_ok=True)
    with open(os.path.join(a.out, "failover_kills.json"), "w") as f:
        json.dump(report, f, indent=1)
    print(f"load average before {load_before[0]:.2f}, after {report['load_after'][0]:.2f}; "
          f"written {os.path.join(a.out, 'failover_kills.json')}")


if __name__ == "__main__":
    main()
