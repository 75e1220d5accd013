#!/usr/bin/env python3
"""CPU of the processes of one DDS domain, from /proc/PID/stat (utime + stime).

    proc_cpu.py --domain N --delay S --window W --out FILE.json

Waits S seconds, samples every process whose command line holds `--domain N`, waits W seconds,
samples again and writes {name: percent of one core} for the processes alive at both samples.
A process's name is its executable plus its --role/--law/--id when it has one (bench_loop_pingpong
roles, several controllers). Used by bench/loop_latency.sh next to each run.
"""
import argparse
import json
import os
import sys
import time

HZ = os.sysconf("SC_CLK_TCK")


def processes(domain):
    found = {}
    for pid in os.listdir("/proc"):
        if not pid.isdigit():
            continue
        try:
            args = open("/proc/%s/cmdline" % pid, "rb").read().split(b"\0")
        except OSError:
            continue
        args = [a.decode(errors="replace") for a in args if a]
        if not args or "--domain" not in args:
            continue
        i = args.index("--domain")
        if i + 1 >= len(args) or args[i + 1] != str(domain):
            continue
        exe = os.path.basename(args[0])
        if exe in ("skyarm", "python3", "bash", "sh"):
            continue  # the launcher and scripts around the loop
        name = exe
        for flag in ("--role", "--id", "--law"):
            if flag in args and args.index(flag) + 1 < len(args):
                name += ":" + args[args.index(flag) + 1]
                break
        found[int(pid)] = name
    return found


def cpu_ticks(pid):
    try:
        fields = open("/proc/%d/stat" % pid).read().rsplit(")", 1)[1].split()
    except OSError:
        return None
    return int(fields[11]) + int(fields[12])  # utime, stime (fields 14, 15 of stat)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--domain", type=int, required=True)
    ap.add_argument("--delay", type=float, default=3.0)
    ap.add_argument("--window", type=float, required=True)
    ap.add_argument("--out", required=True)
    a = ap.parse_args()
    if a.window <= 0 or a.delay < 0:
        sys.exit("proc_cpu.py: --window must be > 0 and --delay >= 0")
    time.sleep(a.delay)
    procs = processes(a.domain)
    t0 = time.monotonic()
    start = {pid: cpu_ticks(pid) for pid in procs}
    time.sleep(a.window)
    t1 = time.monotonic()
    result = {}
    for pid, name in procs.items():
        end = cpu_ticks(pid)
        if start[pid] is None or end is None:
            continue
        key = name
        n = 2
        while key in result:
            key = "%s#%d" % (name, n)
            n += 1
        result[key] = round(100.0 * (end - start[pid]) / HZ / (t1 - t0), 1)
    with open(a.out, "w") as f:
        json.dump({"window_s": round(t1 - t0, 2), "cpu_percent_of_one_core": result}, f, indent=1, sort_keys=True)


if __name__ == "__main__":
    main()
