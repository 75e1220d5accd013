#!/usr/bin/python3
"""Plot a latency sweep (`skyarm sweep`, tools/skyarm/sweep.h): residual tracking error after
Tc2 + Tc3 and tracking settling time against the injected one-way delay, one line per
compensation setting; a filled marker where every promise held, an open one where one broke,
an x where the run diverged or gave no result (drawn at the top of the axis).

    plot_sweep.py --csv <out>/sweep.csv --out <out>/sweep.png [--title T] [--band 0.01]

Exit codes: 0 ok, 2 bad input (missing or malformed CSV), 3 no matplotlib.
"""
import argparse
import csv
import math
import sys

try:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError:
    print("plot_sweep.py: matplotlib is not installed (apt-get install python3-matplotlib)", file=sys.stderr)
    sys.exit(3)


def number(text):
    if text in ("", "inf", "nan", "n/a"):
        return math.inf if text == "inf" else None
    return float(text)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--csv", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--title", default="SkyArm latency sweep")
    ap.add_argument("--band", type=float, default=1e-2, help="tracking band (m or rad)")
    a = ap.parse_args()
    try:
        with open(a.csv, newline="") as f:
            rows = list(csv.DictReader(f))
    except OSError as e:
        print(f"plot_sweep.py: {e}", file=sys.stderr)
        return 2
    need = {"delay_ms", "compensation", "residual_after_tc23", "settling_s", "all_held"}
    if not rows or not need <= set(rows[0].keys()):
        print(f"plot_sweep.py: {a.csv}: no rows or missing columns (need {sorted(need)})", file=sys.stderr)
        return 2
    link = rows[0].get("link", "?")
    fig, (ax_r, ax_s) = plt.subplots(1, 2, figsize=(12, 4.6))
    # A 0 ms delay on a log axis: plot it at a quarter of the smallest positive delay.
    positive = sorted({float(r["delay_ms"]) for r in rows if float(r["delay_ms"]) > 0})
    zero_x = positive[0] / 4 if positive else 0.25
    finite_res = [number(r["residual_after_tc23"]) for r in rows]
    finite_res = [v for v in finite_res if v is not None and math.isfinite(v) and v > 0]
    top = max(finite_res + [a.band * 10]) * 10
    for comp, color in (("off", "tab:red"), ("on", "tab:blue")):
        mine = sorted((r for r in rows if r["compensation"] == comp), key=lambda r: float(r["delay_ms"]))
        if not mine:
            continue
        label = "paper's law (compensation off)" if comp == "off" else "latency compensation on"
        xs = [float(r["delay_ms"]) or zero_x for r in mine]
        res = []
        for r in mine:
            v = number(r["residual_after_tc23"])
            res.append(top if v is None or not math.isfinite(v) else max(v, 1e-9))
        ax_r.plot(xs, res, "-", color=color, label=label, alpha=0.7)
        for x, y, r in zip(xs, res, mine):
            v = number(r["residual_after_tc23"])
            if v is None or not math.isfinite(v):
                ax_r.plot([x], [y], "x", color=color, ms=10, mew=2)
            elif r["all_held"] == "yes":
                ax_r.plot([x], [y], "o", color=color, ms=7)
            else:
                ax_r.plot([x], [y], "o", color=color, ms=7, mfc="white")
        st = [(x, number(r["settling_s"])) for x, r in zip(xs, mine)]
        sx = [x for x, s in st if s is not None and math.isfinite(s)]
        sy = [s for x, s in st if s is not None and math.isfinite(s)]
        ax_s.plot(sx, sy, "o-", color=color, label=label)
        for x, s in st:
            if s is None or not math.isfinite(s):
                ax_s.plot([x], [0], "x", color=color, ms=10, mew=2)
    ax_r.axhline(a.band, color="k", ls="--", lw=1, label=f"band {a.band:g}")
    ax_r.set_xscale("log")
    ax_r.set_yscale("log")
    ax_r.set_xlabel(f"injected one-way delay on the {link} link (ms; 0 ms drawn at {zero_x:g})")
    ax_r.set_ylabel("worst max_i |w_i| after Tc2 + Tc3")
    ax_r.set_title("residual tracking error (o held, open: broken, x: diverged / no result)")
    ax_r.grid(True, which="both", alpha=0.3)
    ax_r.legend(fontsize=8)
    ax_s.set_xscale("log")
    ax_s.set_xlabel(f"injected one-way delay on the {link} link (ms)")
    ax_s.set_ylabel("tracking settling time (s)")
    ax_s.set_title("settling time (x at 0: not settled)")
    ax_s.grid(True, which="both", alpha=0.3)
    ax_s.legend(fontsize=8)
    fig.suptitle(a.title)
    fig.tight_layout()
    fig.savefig(a.out, dpi=110)
    return 0


if __name__ == "__main__":
    sys.exit(main())
