"""Reading a sweep's runs.npz for the rules: the timeline and its EARLY / LATE windows, one grid point's runs,
one strategy's rows, and the LPPA rows that can test a grasp-vs-push claim."""
from __future__ import annotations

import numpy as np

from lppa_jax.labels import Family
from lppa_jax.registry import strategy_id  # every strategy, peers and registered ones included
from lppa_jax.results.verdicts.verdict import _inconclusive

EARLY_FRAC = 0.4                   # first 40 % of the loop: t ∈ [500, 1500) in the thesis
LATE_FRAC = 0.8                    # last 20 % of the loop: t ∈ [2500, 3000)


def timeline(arrays) -> tuple[int, int]:
    """(b, L): bootstrap size and loop length.  ``step_t`` is the 0-based interaction index of each step."""
    step_t = np.asarray(arrays["step_t"])
    b = int(step_t[0])
    return b, int(step_t.size)


def windows(arrays) -> dict:
    b, L = timeline(arrays)
    return {"b": b, "L": L, "early": (b, b + EARLY_FRAC * L), "late": (b + LATE_FRAC * L, b + L)}


# runs.npz keys without a leading run axis (everything else whose first axis has the run count has one)
NOT_PER_RUN = ("strategy_names", "eval_t", "step_t", "hand_t", "hand_models", "bootstrap_labels",
               "bootstrap_categories")


def point_arrays(arrays, point: int) -> dict:
    """The runs.npz contents of one grid point's runs alone, as a sweep of that point would write them
    (``run_point`` all 0), so that every rule judges that point (the multiverse table)."""
    point_of_run = np.asarray(arrays["run_point"]) if "run_point" in arrays else np.zeros(
        np.asarray(arrays["run_strategy"]).shape, int)
    rows = np.flatnonzero(point_of_run == point)
    n_runs = point_of_run.shape[0]
    out = {}
    for key in arrays:
        value = np.asarray(arrays[key])
        per_run = key not in NOT_PER_RUN and value.ndim >= 1 and value.shape[0] == n_runs
        out[key] = value[rows] if per_run else value
    out["run_point"] = np.zeros(rows.size, np.int64)
    return out


def reading_label(point: dict, defaults: dict) -> str:
    """"default", or a grid point's departures from the defaults ("boot_weight=0, gamma_clock=1")."""
    changed = [f"{k}={v:g}" for k, v in point.items() if float(v) != float(defaults.get(k, v))]
    return ", ".join(changed) or "default"


def strategy_rows(arrays, name: str) -> np.ndarray:
    """Run rows of strategy ``name``, ordered by seed (of grid point 0 in a hyper-parameter grid sweep)."""
    rs = np.asarray(arrays["run_strategy"])
    point = np.asarray(arrays["run_point"]) if "run_point" in arrays else np.zeros_like(rs)
    rows = np.flatnonzero((rs == strategy_id(name)) & (point == 0))
    seeds = np.asarray(arrays["run_seed"])[rows]
    return rows[np.argsort(seeds, kind="stable")]


def _missing(arrays, keys) -> list[str]:
    return [k for k in keys if k not in arrays]


def _families_present(arrays, rows) -> np.ndarray:
    """Per row: True when the run has both a grasp- and a push-family region."""
    used = np.asarray(arrays["region_used"])[rows]
    fam = np.asarray(arrays["region_family"])[rows]
    return np.array([(fam[i][used[i]] == Family.GRASP).any() and (fam[i][used[i]] == Family.PUSH).any()
                     for i in range(len(rows))], dtype=bool)


def _lppa_rows_with_both_families(arrays, claim, keys, rule):
    """LPPA run rows that can test a grasp-vs-push claim, or the inconclusive Verdict saying why not."""
    need = _missing(arrays, keys)
    if need:
        return _inconclusive(claim, f"runs.npz lacks {need}", rule)
    rows = strategy_rows(arrays, "lppa")
    if rows.size == 0:
        return _inconclusive(claim, "no LPPA runs in this sweep", rule)
    rows = rows[_families_present(arrays, rows)]
    if rows.size < 2:
        return _inconclusive(claim, "fewer than 2 LPPA runs have both a grasp and a push region", rule)
    return rows


def late_error(arrays: dict, name: str) -> tuple[np.ndarray, np.ndarray]:
    """(seeds, per-seed mean test error over evaluations at t ≥ b + 0.4 L) of strategy ``name``: the window
    of Fig. 8.8's verdict (``lppa_below_variance``)."""
    rows = strategy_rows(arrays, name)
    w = windows(arrays)
    sel = np.asarray(arrays["eval_t"]) >= w["b"] + EARLY_FRAC * w["L"]
    err = np.asarray(arrays["test_error"], np.float64)[rows][:, sel]
    return np.asarray(arrays["run_seed"])[rows], err.mean(axis=1)


def late_errors_paired(arrays: dict, other: str, against: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(seeds both strategies ran, ``late_error`` of ``other`` on them, of ``against`` on them)."""
    so, eo = late_error(arrays, other)
    sa, ea = late_error(arrays, against)
    common = np.intersect1d(so, sa)
    return common, eo[np.searchsorted(so, common)], ea[np.searchsorted(sa, common)]


def contrast(arrays: dict, other: str, against: str) -> tuple[np.ndarray, np.ndarray]:
    """(seeds, per seed ``late_error`` of ``other`` − ``against``) on the seeds both strategies ran."""
    common, eo, ea = late_errors_paired(arrays, other, against)
    return common, eo - ea
