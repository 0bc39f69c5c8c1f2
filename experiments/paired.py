"""Every strategy of one sweep against a reference strategy, seed by seed (the peers vs LPPA; docs/design/peers.md).

    python -m experiments.paired DIR [--against lppa] [--out FILE.md]

Runs of one seed share their bootstrap sample, their initial regions and the held-out test set, so the
comparison is paired: per seed, strategy minus reference.  For the final generalisation error (Fig. 8.8's
last point) and its mean over all evaluation points (the area under the curve per interaction), the table
gives each strategy's mean with a 95 % t-interval over seeds, the mean paired difference with its 95 %
t-interval, and how many seeds the strategy was lower on.  Reads DIR/summary.json only.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from experiments.cli import OneLineParser, check_out_file, fail, finish
from lppa_jax import formats
from lppa_jax.results.verdicts.stats import num, t_interval


def _errors(summary: dict, name: str, seeds: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    per_seed = np.asarray(summary["strategies"][name]["test_error"]["per_seed"], float)[:seeds]   # (S, E)
    return per_seed[:, -1], per_seed.mean(1)


def _cell(values) -> str:
    m, ci, _ = t_interval(values)
    return f"{num(m, '.3f')} [n/a]" if ci is None else f"{num(m, '.3f')} [{num(ci[0], '.3f')}, {num(ci[1], '.3f')}]"


def table(summary: dict, against: str = "lppa", seeds: int | None = None) -> str:
    """The paired table; ``seeds``: the first that many seeds only (all: None).  ValueError naming what a
    summary lacks or a request it cannot meet."""
    if not isinstance(summary.get("strategies"), dict) or not summary["strategies"]:
        raise ValueError("summary.json has no 'strategies' (not a finished sweep's summary)")
    if against not in summary["strategies"]:
        raise ValueError(f"--against {against}: not a strategy of this sweep ({', '.join(summary['strategies'])})")
    n_seeds = len(summary["strategies"][against].get("test_error", {}).get("per_seed", []))
    if seeds is not None and seeds > n_seeds:
        raise ValueError(f"--first-seeds {seeds}: this sweep has {n_seeds} seeds")
    ref_final, ref_mean = _errors(summary, against, seeds)
    lines = [f"Paired by seed ({ref_final.size} seeds), strategy − {against}; 95 % t-intervals over seeds; "
             f"test error in scaled units (1 = the object radius and its rim tilt, the default tolerance).", "",
             f"| strategy | final error | Δ final vs {against} | lower on | mean error over the loop | "
             f"Δ mean vs {against} | lower on |", "| --- | --- | --- | --- | --- | --- | --- |"]
    for name in summary["strategies"]:
        final, mean = _errors(summary, name, seeds)
        cells = [name, _cell(final)]
        cells += ["—", "—"] if name == against else [_cell(final - ref_final),
                                                     f"{int(np.sum(final < ref_final))} / {final.size}"]
        cells.append(_cell(mean))
        cells += ["—", "—"] if name == against else [_cell(mean - ref_mean),
                                                     f"{int(np.sum(mean < ref_mean))} / {mean.size}"]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main(argv=None) -> int:
    p = OneLineParser(prog="python -m experiments.paired", description=__doc__,
                      formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("dir", help="a sweep directory (with summary.json)")
    p.add_argument("--against", default="lppa", help="the reference strategy (default: lppa)")
    p.add_argument("--out", type=Path, default=None, help="also write the table to this markdown file")
    p.add_argument("--first-seeds", type=int, default=None, metavar="N",
                   help="pair the first N seeds only (e.g. seeds 0–9 of a 30-seed sweep beside a 10-seed one)")
    args = p.parse_args(sys.argv[1:] if argv is None else argv)
    try:
        check_out_file(args.out)
        path = Path(args.dir) / "summary.json"
        if not path.is_file():
            raise FileNotFoundError(f"{path}: no such file")
        if args.first_seeds is not None and args.first_seeds < 2:
            raise ValueError(f"--first-seeds {args.first_seeds}: at least 2 seeds are needed for an interval")
        text = table(formats.read_summary(path), args.against, args.first_seeds)
    except (OSError, ValueError, KeyError) as err:
        return fail(err)
    return finish(text, args.out)


if __name__ == "__main__":
    sys.exit(main())
