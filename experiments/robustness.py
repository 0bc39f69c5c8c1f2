"""How the findings depend on the world and on the prediction tolerance: one table over several sweeps.

    python -m experiments.robustness DIR [DIR ...] [--out FILE.md]

Each DIR is a finished sweep (``config.json``, ``summary.json``, ``verdicts.json``). One column per sweep,
ordered by world grasp share and then by tolerance; its header gives what distinguishes the sweeps:

- the world and its **grasp share of contacts** in the sweep's own bootstrap (all seeds pooled, grasp /
  (grasp + push), with a 95 % Wilson interval over those interactions);
- the **tolerance** in force (position in cm, tilt in rad; ``summary.json``'s γ record);
- ``--batch`` (1 is the thesis's exact loop);
- the share of LPPA's loop predictions that were correct per family, and the share of selection steps with
  LP ≠ 0 (does γ carry information in this sweep?).

Then one row per thesis claim of ``verdicts.json``: the verdict and its 95 % interval, as
``lppa_jax/results/verdicts/`` computed them (rules unchanged; docs/design/report.md). Reads files only.
"""
from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from experiments.cli import OneLineParser, check_out_file, fail, finish
from lppa_jax.results.read import load

CLAIM_NAMES = {
    "7.2": "Fig. 7.2: push ≈ 2 × grasp clusters",
    "8.2": "Fig. 8.2: grasp regions split first",
    "8.7a": "Fig. 8.7a: grasp explored early, push late",
    "8.7b": "Fig. 8.7b: push LP overtakes grasp LP",
    "8.8": "Fig. 8.8: LPPA error below variance splitting",
    "8.8-falls": "Fig. 8.8: error falls",
    "9.1": "Fig. 9.1: hand error falls earlier for grasp",
    "9.4": "§9.4: far-side approaches die out",
}
SHORT = {"reproduced": "reproduced", "not reproduced": "not repr.", "inconclusive": "inconcl.",
         "calibrated": "calibrated"}


def wilson(k: float, n: float, z: float = 1.959964) -> tuple[float, float]:
    """95 % Wilson score interval of a binomial share k / n."""
    if n <= 0:
        return (float("nan"), float("nan"))
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return (centre - half, centre + half)


def describe(run: dict, name: str) -> dict:
    """What distinguishes one sweep: world, grasp share of contacts (with interval), tolerance, batch, γ."""
    summary, args = run["summary"], run["args"]
    boot = summary["bootstrap"]
    seeds = len(boot["cluster_sizes"]["grasp"]) if "cluster_sizes" in boot else int(args.get("seeds", 10))
    n_boot = int(args.get("bootstrap", 500)) * seeds
    contacts = (boot["grasp_fraction"] + boot["push_fraction"]) * n_boot
    grasps = boot["grasp_fraction"] * n_boot
    gamma = summary["strategies"].get("lppa", {}).get("gamma", {})
    tol = gamma.get("tolerance", {})
    correct = gamma.get("correct_share", {})
    return {
        "name": name, "world": args.get("world", "robot"), "batch": int(args.get("batch", 1)),
        "share": grasps / contacts if contacts else float("nan"), "share_ci": wilson(grasps, contacts),
        "pos_tol": tol.get("pos_tol_m"), "tilt_tol": tol.get("tilt_tol_rad"),
        "correct_grasp": correct.get("grasp"), "correct_push": correct.get("push"),
        "lp_nonzero": gamma.get("lp_nonzero_share"),
    }


def _fmt(x, spec: str) -> str:
    return "—" if x is None or (isinstance(x, float) and math.isnan(x)) else format(x, spec)


def _interval(v: dict) -> str:
    iv = v.get("interval")
    if not iv:
        return ""
    return f" [{iv[0]:.3g}, {iv[1]:.3g}]"


def table(runs: list[tuple[str, dict]]) -> str:
    """Markdown: a header block per sweep, then one row per claim (verdict and 95 % interval)."""
    cols = sorted((describe(run, name) | {"run": run} for name, run in runs),
                  key=lambda c: (c["share"], c["pos_tol"] or 0.0, c["batch"]))
    head = "| | " + " | ".join(f"`{c['name']}`" for c in cols) + " |"
    rule = "| --- |" + " --- |" * len(cols)
    rows = [
        ("world", [c["world"] for c in cols]),
        ("grasp share of contacts (bootstrap, 95 %)",
         [f"{c['share']:.3f} [{c['share_ci'][0]:.3f}, {c['share_ci'][1]:.3f}]" for c in cols]),
        ("tolerance (cm, rad)", [f"{_fmt(c['pos_tol'] and c['pos_tol'] * 100, '.2f')}, {_fmt(c['tilt_tol'], '.3f')}"
                                 for c in cols]),
        ("--batch", [str(c["batch"]) for c in cols]),
        ("LPPA loop predictions correct: grasp / push",
         [f"{_fmt(c['correct_grasp'], '.3f')} / {_fmt(c['correct_push'], '.3f')}" for c in cols]),
        ("selection steps with LP ≠ 0", [_fmt(c["lp_nonzero"], ".2f") for c in cols]),
    ]
    claims = sorted(set().union(*(c["run"]["verdicts"] for c in cols)), key=lambda k: list(CLAIM_NAMES).index(k)
                    if k in CLAIM_NAMES else len(CLAIM_NAMES))
    for claim in claims:
        cells = []
        for c in cols:
            v = c["run"]["verdicts"].get(claim)
            cells.append("—" if v is None else f"**{SHORT.get(v['verdict'], v['verdict'])}**{_interval(v)}")
        rows.append((CLAIM_NAMES.get(claim, claim), cells))
    lines = [head, rule] + [f"| {label} | " + " | ".join(cells) + " |" for label, cells in rows]
    changed = [CLAIM_NAMES.get(k, k) for k in claims
               if len({c["run"]["verdicts"].get(k, {}).get("verdict") for c in cols}) > 1]
    lines += ["", "claims whose verdict differs across these sweeps: " + ("; ".join(changed) if changed else "none")]
    return "\n".join(lines)


def main(argv=None) -> int:
    p = OneLineParser(prog="python -m experiments.robustness", description=__doc__,
                      formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("dirs", nargs="+", help="finished sweep directories")
    p.add_argument("--out", type=Path, default=None, help="also write the table to this markdown file")
    args = p.parse_args(sys.argv[1:] if argv is None else argv)
    try:
        check_out_file(args.out)
        runs = [(Path(d).name, load(d)) for d in args.dirs]
        text = table(runs)
    except (FileNotFoundError, ValueError) as err:
        return fail(err)
    except (KeyError, TypeError, IndexError) as err:
        return fail(f"a summary.json / verdicts.json not as a sweep writes them ({type(err).__name__}: {err})")
    return finish(text, args.out)


if __name__ == "__main__":
    sys.exit(main())
