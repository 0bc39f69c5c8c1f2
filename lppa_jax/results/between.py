"""Two sweeps of the same seeds, side by side (host, numpy; reads runs.npz contents only).

Runs of one (seed, strategy) in two sweeps of one master seed share their bootstrap, their initial regions
and the held-out test set, so what differs between the sweeps (the batch K, hand models on or off, the
run width) can be measured run by run:

* ``same_runs(a, b)`` — for every learner array (the steps, the memory, the regions, the splits, the test
  error), whether the common runs hold the same values bit for bit, and where they first part if not;
* ``late_error(arrays, name)`` — per seed, a strategy's mean test error over the evaluations at
  t ≥ b + 0.4 L (the window of Fig. 8.8's verdict, ``verdicts.lppa_below_variance``);
* ``contrast(arrays, other, against)`` — per seed, ``late_error`` of ``other`` minus ``against``'s
  (variance − LPPA is the 8.8 verdict's statistic);
* ``paired_table(a, b, ...)`` — those contrasts in each sweep and their difference b − a paired by seed.
"""
from __future__ import annotations

import numpy as np

from lppa_jax.registry import names as strategy_names
from lppa_jax.results.verdicts.runs import NOT_PER_RUN, contrast, late_error  # noqa: F401 (late_error: public here too)
from lppa_jax.results.verdicts.stats import t_interval

# learner arrays of runs.npz compared by ``same_runs`` (those of the sweep's hand models excluded: they are
# what one of two such sweeps may lack)
LEARNER_PREFIXES = ("step_", "memory_", "region_", "split_", "test_error", "latent_", "feature_")


def _run_index(arrays) -> dict[tuple[int, int], int]:
    point = np.asarray(arrays["run_point"]) if "run_point" in arrays else np.zeros(len(arrays["run_seed"]), int)
    return {(int(s), int(g)): r for r, (s, g, p) in
            enumerate(zip(arrays["run_seed"], arrays["run_strategy"], point)) if p == 0}


def same_runs(a: dict, b: dict) -> dict:
    """{array: {"equal": bool, "runs": n, "first": (seed, strategy, index) of the first difference or
    None}} over the runs (seed, strategy) both sweeps hold, for every learner array both have with the same
    per-run shape; NaNs compare equal.  Also ``{"_runs": n}``: how many runs were compared."""
    ia, ib = _run_index(a), _run_index(b)
    common = sorted(set(ia) & set(ib))
    names = dict(enumerate(strategy_names()))
    out = {"_runs": len(common)}
    for key in sorted(set(a) & set(b)):
        if key in NOT_PER_RUN or not key.startswith(LEARNER_PREFIXES):
            continue
        xa, xb = np.asarray(a[key]), np.asarray(b[key])
        if xa.shape[1:] != xb.shape[1:]:
            out[key] = {"equal": False, "runs": len(common), "first": None,
                        "why": f"shapes {xa.shape[1:]} vs {xb.shape[1:]}"}
            continue
        first = None
        for seed, strategy in common:
            ra, rb = xa[ia[(seed, strategy)]], xb[ib[(seed, strategy)]]
            differ = ~((ra == rb) | (np.isnan(ra) & np.isnan(rb)) if ra.dtype.kind == "f" else ra == rb)
            if np.any(differ):
                where = np.unravel_index(int(np.argmax(differ)), differ.shape)
                first = (seed, names.get(strategy, strategy), tuple(int(i) for i in where))
                break
        out[key] = {"equal": first is None, "runs": len(common), "first": first}
    return out


def _paired(xa: tuple[np.ndarray, np.ndarray], xb: tuple[np.ndarray, np.ndarray]) -> dict:
    seeds = np.intersect1d(xa[0], xb[0])
    va, vb = xa[1][np.searchsorted(xa[0], seeds)], xb[1][np.searchsorted(xb[0], seeds)]

    def interval(v):
        m, ci, n = t_interval(v)
        return {"mean": m, "ci": None if ci is None else [float(ci[0]), float(ci[1])], "seeds": n}

    return {"a": interval(va), "b": interval(vb), "b_minus_a": interval(vb - va),
            "all_seeds_a": interval(xa[1]), "all_seeds_b": interval(xb[1])}


def paired_table(a: dict, b: dict, against: str = "lppa",
                 contrasts: tuple[str, ...] = ("variance", "random")) -> dict:
    """{"contrast other − against": paired numbers, "late error name": paired numbers}: each contrast and
    each strategy's late error in sweep a, in sweep b (on the seeds both hold), and b − a paired by seed;
    ``all_seeds_*``: the same over every seed of that sweep alone."""
    out = {}
    for other in contrasts:
        out[f"{other} − {against}"] = _paired(contrast(a, other, against), contrast(b, other, against))
    for name in (against,) + tuple(contrasts):
        out[f"late error {name}"] = _paired(late_error(a, name), late_error(b, name))
    return out
