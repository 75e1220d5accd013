#!/usr/bin/python3
"""Figures of a `skyarm sim` run, matching the paper's Figures 2-5.

Reads <dir>/<law>.csv (columns: common/sim/output.h) and writes into <dir>:
  fig2_disturbance.png   true total disturbance delta vs the observer's delta_hat, 8 coordinates
  fig3_position.png      x, y, z: reference and each controller
  fig4_attitude.png      phi, theta, psi: reference and each controller
  fig5_joints.png        q1, q2: reference and each controller
  tracking_error.png     |w_i| per coordinate (log scale), each controller, with t0+Tc2+Tc3 marked
  observer_error.png     ||delta - delta_hat|| and ||S|| (log scale), with t0+Tc1 marked

Run with /usr/bin/python3 (Debian's python3-matplotlib). Exit codes: 0 ok, 2 bad input
(missing CSV, bad column), 3 matplotlib or numpy missing.
"""
import argparse
import csv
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
    axes[0].legend(loc="best", fontsize=8)
    axes[0].set_title(title)
    axes[-1].set_xlabel("t [s]")
    fig.tight_layout()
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
    args = parser.parse_args()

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
        ax.axvline(args.tc1, color="gray", ls=":", lw=1)
        ax.set_ylabel(c)
        ax.grid(True, alpha=0.3)
    axes[0, 0].legend(loc="best", fontsize=8)
    for ax in axes[-1]:
        ax.set_xlabel("t [s]")
    fig.suptitle("%sdisturbance and observer estimate (%s run; dotted: t0 + Tc1)"
                 % (prefix, LABELS.get(law, law)))
    fig.tight_layout()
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
        ax.axvline(args.tc23, color="black", ls=":", lw=1)
        ax.set_ylabel("|w_%s|" % c)
        ax.grid(True, alpha=0.3, which="both")
    axes[0, 0].legend(loc="best", fontsize=8)
    for ax in axes[-1]:
        ax.set_xlabel("t [s]")
    fig.suptitle("%stracking error |eta - eta_d| (dotted: t0 + Tc2 + Tc3 = %g s)"
                 % (prefix, args.tc23))
    fig.tight_layout()
    fig.savefig(os.path.join(args.dir, "tracking_error.png"), dpi=120)
    plt.close(fig)

    # Observer error norms.
    fig, ax = plt.subplots(figsize=(9, 4))
    for law, run in runs.items():
        color, ls = STYLES.get(law, ("gray", ":"))
        err = np.sqrt(sum((run["delta_" + c] - run["delta_hat_" + c]) ** 2 for c in COORDS))
        s = np.sqrt(sum(run["S_" + c] ** 2 for c in COORDS))
        ax.semilogy(run["t"], np.maximum(err, 1e-12), color=color, ls=ls, lw=1,
                    label="||delta - delta_hat|| " + LABELS.get(law, law))
        ax.semilogy(run["t"], np.maximum(s, 1e-12), color=color, ls=":", lw=0.8,
                    label="||S|| " + LABELS.get(law, law))
    ax.axvline(args.tc1, color="black", ls=":", lw=1)
    ax.set_xlabel("t [s]")
    ax.set_title("%sobserver error (dotted: t0 + Tc1 = %g s)" % (prefix, args.tc1))
    ax.grid(True, alpha=0.3, which="both")
    ax.legend(loc="best", fontsize=7)
    fig.tight_layout()
    fig.savefig(os.path.join(args.dir, "observer_error.png"), dpi=120)
    plt.close(fig)
    return 0


if __name__ == "__main__":
    sys.exit(main())
