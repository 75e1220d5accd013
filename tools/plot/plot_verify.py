#!/usr/bin/python3
"""Plots of a `skyarm verify` report (docs/verification.md), from <dir>/report.json and
<dir>/runs.csv:

    settling_hist.png        settling-time histogram, Tc2 + Tc3 marked
    settling_cdf.png         its cumulative distribution (fraction of runs settled by t)
    envelope_<dim>.png       per varying dimension: each run's residual (worst max_i |w_i|
                             after Tc2 + Tc3) against the dimension, the per-bin maximum and the
                             tracking band. The initial-state coordinates (eta.*, eta_dot.*) are
                             plotted only when nothing else varies (report.json has them all)

Exit 3 when numpy or matplotlib cannot be imported (the caller says so), 2 on bad input.
"""
import argparse
import csv
import json
import math
import os
import sys

try:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np
except ImportError as e:  # pragma: no cover
    print(f"plot_verify.py: {e}", file=sys.stderr)
    sys.exit(3)


def load(dir_):
    with open(os.path.join(dir_, "report.json")) as f:
        report = json.load(f)
    rows = []
    with open(os.path.join(dir_, "runs.csv")) as f:
        for row in csv.DictReader(f):
            rows.append(row)
    return report, rows


def num(text):
    if text in ("", "nan"):
        return math.nan
    return float(text)


def settling_plots(report, dir_):
    s = report["settling"]
    tc23 = report["bounds"]["Tc2_plus_Tc3_s"]
    width = s["histogram"]["bin_width_s"]
    counts = np.array(s["histogram"]["counts"], dtype=float)
    edges = np.arange(len(counts) + 1) * width
    runs = max(1, s["runs"])
    # Show the populated part of the histogram (and the deadline).
    nz = np.nonzero(counts)[0]
    hi = max(tc23 * 1.1, (nz[-1] + 2) * width if len(nz) else tc23 * 1.1)
    title = f"{report['config']['name']}: {s['settled']} of {s['runs']} runs settled " \
            f"({s['settled_by_Tc2_plus_Tc3']} by Tc2+Tc3)"

    fig, ax = plt.subplots(figsize=(7, 4))
    ax.bar(edges[:-1], counts, width=width, align="edge", color="tab:blue", label="runs")
    ax.axvline(tc23, color="tab:red", linestyle="--", label=f"Tc2 + Tc3 = {tc23:g} s")
    ax.set_xlim(0, hi)
    ax.set_xlabel("tracking settling time (s), band %g" % report["bounds"]["tracking_band"])
    ax.set_ylabel("runs")
    ax.set_title(title, fontsize=9)
    if s["not_settled"]:
        ax.text(0.98, 0.95, f"not settled: {s['not_settled']}", transform=ax.transAxes, ha="right", va="top")
    ax.legend()
    fig.tight_layout()
    fig.savefig(os.path.join(dir_, "settling_hist.png"), dpi=110)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(7, 4))
    cdf = np.concatenate([[0.0], np.cumsum(counts)]) / runs
    ax.step(edges, cdf, where="post", color="tab:blue", label="fraction of runs settled")
    ax.axvline(tc23, color="tab:red", linestyle="--", label=f"Tc2 + Tc3 = {tc23:g} s")
    ax.set_xlim(0, hi)
    ax.set_ylim(0, 1.02)
    ax.set_xlabel("t (s)")
    ax.set_ylabel("P(settled by t)")
    ax.set_title(title, fontsize=9)
    ax.legend(loc="lower right")
    fig.tight_layout()
    fig.savefig(os.path.join(dir_, "settling_cdf.png"), dpi=110)
    plt.close(fig)


def envelope_plots(report, rows, dir_):
    band = report["bounds"]["tracking_band"]
    period = report["config"]["control_period_s"]
    envelopes = report["envelope"]
    others = [e for e in envelopes if not e["dimension"].startswith("eta")]
    for env in others or envelopes:
        dim = env["dimension"]
        xs, ys = [], []
        for r in rows:
            if dim in ("delay.state", "delay.command"):
                x = int(r["state_delay_steps" if dim == "delay.state" else "command_delay_steps"]) * period
            else:
                x = num(r[dim])
            if r["pt_verdict"] != "n/a" and r["pt_verdict"] != "not_evaluated":
                y = num(r["pt_worst"])
            else:
                y = num(r["final_tracking_error"])
            if r["diverged"] == "1" or not math.isfinite(y):
                y = math.inf
            xs.append(x)
            ys.append(y)
        xs, ys = np.array(xs), np.array(ys)
        fig, ax = plt.subplots(figsize=(7, 4))
        finite = np.isfinite(ys)
        ax.scatter(xs[finite], np.maximum(ys[finite], 1e-12), s=6, alpha=0.5, label="run")
        if (~finite).any():
            top = max(1.0, np.nanmax(ys[finite]) * 10 if finite.any() else 1.0)
            ax.scatter(xs[~finite], np.full((~finite).sum(), top), marker="x", color="k", s=14,
                       label="diverged")
        centres, maxima = [], []
        for b in env["bins"]:
            if b["runs"] and b["max_residual"] is not None and not isinstance(b["max_residual"], str):
                centres.append(0.5 * (b["lo"] + b["hi"]))
                maxima.append(max(b["max_residual"], 1e-12))
        if centres:
            ax.plot(centres, maxima, "-o", color="tab:orange", markersize=3, label="bin maximum")
        ax.axhline(band, color="tab:red", linestyle="--", label=f"band {band:g}")
        ax.set_yscale("log")
        unit = " (s, as applied)" if dim.startswith("delay.") else ""
        ax.set_xlabel(dim + unit)
        ax.set_ylabel("worst max_i |w_i| after Tc2 + Tc3")
        ax.set_title(f"{report['config']['name']}: residual vs {dim}", fontsize=9)
        ax.legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(os.path.join(dir_, "envelope_" + dim.replace(".", "_") + ".png"), dpi=110)
        plt.close(fig)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--dir", required=True, help="a complete skyarm verify output directory")
    args = ap.parse_args()
    try:
        report, rows = load(args.dir)
    except (OSError, ValueError, KeyError) as e:
        print(f"plot_verify.py: cannot read {args.dir}: {e}", file=sys.stderr)
        return 2
    settling_plots(report, args.dir)
    envelope_plots(report, rows, args.dir)
    return 0


if __name__ == "__main__":
    sys.exit(main())
