#!/usr/bin/python3
"""Figures of a `skyarm sim` run, matching the paper's Figures 2-5.

Reads <dir>/<law>.csv (columns: common/sim/output.h) and writes into <dir>:
  fig2_disturbance.png   true total disturbance delta vs the observer's delta_hat, 8 coordinates
  fig3_position.png      x, y, z: reference and each controller
  fig4_attitude.png      phi, theta, psi: reference and each controller
  fig5_joints.png        q1, q2: reference and each controller
  tracking_error.png     |w_i| per coordinate (log scale), each controller, with t0+Tc2+Tc3 and the
                         tracking band marked
  observer_error.png     ||delta - delta_hat|| and ||S|| (log scale, one panel each), with t0+Tc1 and
                         the observer band marked

Every axis has its unit, every figure one shared legend, and the bands the verdicts use
(docs/metrics.md) are drawn: --tracking-band / --observer-band, else the scenario's metrics
from <dir>/summary.json, else 1e-2.

Run with /usr/bin/python3 (Debian's python3-matplotlib). Exit codes: 0 ok, 2 bad input
(missing CSV, bad column), 3 matplotlib or numpy missing.
"""
import argparse
import csv
import json
import os
import sys

try:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np
except ImportError as exc:  # pragma: no cover - environment check
    sys.stderr.write("plot_run.py: %s (install python3-matplotlib python3-numpy)\n" % exc)
    sys.exit(3)

COORDS = ["x", "y", "z", "phi", "theta", "psi", "q1", "q2"]
UNITS = {"x": "m", "y": "m", "z": "m", "phi": "rad", "theta": "rad", "psi": "rad",
         "q1": "rad", "q2": "rad"}
STYLES = {"ftsmc": ("tab:blue", "-."), "aftsmc": ("tab:green", "--"),
          "pt-aftsmc": ("tab:red", "-")}
# The disturbance acts in generalized-acceleration units (docs/metrics.md).
DUNITS = {c: ("m/s²" if UNITS[c] == "m" else "rad/s²") for c in UNITS}
MAX_POINTS = 5000
LABELS = {"ftsmc": "FTSMC", "aftsmc": "AFTSMC", "pt-aftsmc": "PT-AFTSMC"}


def load(path):
    """Returns {column: numpy array}."""
    if not os.path.isfile(path):
        raise FileNotFoundError("missing CSV: %s" % path)
    with open(path, newline="") as f:
        header = next(csv.reader(f))
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    if data.shape[1] != len(header):
        raise ValueError("%s: %d columns in the header, %d in the data"
                         % (path, len(header), data.shape[1]))
    # Plot at most ~MAX_POINTS samples per curve (keeps rendering fast; the CSV keeps all).
    stride = max(1, int(np.ceil(data.shape[0] / MAX_POINTS)))
    if stride > 1:
        keep = np.r_[np.arange(0, data.shape[0], stride), data.shape[0] - 1]
        data = data[np.unique(keep)]
    return {name: data[:, i] for i, name in enumerate(header)}


def column(run, name, path):
    if name not in run:
        raise KeyError("%s: no column '%s'" % (path, name))
    return run[name]


def shared_legend(fig, ax):
    """One legend for every panel of the figure, above them (the panels share their curves)."""
    handles, labels = ax.get_legend_handles_labels()
    fig.legend(handles, labels, loc="upper center", bbox_to_anchor=(0.5, 0.965),
               ncol=min(len(labels), 5), fontsize=8, frameon=False)


def bands(args):
    """(tracking, observer) bands: the flags, else <dir>/summary.json's scenario, else 1e-2."""
    tracking, observer = 1e-2, 1e-2
    path = os.path.join(args.dir, "summary.json")
    if os.path.isfile(path):
        try:
            with open(path) as f:
                metrics = json.load(f).get("scenario", {}).get("metrics", {})
            tracking = float(metrics.get("tracking_band", tracking))
            observer = float(metrics.get("observer_band", observer))
        except (OSError, ValueError, AttributeError, TypeError):
            pass
    if args.tracking_band is not None:
        tracking = args.tracking_band
    if args.observer_band is not None:
        observer = args.observer_band
    return tracking, observer


def tracking_figure(runs, coords, filename, title, out_dir):
    fig, axes = plt.subplots(len(coords), 1, figsize=(9, 2.6 * len(coords)), sharex=True)
    axes = np.atleast_1d(axes)
    first = next(iter(runs.values()))
    for ax, c in zip(axes, coords):
        ax.plot(first["t"], first["eta_d_" + c], color="black", lw=1.2, label="reference")
        for law, run in runs.items():
            color, ls = STYLES.get(law, ("gray", ":"))
            ax.plot(run["t"], run["eta_" + c], color=color, ls=ls, lw=1.1,
                    label=LABELS.get(law, law))
        ax.set_ylabel("%s [%s]" % (c, UNITS[c]))
        ax.grid(True, alpha=0.3)
    shared_legend(fig, axes[0])
    fig.suptitle(title)
    axes[-1].set_xlabel("t [s]")
    fig.tight_layout(rect=(0, 0, 1, 0.93))
    fig.savefig(os.path.join(out_dir, filename), dpi=120)
    plt.close(fig)


def main():
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--dir", required=True, help="directory with <law>.csv; figures go here")
    parser.add_argument("--laws", nargs="+", required=True, choices=list(STYLES))
    parser.add_argument("--tc1", type=float, required=True, help="observer deadline t0 + Tc1, s")
    parser.add_argument("--tc23", type=float, required=True,
                        help="PT-AFTSMC deadline t0 + Tc2 + Tc3, s")
    parser.add_argument("--title", default="", help="scenario name for the titles")
    parser.add_argument("--tracking-band", type=float, default=None,
                        help="band on |w_i| drawn in tracking_error.png (default: summary.json, else 1e-2)")
    parser.add_argument("--observer-band", type=float, default=None,
                        help="band on ||delta - delta_hat|| and ||S|| (default: summary.json, else 1e-2)")
    args = parser.parse_args()
    tracking_band, observer_band = bands(args)

    runs = {}
    try:
        for law in args.laws:
            path = os.path.join(args.dir, law + ".csv")
            run = load(path)
            for name in ["t"] + ["%s_%s" % (p, c) for p in ("eta", "eta_d", "delta", "delta_hat", "S")
                                 for c in COORDS]:
                column(run, name, path)
            runs[law] = run
    except (OSError, ValueError, KeyError) as exc:
        sys.stderr.write("plot_run.py: %s\n" % exc)
        return 2

    prefix = (args.title + ": ") if args.title else ""

    # Figure 2: disturbance and its estimate. The observer runs the same way under every law;
    # show the run of the last law given (PT-AFTSMC when all run).
    law = args.laws[-1]
    run = runs[law]
    fig, axes = plt.subplots(4, 2, figsize=(11, 9), sharex=True)
    for ax, c in zip(axes.flat, COORDS):
        ax.plot(run["t"], run["delta_" + c], color="black", lw=1.2, label="delta (true)")
        ax.plot(run["t"], run["delta_hat_" + c], color="tab:red", ls="--", lw=1.1,
                label="delta_hat")
        ax.axvline(args.tc1, color="gray", ls=":", lw=1, label="t0 + Tc1")
        ax.set_ylabel("delta_%s [%s]" % (c, DUNITS[c]))
        ax.grid(True, alpha=0.3)
    for ax in axes[-1]:
        ax.set_xlabel("t [s]")
    fig.suptitle("%sdisturbance and observer estimate (%s run)" % (prefix, LABELS.get(law, law)))
    shared_legend(fig, axes[0, 0])
    fig.tight_layout(rect=(0, 0, 1, 0.93))
    fig.savefig(os.path.join(args.dir, "fig2_disturbance.png"), dpi=120)
    plt.close(fig)

    tracking_figure(runs, ["x", "y", "z"], "fig3_position.png", prefix + "position tracking",
                    args.dir)
    tracking_figure(runs, ["phi", "theta", "psi"], "fig4_attitude.png",
                    prefix + "attitude tracking", args.dir)
    tracking_figure(runs, ["q1", "q2"], "fig5_joints.png", prefix + "joint tracking", args.dir)

    # Tracking errors, log scale, with the PT-AFTSMC deadline.
    fig, axes = plt.subplots(4, 2, figsize=(11, 9), sharex=True)
    for ax, c in zip(axes.flat, COORDS):
        for law, run in runs.items():
            color, ls = STYLES.get(law, ("gray", ":"))
            w = np.abs(run["eta_" + c] - run["eta_d_" + c])
            ax.semilogy(run["t"], np.maximum(w, 1e-12), color=color, ls=ls, lw=1,
                        label=LABELS.get(law, law))
        ax.axvline(args.tc23, color="black", ls=":", lw=1, label="t0 + Tc2 + Tc3 = %g s" % args.tc23)
        ax.axhline(tracking_band, color="tab:purple", ls="--", lw=0.9, label="band %g" % tracking_band)
        ax.set_ylabel("|w_%s| [%s]" % (c, UNITS[c]))
        ax.grid(True, alpha=0.3, which="both")
    for ax in axes[-1]:
        ax.set_xlabel("t [s]")
    fig.suptitle("%stracking error |eta - eta_d|" % prefix)
    shared_legend(fig, axes[0, 0])
    fig.tight_layout(rect=(0, 0, 1, 0.93))
    fig.savefig(os.path.join(args.dir, "tracking_error.png"), dpi=120)
    plt.close(fig)

    # Observer error norms: ||delta - delta_hat|| and the observer's own residual ||S||, one
    # panel each (same colours per law), with the band the verdicts use.
    fig, axes = plt.subplots(2, 1, figsize=(9, 6.5), sharex=True)
    for law, run in runs.items():
        color, ls = STYLES.get(law, ("gray", ":"))
        err = np.sqrt(sum((run["delta_" + c] - run["delta_hat_" + c]) ** 2 for c in COORDS))
        s_norm = np.sqrt(sum(run["S_" + c] ** 2 for c in COORDS))
        axes[0].semilogy(run["t"], np.maximum(err, 1e-12), color=color, ls=ls, lw=1,
                         label=LABELS.get(law, law))
        axes[1].semilogy(run["t"], np.maximum(s_norm, 1e-12), color=color, ls=ls, lw=1,
                         label=LABELS.get(law, law))
    for ax, name in zip(axes, ("||delta - delta_hat||", "||S||")):
        ax.axvline(args.tc1, color="black", ls=":", lw=1, label="t0 + Tc1 = %g s" % args.tc1)
        ax.axhline(observer_band, color="tab:purple", ls="--", lw=0.9, label="band %g" % observer_band)
        ax.set_ylabel("%s [m/s², rad/s²]" % name)
        ax.grid(True, alpha=0.3, which="both")
    axes[-1].set_xlabel("t [s]")
    fig.suptitle("%sobserver error and residual" % prefix)
    shared_legend(fig, axes[0])
    fig.tight_layout(rect=(0, 0, 1, 0.93))
    fig.savefig(os.path.join(args.dir, "observer_error.png"), dpi=120)
    plt.close(fig)
    return 0


if __name__ == "__main__":
    sys.exit(main())
