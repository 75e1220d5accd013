#!/usr/bin/python3
"""CPU per process of one SkyArm run, from /proc/PID/stat, for bench/loop_latency.sh.

    proc_cpu.py --domain D --out FILE.json [--names plant,reference,...] [--settle S] [--interval S]

Samples every --interval seconds (default 0.25) the processes whose executable name is one of
--names (default plant,reference,observer,controller) and whose command line has `--domain D`.
A process's CPU is (utime + stime) between its first sample at least --settle seconds (default
3: start-up, authentication handshakes included, is left out) after it was first seen and its
last sample, over that wall time: percent of one core. Runs until SIGTERM/SIGINT, or until
every process it saw has exited; then writes {name: {"cpu_percent", "seconds", "pid"}}.
"""
import argparse
import json
import os
import signal
import sys
import time

TICK = os.sysconf("SC_CLK_TCK")


def cpu_ticks(pid):
    with open("/proc/%d/stat" % pid) as f:
        stat = f.read()
    fields = stat[stat.rindex(")") + 2:].split()
    return int(fields[11]) + int(fields[12])  # utime, stime (fields 14, 15 of stat)


def matching(names, domain):
    found = {}
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            with open("/proc/%s/cmdline" % entry, "rb") as f:
                argv = f.read().split(b"\0")
        except OSError:
            continue
        argv = [a.decode(errors="replace") for a in argv if a]
        if not argv:
            continue
        name = os.path.basename(argv[0])
        if name not in names:
            continue
        if any(argv[i] == "--domain" and argv[i + 1] == str(domain) for i in range(len(argv) - 1)):
            found[int(entry)] = name
    return found


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--domain", type=int, required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--names", default="plant,reference,observer,controller")
    ap.add_argument("--settle", type=float, default=3.0)
    ap.add_argument("--interval", type=float, default=0.25)
    a = ap.parse_args()
    if a.interval <= 0 or a.settle < 0:
        sys.exit("proc_cpu.py: --interval must be > 0 and --settle >= 0")
    names = set(n for n in a.names.split(",") if n)
    stop = []
    signal.signal(signal.SIGTERM, lambda *_: stop.append(1))
    signal.signal(signal.SIGINT, lambda *_: stop.append(1))
    seen = {}  # pid -> {"name", "first_seen", "start": (t, ticks) or None, "last": (t, ticks)}
    while not stop:
        now = time.monotonic()
        for pid, name in matching(names, a.domain).items():
            p = seen.setdefault(pid, {"name": name, "first_seen": now, "start": None, "last": None})
            try:
                ticks = cpu_ticks(pid)
            except (OSError, ValueError, IndexError):
                continue
            if p["start"] is None and now - p["first_seen"] >= a.settle:
                p["start"] = (now, ticks)
            p["last"] = (now, ticks)
        alive = [pid for pid in seen if os.path.exists("/proc/%d" % pid)]
        if seen and not alive:
            break
        time.sleep(a.interval)
    result = {}
    for pid, p in seen.items():
        if p["start"] is None or p["last"][0] <= p["start"][0]:
            continue
        dt = p["last"][0] - p["start"][0]
        pct = 100.0 * (p["last"][1] - p["start"][1]) / TICK / dt
        key = p["name"] if p["name"] not in result else "%s_%d" % (p["name"], pid)
        result[key] = {"cpu_percent": round(pct, 2), "seconds": round(dt, 2), "pid": pid}
    with open(a.out, "w") as f:
        json.dump(result, f, indent=1, sort_keys=True)


if __name__ == "__main__":
    main()
