"""LPPA's choices and learning progress over the loop, one panel pair per reading of a grid sweep.

    python -m experiments.readings_plot DIR [DIR ...] --out OUT.png [--reading TEXT ...]

Each DIR is a finished sweep (evidence.npz or runs.npz, summary.json) whose ``--grid`` spans readings of the
learner.  For every grid point (or only those whose reading label is among ``--reading``, e.g. "default",
"gamma_estimator=2"), the top panel draws the share of LPPA's and random choice's steps drawn from
push-family regions (mean over seeds, windows of 100 steps), the bottom panel the mean LP of the push and
grasp families at LPPA's selections (Fig. 8.7b's quantity).  The dotted line is 0.5.
"""
from __future__ import annotations

import os
import sys

import numpy as np

from experiments.cli import OneLineParser

WINDOW = 100


def _windows(x: np.ndarray) -> np.ndarray:
    """(runs, T, ...) → (T // WINDOW, ...) mean over runs and each window."""
    n = x.shape[1] // WINDOW
    return x[:, : n * WINDOW].reshape(x.shape[0], n, WINDOW, *x.shape[2:]).mean(axis=(0, 2))


def panels(path: str):
    """[(label, t (W,), lppa push share (W,), random push share (W,) or None, lp (W, 2))] of one sweep."""
    from lppa_jax import formats
    from lppa_jax.results import evidence
    from lppa_jax.results import verdicts as V
    from lppa_jax.labels import Family
    from lppa_jax.learner import LearnerParams
    from lppa_jax.results.verdicts.runs import reading_label

    summary = formats.read_summary(path)
    arrays = evidence.load(path)
    defaults = {k: v for k, v in vars(LearnerParams()).items() if v is not None and k != "strategy"}
    points = [g["point"] for g in summary.get("grid", [])] or [{}]
    out = []
    for g, point in enumerate(points):
        a = V.point_arrays(arrays, g)
        label = reading_label(point, defaults)
        st = np.asarray(a["step_t"])
        fam = np.asarray(a["step_family"])
        lppa = V.strategy_rows(a, "lppa")
        rand = V.strategy_rows(a, "random") if V.STRATEGY_IDS["random"] in np.asarray(a["run_strategy"]) else np.zeros(0, int)
        t = st[: st.size // WINDOW * WINDOW: WINDOW]
        out.append((label, t, _windows(fam[lppa] == Family.PUSH),
                    _windows(fam[rand] == Family.PUSH) if rand.size else None,
                    _windows(np.asarray(a["step_lp"], np.float64)[lppa])))
    return out


def main(argv=None) -> int:
    parser = OneLineParser(prog="python -m experiments.readings_plot", description=__doc__.split("\n\n")[0])
    parser.add_argument("dirs", nargs="+", metavar="DIR", help="grid sweeps (summary.json and evidence.npz or runs.npz)")
    parser.add_argument("--out", required=True, help="the figure's path (.png)")
    parser.add_argument("--reading", action="append", default=None,
                        help="draw only this reading (its table label, e.g. default or gamma_estimator=2); repeatable")
    parser.add_argument("--title", default="", help="a title above the panels")
    args = parser.parse_args(argv)
    from lppa_jax.results import evidence

    for d in args.dirs:
        if not os.path.isfile(os.path.join(d, "summary.json")) or not evidence.held(d):
            print(f"error: {d} is not a finished sweep directory (summary.json and evidence.npz or runs.npz)",
                  file=sys.stderr)
            return 2
    if not args.out.endswith(".png") or not os.path.isdir(os.path.dirname(os.path.abspath(args.out))):
        print(f"error: --out {args.out}: a .png path in an existing directory", file=sys.stderr)
        return 2
    drawn = [(os.path.basename(os.path.normpath(d)), p) for d in args.dirs for p in panels(d)
             if args.reading is None or p[0] in args.reading]
    if not drawn:
        print(f"error: no grid point of these sweeps has a reading among {args.reading}", file=sys.stderr)
        return 2
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from lppa_jax.host import machine_cpu
    from lppa_jax.labels import Family
    from lppa_jax.results.plots.common import command_provenance, save

    fig, axes = plt.subplots(2, len(drawn), figsize=(2.4 * len(drawn) + 0.6, 4.4), sharex=True, squeeze=False)
    for k, (sweep, (label, t, lppa, rand, lp)) in enumerate(drawn):
        top, bottom = axes[0, k], axes[1, k]
        top.plot(t, lppa, color="tab:blue", label="LPPA")
        if rand is not None:
            top.plot(t, rand, color="0.6", lw=0.9, label="random")
        top.axhline(0.5, color="0.5", lw=0.6, ls=":")
        top.set_ylim(0, 1)
        top.set_title(f"{label}\n({sweep})", fontsize=7)
        bottom.plot(t, lp[:, Family.PUSH], color="tab:blue", label="push LP")
        bottom.plot(t, lp[:, Family.GRASP], color="tab:orange", label="grasp LP")
        bottom.axhline(0.0, color="0.5", lw=0.6, ls=":")
        bottom.set_xlabel("t", fontsize=7)
        for ax in (top, bottom):
            ax.tick_params(labelsize=6)
    axes[0, 0].set_ylabel("push share of choices", fontsize=7)
    axes[1, 0].set_ylabel("family LP at selection", fontsize=7)
    axes[0, 0].legend(fontsize=6, loc="upper left")
    axes[1, 0].legend(fontsize=6, loc="lower left")
    if args.title:
        fig.suptitle(args.title, fontsize=8)
    save(fig, args.out, command_provenance("python -m experiments.readings_plot",
                                           sys.argv[1:] if argv is None else argv, machine_cpu()))
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
