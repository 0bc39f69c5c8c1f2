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

from experiments.cli import OneLineParser, check_out_file, write_out_file
from lppa_jax import formats


def t_interval(values: np.ndarray, level: float = 0.95) -> tuple[float, float, float]:
    """(mean, low, high): Student-t interval of the mean over the values (NaN half-width for one value)."""
    from scipy import stats

    v = np.asarray(values, float)
    mean = float(v.mean())
    if v.size < 2:
        return mean, float("nan"), float("nan")
    half = float(stats.t.ppf(0.5 + level / 2, v.size - 1) * v.std(ddof=1) / np.sqrt(v.size))
    return mean, mean - half, mean + half


def _errors(summary: dict, name: str) -> tuple[np.ndarray, np.ndarray]:
    per_seed = np.asarray(summary["strategies"][name]["test_error"]["per_seed"], float)   # (S, E)
    return per_seed[:, -1], per_seed.mean(1)


def table(summary: dict, against: str = "lppa") -> str:
    if against not in summary["strategies"]:
        raise ValueError(f"--against {against}: not a strategy of this sweep ({', '.join(summary['strategies'])})")
    ref_final, ref_mean = _errors(summary, against)
    fmt = lambda m, lo, hi: f"{m:.3f} [{lo:.3f}, {hi:.3f}]"
    lines = [f"Paired by seed ({ref_final.size} seeds), strategy − {against}; 95 % t-intervals over seeds; "
             f"test error in scaled units (1 = the object radius and its rim tilt, the default tolerance).", "",
             f"| strategy | final error | Δ final vs {against} | lower on | mean error over the loop | "
             f"Δ mean vs {against} | lower on |", "| --- | --- | --- | --- | --- | --- | --- |"]
    for name in summary["strategies"]:
        final, mean = _errors(summary, name)
        cells = [name, fmt(*t_interval(final))]
        cells += ["—", "—"] if name == against else [fmt(*t_interval(final - ref_final)),
                                                     f"{int(np.sum(final < ref_final))} / {final.size}"]
        cells.append(fmt(*t_interval(mean)))
        cells += ["—", "—"] if name == against else [fmt(*t_interval(mean - ref_mean)),
                                                     f"{int(np.sum(mean < ref_mean))} / {mean.size}"]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main(argv=None) -> int:
    p = OneLineParser(prog="python -m experiments.paired", description=__doc__,
                      formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("dir", help="a sweep directory (with summary.json)")
    p.add_argument("--against", default="lppa", help="the reference strategy (default: lppa)")
    p.add_argument("--out", type=Path, default=None, help="also write the table to this markdown file")
    args = p.parse_args(sys.argv[1:] if argv is None else argv)
    try:
        check_out_file(args.out)
        path = Path(args.dir) / "summary.json"
        if not path.is_file():
            raise FileNotFoundError(f"{path}: no such file")
        text = table(formats.read_summary(path), args.against)
        if args.out is not None:
            write_out_file(args.out, text)
    except (OSError, ValueError, KeyError) as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
