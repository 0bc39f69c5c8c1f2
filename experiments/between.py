"""Two sweeps of the same seeds, paired run by run (e.g. the same 30 seeds at --batch 1 and --batch 10).

    python -m experiments.between A B [--against lppa] [--out STEM]

First, which learner arrays of the runs both sweeps hold (same seed, same strategy) are identical bit for bit,
and where each first differs (seed, strategy, index); then Fig. 8.8's contrast (each strategy's mean test
error over the evaluations at t ≥ b + 0.4 L minus the reference's, per seed) in A, in B, and B − A paired by
seed, with 95 % t-intervals: the effect of what differs between the two sweeps on the contrast itself.
Reads A/runs.npz and B/runs.npz (``lppa_jax.results.between``); ``--out STEM`` also writes STEM.md and STEM.json.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from experiments.cli import OneLineParser, check_out_stem, fail, write_md_and_json


def _fmt(cell: dict) -> str:
    ci = cell["ci"]
    return f"{cell['mean']:+.4f}" + ("" if ci is None else f" [{ci[0]:+.4f}, {ci[1]:+.4f}]")


def render(a: str, b: str, same: dict, table: dict) -> str:
    lines = [f"A = {a}, B = {b}; {same['_runs']} runs (seed, strategy) in both.", "",
             "| learner array | identical in A and B | first difference (seed, strategy, index) |",
             "| --- | --- | --- |"]
    for key, row in same.items():
        if key.startswith("_"):
            continue
        lines.append(f"| {key} | {'yes' if row['equal'] else 'no'} | "
                     f"{row.get('why') or ('—' if row['first'] is None else row['first'])} |")
    lines += ["", "Late test error (mean over t ≥ b + 0.4 L, scaled units), paired by seed; 95 % t-intervals:", "",
              "| quantity | A | B | B − A (paired) | seeds |", "| --- | --- | --- | --- | --- |"]
    for name, row in table.items():
        lines.append(f"| {name} | {_fmt(row['a'])} | {_fmt(row['b'])} | {_fmt(row['b_minus_a'])} | "
                     f"{row['b_minus_a']['seeds']} |")
    return "\n".join(lines)


def main(argv=None) -> int:
    p = OneLineParser(prog="python -m experiments.between", description=__doc__,
                      formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("a", help="a finished sweep's directory (with runs.npz)")
    p.add_argument("b", help="another sweep of the same master seed")
    p.add_argument("--against", default="lppa", help="the reference strategy of the contrasts (default: lppa)")
    p.add_argument("--out", default=None, metavar="STEM", help="also write STEM.md and STEM.json")
    args = p.parse_args(sys.argv[1:] if argv is None else argv)
    try:
        if args.out is not None:
            check_out_stem(args.out)
        import numpy as np

        from lppa_jax.results import between

        arrays = []
        for d in (args.a, args.b):
            path = Path(d) / "runs.npz"
            if not path.is_file():
                raise FileNotFoundError(f"{path}: no such file (not a finished sweep's directory)")
            arrays.append(dict(np.load(path)))
        for name, x in zip((args.a, args.b), arrays):
            names = [str(s) for s in x["strategy_names"]]
            if args.against not in names:
                raise ValueError(f"--against {args.against}: not a strategy of {name} ({', '.join(names)})")
        others = tuple(s for s in [str(s) for s in arrays[0]["strategy_names"]]
                       if s != args.against and s in [str(t) for t in arrays[1]["strategy_names"]])
        same = between.same_runs(*arrays)
        table = between.paired_table(*arrays, against=args.against, contrasts=others)
    except (OSError, ValueError, KeyError) as err:
        return fail(err)
    text = render(args.a, args.b, same, table)
    if args.out is not None:
        write_md_and_json(args.out, text, {"a": args.a, "b": args.b, "same_runs": same, "paired": table})
    else:
        print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
