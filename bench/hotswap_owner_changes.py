#!/usr/bin/python3
"""Owner changes nobody asked for, in a long hot-swap run (docs/failover.md).

Starts what deploy/launch/hotswap.yaml starts, without the recorder (observer, reference,
FTSMC 30, AFTSMC 20, PT-AFTSMC 10 in shadow mode, the plant; realtime, this host) for
--seconds of sim time, with no kill and no switch request, and counts the plant's owner changes
after the loop's start-up (t > --settle s): in a healthy run every one of them is a failure of
the policy or a starved owner. Prints the changes, the controllers' withheld-command counts and
the load average.

    /usr/bin/python3 bench/hotswap_owner_changes.py --seconds 60 --domain 172
"""
import argparse
import os
import re
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from failover_kills import ROOT, SWITCH, common_args  # noqa: E402

CONTROLLERS = [("ftsmc", 30), ("aftsmc", 20), ("pt-aftsmc", 10)]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seconds", type=float, default=60.0)
    ap.add_argument("--domain", type=int, default=172)
    ap.add_argument("--settle", type=float, default=0.5, help="s of sim time of start-up not counted")
    ap.add_argument("--keep-logs", default="", help="copy the process logs to DIR")
    a = ap.parse_args()
    if a.seconds <= a.settle:
        sys.exit("hotswap_owner_changes: --seconds must be > --settle")
    if not os.path.exists(os.path.join(ROOT, "build", "bin", "plant")):
        sys.exit("hotswap_owner_changes: build/bin/plant missing: build first (scripts/setup.sh)")
    load_before = os.getloadavg()
    procs, logs = {}, {}
    with tempfile.TemporaryDirectory(prefix="skyarm-hotswap-") as tmp:
        def start(name, argv):
            logs[name] = os.path.join(tmp, name + ".log")
            procs[name] = subprocess.Popen(argv, stdout=open(logs[name], "w"), stderr=subprocess.STDOUT,
                                           start_new_session=True)
        plant_cfg = os.path.join(tmp, "plant.yaml")
        with open(plant_cfg, "w") as f:
            f.write(f"plant:\n  min_state_readers: {1 + len(CONTROLLERS)}\n")
        try:
            start("observer", common_args("observer", a.domain))
            start("reference", common_args("reference", a.domain))
            for law, strength in CONTROLLERS:
                start(law, common_args("controller", a.domain) +
                      ["--law", law, "--id", "controller/" + law, "--strength", str(strength)])
            start("plant", common_args("plant", a.domain) + ["--config", plant_cfg, "--duration", str(a.seconds)])
            for name, p in procs.items():
                p.wait(timeout=a.seconds + 90)
        finally:
            for p in procs.values():
                if p.poll() is None:
                    p.kill()
                    p.wait()
        text = {n: open(path, encoding="utf-8", errors="replace").read() for n, path in logs.items()}
        if a.keep_logs:
            import shutil
            shutil.copytree(tmp, a.keep_logs, dirs_exist_ok=True)
    load_after = os.getloadavg()
    changes = [m.groups() for m in SWITCH.finditer(text["plant"])]
    late = [c for c in changes if float(c[2]) > a.settle]
    status = {n: p.returncode for n, p in procs.items()}
    print(f"exit codes {status}; {len(changes)} owner changes in the plant's summary, {len(late)} after "
          f"t = {a.settle} s (no kill, no request in this run)")
    for c in changes:
        print(f"  '{c[0]}' -> '{c[1]}' at t = {c[2]} s ({c[3]}): time {c[4]} ms, gap {c[6]} steps, jump {c[7]}")
    for law, _ in CONTROLLERS:
        m = re.search(r"commands withheld (\d+)", text[law])
        print(f"  {law}: commands withheld {m.group(1) if m else '?'}")
    m = re.search(r"deadline misses: command \(reader\) (\d+)", text["plant"])
    print(f"  plant: command reader deadline misses {m.group(1) if m else '?'}")
    print(f"load average before {load_before[0]:.2f} {load_before[1]:.2f} {load_before[2]:.2f}, "
          f"after {load_after[0]:.2f} {load_after[1]:.2f} {load_after[2]:.2f}")
    if any(status.values()):
        sys.exit(1)


if __name__ == "__main__":
    main()
