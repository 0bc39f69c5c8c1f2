"""The learning curves of an analytic world's two effects, for the project's own forward model.

    python -m experiments.curves --out OUT [--world control-curves] [--repeats 20] [--seed 0]

Held-out accuracy (the default tolerance, as γ scores a prediction) of one ridge model of the task's action
features after n samples of one family, drawn uniformly from that family's actions, for n from 10 to 3000
(``worlds.progress_control.learning_curves``).  The vertical marks are where the bootstrap puts an initial
region on its curve: ≈ 1/3 and ≈ 2/3 of the 500 bootstrap interactions, its grasps and pushes, which a
region's model is fitted on under ``boot_weight=1``; under ``boot_weight=0`` a region starts at n = 0 with
only the loop's own interactions.  Writes OUT.json (the curves) and OUT.png (the figure, with its
provenance line).
"""
from __future__ import annotations

import json
import sys

from experiments.cli import OneLineParser, check_out_stem, fail

SIZES = (10, 20, 35, 50, 75, 100, 150, 200, 300, 400, 500, 700, 1000, 1500, 2000, 3000)
WORLDS = ("control-curves", "control")


def main(argv=None) -> int:
    parser = OneLineParser(prog="python -m experiments.curves", description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", required=True, help="output path without extension: writes OUT.json and OUT.png")
    parser.add_argument("--world", default="control-curves", choices=WORLDS, help="the analytic world (default %(default)s)")
    parser.add_argument("--repeats", type=int, default=20, help="random sample orders per size (default %(default)s)")
    parser.add_argument("--seed", type=int, default=0, help="PRNG seed (default %(default)s)")
    args = parser.parse_args(argv)
    try:
        check_out_stem(args.out)
        if not 1 <= args.repeats <= 1000:
            raise ValueError(f"--repeats {args.repeats}: must be in [1, 1000]")
    except ValueError as err:
        return fail(err)
    import jax
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from lppa_jax.worlds import positive_control, progress_control as pcw
    from lppa_jax.host import machine_cpu
    from lppa_jax.results.plots.common import command_provenance, save

    if args.world == "control":   # the first control, through the same measurement
        curves = pcw.learning_curves(jax.random.key(args.seed), SIZES, positive_control.CONTROL_DEFAULT,
                                     positive_control.execute, repeats=args.repeats)
    else:
        curves = pcw.learning_curves(jax.random.key(args.seed), SIZES, pcw.PROGRESS_CONTROL_DEFAULT,
                                     repeats=args.repeats)
    numbers = {k: [round(float(x), 4) for x in v] for k, v in curves.items()}
    with open(args.out + ".json", "w") as f:
        json.dump({"world": args.world, "repeats": args.repeats, **numbers}, f, indent=1)
    fig, ax = plt.subplots(figsize=(6.0, 3.6))
    for name, colour in (("grasp", "tab:orange"), ("push", "tab:blue")):
        m, sd = curves[name], curves[f"{name}_sd"]
        ax.plot(curves["n"], m, "o-", ms=3, color=colour, label=name)
        ax.fill_between(curves["n"], m - sd, m + sd, color=colour, alpha=0.2, lw=0)
    for n, name, side in ((500 / 3, "grasps", "right"), (1000 / 3, "pushes", "left")):
        ax.axvline(n, color="0.5", lw=0.8, ls=":")
        ax.text(n, 1.01, f"bootstrap {name} ", fontsize=6, ha=side, va="bottom", color="0.35")
    ax.set_xscale("log")
    ax.set_ylim(0, 1.08)
    ax.set_xlabel("samples of the family in the model's fit (n)")
    ax.set_ylabel("held-out accuracy (γ's tolerance)")
    ax.set_title(f"`{args.world}`: one ridge model per family, mean ± sd of {args.repeats} sample orders", fontsize=8)
    ax.legend(fontsize=7, loc="lower right")
    save(fig, args.out + ".png", command_provenance("python -m experiments.curves",
                                                    sys.argv[1:] if argv is None else argv, machine_cpu()),
         "An initial region starts at its bootstrap members (dotted; boot_weight=1) or at n = 0 (boot_weight=0).")
    print(f"wrote {args.out}.json, {args.out}.png")
    for name in ("grasp", "push"):
        print(f"{name:5s} " + "  ".join(f"{n}: {a:.2f}" for n, a in zip(curves["n"], curves[name])))
    return 0



if __name__ == "__main__":
    sys.exit(main())
