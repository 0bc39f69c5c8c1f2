"""Decision rules for the thesis's claims: one pure function per claim.

Written and committed before the 10-seed robot run was looked at; the rules are not to be changed after
seeing results (docs/design/report.md, "Verdict rules", gives the reasoning).  Every function takes the
plain contents of a sweep directory — ``summary`` (summary.json as a dict) and ``arrays`` (runs.npz as a
dict of numpy arrays) — and returns a :class:`Verdict`.

Conventions shared by all rules
* Timeline.  ``b`` = bootstrap interactions, ``L`` = loop interactions (thesis: b = 500, L = 2500).  Windows
  are fractions of the loop so that they equal the thesis's numbers at b = 500, L = 2500:
  EARLY = the first 40 % of the loop (t ∈ [500, 1500)), LATE = the last 20 % (t ∈ [2500, 3000)),
  "after ≈ 1500" = evaluations at t ≥ b + 0.4 L.
* Seeds are the unit of replication.  A claim about a mean is decided on the 95 % Student-t interval of the
  per-seed values (``t_interval``); a claim about a share of seeds on the exact Clopper–Pearson interval.
* Three-way decision against a threshold (``decide``): "reproduced" when the whole interval lies on the
  claimed side, "not reproduced" when the whole interval lies on the other side (or on the threshold),
  "inconclusive" when it straddles it.  Fewer than 2 usable seeds: "inconclusive".
* A claim with several parts is reproduced only if every part is; not reproduced if any part is not;
  inconclusive otherwise.
* Preconditions.  When the world itself fails what the claim states (no grasp cluster although the claim is
  "two clusters"), the verdict is "not reproduced".  When a claim compares grasp with push and one family is
  missing, or the data it needs were not recorded, it cannot be tested: "inconclusive", with the reason.
* Runs that cannot judge a claim (``judgement_label``, applied by ``all_verdicts`` after the rules, which are
  unchanged).  A claim that names a time of the thesis's loop (t ≈ 1500, 2500, 3000) is judged only on a
  run whose window, a fraction of *its* loop, starts no earlier than that time (``THESIS_TIMES``): else the
  verdict reads "too short to judge (…)".  Every claim needs ``MIN_SEEDS`` seeds: else "too few seeds to
  judge (…)".  What the rule gives on those data stays in ``numbers["rule_verdict"]``.
"""
from __future__ import annotations

import dataclasses
import math
import warnings
from typing import Callable

import numpy as np

from lppa_jax.labels import Family
from lppa_jax.names import STRATEGY_IDS  # noqa: F401  (every strategy, peers included)
from lppa_jax.world.config import DEFAULT

REPRODUCED, NOT_REPRODUCED, INCONCLUSIVE = "reproduced", "not reproduced", "inconclusive"

EARLY_FRAC = 0.4                   # first 40 % of the loop: t ∈ [500, 1500) in the thesis
LATE_FRAC = 0.8                    # last 20 % of the loop: t ∈ [2500, 3000)
RATIO_TARGET, RATIO_FACTOR = 2.0, 1.5   # "push ≈ 2 × grasp": ratio within a factor 1.5 of 2 → [1.33, 3]
MEET_REL_GAP = 0.25                # hand errors "meet": |push − grasp| / mean(push, grasp) < 25 %
FAR_SIDE_RATIO = 0.5               # "die out": late far-side share below half the uniform (bootstrap) share
DEFAULT_OBJECT_XY = tuple(DEFAULT.object_xy)    # the reference world's cylinder; robot base at the origin


@dataclasses.dataclass(frozen=True)
class Verdict:
    claim: str                     # short id, e.g. "8.8"
    verdict: str                   # reproduced | not reproduced | inconclusive; "too short to judge (…)" /
                                   # "too few seeds to judge (…)" where the run cannot (judgement_label)
    numbers: dict                  # the number(s) it rests on
    interval: tuple | None         # 95 % interval over seeds of the main number (None where none applies)
    explanation: str               # one line
    rule: str = ""                 # the rule, one line

    def as_dict(self) -> dict:
        return dataclasses.asdict(self)


# ---------------------------------------------------------------------------------------------------
# statistics

_T975 = {1: 12.706, 2: 4.303, 3: 3.182, 4: 2.776, 5: 2.571, 6: 2.447, 7: 2.365, 8: 2.306, 9: 2.262,
         10: 2.228, 11: 2.201, 12: 2.179, 13: 2.160, 14: 2.145, 15: 2.131, 19: 2.093, 24: 2.064, 29: 2.045}


def t_quantile(df: int) -> float:
    try:
        from scipy import stats
        return float(stats.t.ppf(0.975, df))
    except Exception:  # noqa: BLE001 - table fallback
        keys = [k for k in sorted(_T975) if k <= df]
        return _T975[keys[-1]] if keys else 1.96


def t_interval(values, bounds: tuple[float, float] | None = None) -> tuple[float, tuple[float, float] | None, int]:
    """(mean, 95 % Student-t interval, n) of the finite per-seed values; interval None when n < 2.

    ``bounds``: the range the quantity cannot leave (a share: (0, 1)); the interval is the t-interval
    intersected with it, so it never reads e.g. [-0.14, 1.03].  No verdict changes by it: every rule's
    threshold lies inside its quantity's range, and ``decide`` compares the interval with the threshold."""
    v = np.asarray(values, dtype=np.float64).ravel()
    v = v[np.isfinite(v)]
    n = v.size
    if n == 0:
        return float("nan"), None, 0
    m = float(v.mean())
    if n < 2:
        return m, None, n
    half = t_quantile(n - 1) * float(v.std(ddof=1)) / math.sqrt(n)
    lo, hi = bounds if bounds is not None else (-math.inf, math.inf)
    return m, (max(m - half, lo), min(m + half, hi)), n


SHARE = (0.0, 1.0)   # the range of a share (``t_interval``'s bounds)


def clopper_pearson(k: int, n: int) -> tuple[float, float] | None:
    if n == 0:
        return None
    from scipy import stats
    lo = 0.0 if k == 0 else float(stats.beta.ppf(0.025, k, n - k + 1))
    hi = 1.0 if k == n else float(stats.beta.ppf(0.975, k + 1, n - k))
    return lo, hi


def decide(interval, threshold: float, above: bool = True) -> str:
    """Three-way decision of 'mean > threshold' (above) or 'mean < threshold' on a 95 % interval."""
    if interval is None or not all(np.isfinite(interval)):
        return INCONCLUSIVE
    lo, hi = interval
    if above:
        return REPRODUCED if lo > threshold else NOT_REPRODUCED if hi <= threshold else INCONCLUSIVE
    return REPRODUCED if hi < threshold else NOT_REPRODUCED if lo >= threshold else INCONCLUSIVE


def combine(parts) -> str:
    parts = list(parts)
    if parts and all(p == REPRODUCED for p in parts):
        return REPRODUCED
    if any(p == NOT_REPRODUCED for p in parts):
        return NOT_REPRODUCED
    return INCONCLUSIVE


def _r(x, nd=4):
    if x is None:
        return None
    if isinstance(x, (tuple, list)):
        return tuple(_r(v, nd) for v in x)
    return None if not np.isfinite(x) else round(float(x), nd)


# ---------------------------------------------------------------------------------------------------
# helpers on the arrays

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


def strategy_rows(arrays, name: str) -> np.ndarray:
    """Run rows of strategy ``name``, ordered by seed (of grid point 0 in a hyper-parameter grid sweep)."""
    rs = np.asarray(arrays["run_strategy"])
    point = np.asarray(arrays["run_point"]) if "run_point" in arrays else np.zeros_like(rs)
    rows = np.flatnonzero((rs == STRATEGY_IDS[name]) & (point == 0))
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


def _inconclusive(claim, why, rule, numbers=None) -> Verdict:
    return Verdict(claim, INCONCLUSIVE, numbers or {}, None, why, rule)


# ---------------------------------------------------------------------------------------------------
# the thesis's claims

RULE_CLUSTERS = ("every seed's bootstrap forms a grasp and a push cluster (≥ 2 each), and the 95 % t-interval "
                 "of the geometric-mean push/grasp cluster-size ratio lies inside [1.33, 3] (2 within a factor 1.5)")


def clusters_ratio(summary: dict, arrays: dict | None = None) -> Verdict:
    """Fig. 7.2 / 8.1: two effect clusters; push ≈ 2 × grasp in the random phase."""
    cs = summary.get("bootstrap", {}).get("cluster_sizes", {})
    g, p = np.asarray(cs.get("grasp", []), float), np.asarray(cs.get("push", []), float)
    if g.size == 0 or p.size != g.size:
        return _inconclusive("7.2", "cluster sizes not in summary.json", RULE_CLUSTERS)
    both = (g >= 2) & (p >= 2)
    nums = {"grasp_sizes": g.astype(int).tolist(), "push_sizes": p.astype(int).tolist(),
            "seeds_with_two_clusters": int(both.sum()), "seeds": int(g.size)}
    if not both.all():
        return Verdict("7.2", NOT_REPRODUCED, nums, None,
                       f"only {int(both.sum())} of {g.size} seeds formed both a grasp and a push cluster", RULE_CLUSTERS)
    m, ci, n = t_interval(np.log(p / g))
    ratio, ci_r = math.exp(m), (None if ci is None else (math.exp(ci[0]), math.exp(ci[1])))
    nums["ratio_push_over_grasp"] = _r(ratio, 3)
    lo_b, hi_b = RATIO_TARGET / RATIO_FACTOR, RATIO_TARGET * RATIO_FACTOR
    if ci_r is None:
        v = INCONCLUSIVE
    elif lo_b <= ci_r[0] and ci_r[1] <= hi_b:
        v = REPRODUCED
    elif ci_r[1] < lo_b or ci_r[0] > hi_b:
        v = NOT_REPRODUCED
    else:
        v = INCONCLUSIVE
    return Verdict("7.2", v, nums, _r(ci_r, 3),
                   f"push/grasp cluster sizes {ratio:.2f}× (geometric mean over {n} seeds; thesis ≈ 2×)", RULE_CLUSTERS)


RULE_SPLITS = ("LPPA runs with at least one split: the share whose first grasp-family split comes before their "
               "first push-family split (a family that never splits counts as splitting after the end) exceeds "
               "0.5, on the exact 95 % Clopper–Pearson interval over seeds")


def grasp_splits_first(summary: dict, arrays: dict) -> Verdict:
    """Fig. 8.2 / 8.3: grasp-region splits happen before push-region splits."""
    need = _missing(arrays, ["split_t", "split_family", "split_n", "run_strategy", "run_seed", "region_family",
                             "region_used", "step_t"])
    if need:
        return _inconclusive("8.2", f"runs.npz lacks {need}", RULE_SPLITS)
    rows = strategy_rows(arrays, "lppa")
    if rows.size == 0:
        return _inconclusive("8.2", "no LPPA runs in this sweep", RULE_SPLITS)
    fam_ok = _families_present(arrays, rows)
    if not fam_ok.any():
        return _inconclusive("8.2", "no LPPA run has both a grasp and a push region", RULE_SPLITS)
    b, L = timeline(arrays)
    end = b + L + 1
    first = []
    for r in rows[fam_ok]:
        n = int(arrays["split_n"][r])
        t, f = np.asarray(arrays["split_t"][r][:n]), np.asarray(arrays["split_family"][r][:n])
        tg = t[f == Family.GRASP].min() if (f == Family.GRASP).any() else end
        tp = t[f == Family.PUSH].min() if (f == Family.PUSH).any() else end
        if n > 0:
            first.append((int(tg), int(tp)))
    never = lambda t: "never" if t == end else t   # noqa: E731 - a family that never split, as the reader says it
    nums = {"first_split_t_grasp_push": [(never(tg), never(tp)) for tg, tp in first],
            "runs_without_family": int((~fam_ok).sum())}
    n_both = int(fam_ok.sum())
    if len(first) < 2:
        return _inconclusive("8.2", f"only {len(first)} of the {n_both} LPPA runs with both families split at all",
                             RULE_SPLITS, nums)
    k = sum(tg < tp for tg, tp in first)
    ci = clopper_pearson(k, len(first))
    nums["share_grasp_first"] = _r(k / len(first), 3)
    nums["mean_lead_interactions"] = _r(float(np.mean([tp - tg for tg, tp in first])), 1)
    return Verdict("8.2", decide(ci, 0.5), nums, _r(ci, 3),
                   f"grasp split first in {k} of the {len(first)} LPPA runs that split"
                   + ("" if len(first) == n_both else f" (of {n_both} LPPA runs with both families)"), RULE_SPLITS)


RULE_EXPLORATION = ("LPPA: mean over seeds of the share of steps drawn from grasp-family regions in EARLY "
                    "(t ∈ [b, b+0.4L)) > 0.5, and of push-family regions in LATE (t ≥ b+0.8L) > 0.5; both on "
                    "95 % t-intervals")


def _share(arrays, rows, family, lo, hi):
    st = np.asarray(arrays["step_t"])
    sel = (st >= lo) & (st < hi)
    fam = np.asarray(arrays["step_family"])[rows][:, sel]
    return (fam == family).mean(axis=1)


def exploration_order(summary: dict, arrays: dict) -> Verdict:
    """Fig. 8.4 / 8.7a: grasp explored most after the bootstrap, push later."""
    rows = _lppa_rows_with_both_families(
        arrays, "8.7a", ["step_t", "step_family", "run_strategy", "run_seed", "region_family", "region_used"],
        RULE_EXPLORATION)
    if isinstance(rows, Verdict):
        return rows
    w = windows(arrays)
    g_early = _share(arrays, rows, Family.GRASP, *w["early"])
    p_late = _share(arrays, rows, Family.PUSH, w["late"][0], w["late"][1] + 1)
    mg, cg, _ = t_interval(g_early, SHARE)
    mp, cp, n = t_interval(p_late, SHARE)
    v = combine([decide(cg, 0.5), decide(cp, 0.5)])
    nums = {"grasp_share_early": _r(mg, 3), "grasp_share_early_ci": _r(cg, 3),
            "push_share_late": _r(mp, 3), "push_share_late_ci": _r(cp, 3), "seeds": n,
            "early_t": _r(w["early"], 0), "late_t": _r(w["late"], 0)}
    return Verdict("8.7a", v, nums, _r(cg, 3),
                   f"grasp share early {mg:.2f}, push share late {mp:.2f} (mean of {n} LPPA seeds; thesis > 0.5 both)",
                   RULE_EXPLORATION)


RULE_LP = ("LPPA: per seed, D = mean over steps of (push-family LP − grasp-family LP) at selection; mean D < 0 in "
           "EARLY and mean D > 0 in LATE, both on 95 % t-intervals (the crossover lies between, thesis ≈ 2500)")


def lp_crossover(summary: dict, arrays: dict) -> Verdict:
    """Fig. 8.7b: push LP overtakes grasp LP around t ≈ 2500."""
    rows = _lppa_rows_with_both_families(
        arrays, "8.7b", ["step_t", "step_lp", "run_strategy", "run_seed", "region_family", "region_used"], RULE_LP)
    if isinstance(rows, Verdict):
        return rows
    w = windows(arrays)
    st = np.asarray(arrays["step_t"])
    lp = np.asarray(arrays["step_lp"], dtype=np.float64)[rows]
    d = lp[..., Family.PUSH] - lp[..., Family.GRASP]
    e = (st >= w["early"][0]) & (st < w["early"][1])
    la = st >= w["late"][0]
    me, ce, _ = t_interval(d[:, e].mean(axis=1))
    ml, cl, n = t_interval(d[:, la].mean(axis=1))
    # where the windowed (100-step) D first turns positive and stays so on average afterwards: information only
    cross = []
    for row in d:
        ends = np.arange(100, row.size + 1, 100)
        wm = np.array([row[k - 100:k].mean() for k in ends])
        pos = [i for i in range(len(wm)) if (wm[i:] > 0).mean() > 0.5 and wm[i] > 0]
        cross.append(int(st[0] + ends[pos[0]]) if pos else None)
    v = combine([decide(ce, 0.0, above=False), decide(cl, 0.0)])
    nums = {"D_early": _r(me, 5), "D_early_ci": _r(ce, 5), "D_late": _r(ml, 5), "D_late_ci": _r(cl, 5),
            "crossover_t_per_seed": cross, "seeds": n}
    return Verdict("8.7b", v, nums, _r(cl, 5),
                   f"push−grasp LP early {me:+.4f}, late {ml:+.4f} (mean of {n} LPPA seeds; thesis < 0 then > 0)",
                   RULE_LP)


RULE_ERROR_BELOW = ("paired by seed: mean over evaluations at t ≥ b+0.4L (thesis 1500) of (variance-based error − "
                    "LPPA error) > 0 on a 95 % t-interval over seeds")


def _errors(arrays, name):
    rows = strategy_rows(arrays, name)
    return np.asarray(arrays["run_seed"])[rows], np.asarray(arrays["test_error"], dtype=np.float64)[rows]


def lppa_below_variance(summary: dict, arrays: dict) -> Verdict:
    """Fig. 8.8: LPPA's test error falls below variance-based splitting's after ≈ 1500 interactions."""
    need = _missing(arrays, ["eval_t", "test_error", "run_strategy", "run_seed", "step_t"])
    if need:
        return _inconclusive("8.8", f"runs.npz lacks {need}", RULE_ERROR_BELOW)
    sl, el = _errors(arrays, "lppa")
    sv, ev = _errors(arrays, "variance")
    if sl.size == 0 or sv.size == 0:
        return _inconclusive("8.8", "the sweep lacks the lppa or the variance strategy", RULE_ERROR_BELOW)
    common = np.intersect1d(sl, sv)
    el = el[np.searchsorted(sl, common)]
    ev = ev[np.searchsorted(sv, common)]
    w = windows(arrays)
    sel = np.asarray(arrays["eval_t"]) >= w["b"] + EARLY_FRAC * w["L"]
    if not sel.any():
        return _inconclusive("8.8", "no evaluation after b + 0.4 L", RULE_ERROR_BELOW)
    diff = (ev[:, sel] - el[:, sel]).mean(axis=1)
    m, ci, n = t_interval(diff)
    nums = {"variance_minus_lppa": _r(m, 4), "lppa_error": _r(float(el[:, sel].mean()), 4),
            "variance_error": _r(float(ev[:, sel].mean()), 4), "seeds": n,
            "from_t": int(w["b"] + EARLY_FRAC * w["L"])}
    return Verdict("8.8", decide(ci, 0.0), nums, _r(ci, 4),
                   f"after t={nums['from_t']} variance − LPPA test error = {m:+.4f} scaled units (mean of {n} paired seeds)",
                   RULE_ERROR_BELOW)


RULE_ERROR_FALLS = ("for LPPA and for variance-based splitting: per seed, error at the first evaluation (end of "
                    "bootstrap) − mean error over evaluations at t ≥ b+0.8L > 0 on a 95 % t-interval")


def error_falls(summary: dict, arrays: dict) -> Verdict:
    """Fig. 8.8: the error falls with more interactions for LPPA and for variance-based splitting."""
    need = _missing(arrays, ["eval_t", "test_error", "run_strategy", "run_seed", "step_t"])
    if need:
        return _inconclusive("8.8-falls", f"runs.npz lacks {need}", RULE_ERROR_FALLS)
    w = windows(arrays)
    et = np.asarray(arrays["eval_t"])
    late = et >= w["late"][0]
    if not late.any() or et.size < 2:
        return _inconclusive("8.8-falls", "too few evaluations", RULE_ERROR_FALLS)
    parts, nums, cis = [], {}, {}
    for name in ("lppa", "variance"):
        _, e = _errors(arrays, name)
        if e.size == 0:
            parts.append(INCONCLUSIVE)
            nums[f"{name}_drop"] = None
            continue
        m, ci, n = t_interval(e[:, 0] - e[:, late].mean(axis=1))
        parts.append(decide(ci, 0.0))
        nums[f"{name}_drop"], nums[f"{name}_drop_ci"] = _r(m, 4), _r(ci, 4)
        cis[name] = ci
    return Verdict("8.8-falls", combine(parts), nums, _r(cis.get("lppa"), 4),
                   f"error drop first→late: LPPA {nums.get('lppa_drop')}, variance {nums.get('variance_drop')} "
                   "scaled units (mean over seeds; thesis > 0 both)", RULE_ERROR_FALLS)


RULE_HAND = ("LPPA hand error per seed: (a) relative fall from the first evaluation to the mean over EARLY "
             "evaluations is larger for grasp than push (difference > 0 on a 95 % t-interval); (b) in LATE the "
             "relative gap |push − grasp| / mean(push, grasp) < 0.25 on a 95 % t-interval")


def _hand_curves(summary: dict, arrays: dict | None, name: str, claim: str, rule: str):
    """(t, grasp (seeds, P), push (seeds, P), early mask, late mask) of strategy ``name``'s per-seed hand
    errors, or the inconclusive Verdict saying why they cannot be used."""
    he = summary.get("strategies", {}).get(name, {}).get("hand_error", {})
    t = np.asarray(he.get("t", []), float)
    g = he.get("per_seed_grasp") or []
    p = he.get("per_seed_push") or []
    if t.size < 2 or not g or not p:
        return _inconclusive(claim, f"hand error not recorded in summary.json (strategies.{name}.hand_error is "
                                    "empty)", rule)
    conv = lambda rows: np.array([[np.nan if x is None else x for x in r] for r in rows], float)  # noqa: E731
    g, p = conv(g), conv(p)
    if not np.isfinite(g).any() or not np.isfinite(p).any():
        missing = "grasp" if not np.isfinite(g).any() else "push"
        return _inconclusive(claim, f"no seed has a {missing}-family hand error (no {missing} region to train on)",
                             rule)
    if arrays is not None and "step_t" in arrays:
        w = windows(arrays)
    else:
        b = float(t[0])
        L = float(t[-1] - t[0])
        w = {"early": (b, b + EARLY_FRAC * L), "late": (b + LATE_FRAC * L, b + L)}
    early = (t > t[0]) & (t < w["early"][1])
    if not early.any():
        early = np.zeros_like(t, bool)
        early[1] = True
    return t, g, p, early, t >= w["late"][0]


def _relative_fall(curve: np.ndarray, early: np.ndarray) -> np.ndarray:
    """Per seed: (error at the first point − mean error over ``early``) / error at the first point."""
    with np.errstate(invalid="ignore", divide="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)   # a seed without a family: all-NaN row → NaN, dropped
        return (curve[:, 0] - np.nanmean(curve[:, early], axis=1)) / curve[:, 0]


def hand_error_order(summary: dict, arrays: dict | None = None) -> Verdict:
    """Fig. 9.1: hand error falls earlier / faster for grasp than push; they meet near 3000."""
    curves = _hand_curves(summary, arrays, "lppa", "9.1", RULE_HAND)
    if isinstance(curves, Verdict):
        return curves
    t, g, p, early, late = curves
    fall_g, fall_p = _relative_fall(g, early), _relative_fall(p, early)
    with np.errstate(invalid="ignore", divide="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        gap = np.nanmean(np.abs(p[:, late] - g[:, late]) / (0.5 * (p[:, late] + g[:, late])), axis=1)
    ma, ca, n = t_interval(fall_g - fall_p)
    mb, cb, _ = t_interval(gap)
    v = combine([decide(ca, 0.0), decide(cb, MEET_REL_GAP, above=False)])
    nums = {"rel_fall_grasp_minus_push": _r(ma, 3), "rel_fall_ci": _r(ca, 3),
            "late_rel_gap": _r(mb, 3), "late_rel_gap_ci": _r(cb, 3), "seeds": n}
    return Verdict("9.1", v, nums, _r(ca, 3),
                   f"early relative fall grasp − push {ma:+.2f}; late relative gap {mb:.2f} (mean of {n} seeds)",
                   RULE_HAND)


RULE_HAND_LPPA = ("per seed, LPPA's (relative fall grasp − relative fall push, as in 9.1 part a) minus random "
                  "region choice's, paired by seed: > 0 on a 95 % t-interval (written 2026-12-21 before it was "
                  "computed: docs/results/multiverse/PREREGISTRATION.md)")


def hand_order_is_lppas(summary: dict, arrays: dict | None = None) -> Verdict:
    """Fig. 9.1 as the thesis explains it (§8.3: the grasp models had more samples): the faster fall of the
    grasp family's hand error is due to LPPA's sampling, i.e. larger under LPPA than under random choice."""
    curves = {}
    for name in ("lppa", "random"):
        c = _hand_curves(summary, arrays, name, "9.1-lppa", RULE_HAND_LPPA)
        if isinstance(c, Verdict):
            return c
        curves[name] = c
    gaps = {name: _relative_fall(c[1], c[3]) - _relative_fall(c[2], c[3]) for name, c in curves.items()}
    if gaps["lppa"].shape != gaps["random"].shape:
        return _inconclusive("9.1-lppa", "LPPA and random have different seed counts", RULE_HAND_LPPA)
    m, ci, n = t_interval(gaps["lppa"] - gaps["random"])
    ml, _, _ = t_interval(gaps["lppa"])
    mr, _, _ = t_interval(gaps["random"])
    nums = {"lppa_gap": _r(ml, 3), "random_gap": _r(mr, 3), "lppa_minus_random": _r(m, 3), "seeds": n}
    return Verdict("9.1-lppa", decide(ci, 0.0), nums, _r(ci, 3),
                   f"grasp − push relative fall: LPPA {ml:+.2f}, random {mr:+.2f}, paired difference {m:+.2f} "
                   f"(mean of {n} seeds)", RULE_HAND_LPPA)


RULE_FAR = ("LPPA: per seed, far-side share = share of interactions whose approach position lies beyond the "
            "object from the robot base (a_xy · û < 0, û = base→object); late (t ≥ b+0.8L) / bootstrap (uniform) "
            "share < 0.5 on a 95 % t-interval")


def far_side_share(actions: np.ndarray, object_xy=DEFAULT_OBJECT_XY) -> np.ndarray:
    """Per action: True when the approach position P = object − (x, y, z) is on the far side of the object."""
    u = np.asarray(object_xy, float)
    u = u / np.linalg.norm(u)
    return (np.asarray(actions)[..., :2] @ u) < 0


def far_side_die_out(summary: dict, arrays: dict, object_xy=DEFAULT_OBJECT_XY) -> Verdict:
    """§9.4: approaches from the far side of the object die out."""
    need = _missing(arrays, ["memory_actions", "step_t", "run_strategy", "run_seed"])
    if need:
        return _inconclusive("9.4", f"runs.npz lacks {need}", RULE_FAR)
    rows = strategy_rows(arrays, "lppa")
    if rows.size == 0:
        return _inconclusive("9.4", "no LPPA runs in this sweep", RULE_FAR)
    w = windows(arrays)
    far = far_side_share(np.asarray(arrays["memory_actions"])[rows], object_xy)   # (seeds, M)
    idx = np.arange(far.shape[1])
    boot = far[:, idx < w["b"]].mean(axis=1)
    late_sel = (idx >= w["late"][0]) & (idx < w["b"] + w["L"])
    late = far[:, late_sel].mean(axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        ratio = late / boot
    m, ci, n = t_interval(ratio, (0.0, math.inf))
    nums = {"far_share_bootstrap": _r(float(boot.mean()), 3), "far_share_late": _r(float(late.mean()), 3),
            "late_over_bootstrap": _r(m, 3), "seeds": n}
    return Verdict("9.4", decide(ci, FAR_SIDE_RATIO, above=False), nums, _r(ci, 3),
                   f"far-side share {nums['far_share_bootstrap']} in the bootstrap → {nums['far_share_late']} late "
                   f"(ratio {m:.2f}, mean of {n} LPPA seeds; rule < 0.5)", RULE_FAR)


# ---------------------------------------------------------------------------------------------------

CLAIMS: list[tuple[str, str, Callable]] = [
    ("7.2", "Fig. 7.2 / 8.1: two effect clusters; push ≈ 2 × grasp in the random phase", clusters_ratio),
    ("8.2", "Fig. 8.2 / 8.3: grasp-region splits happen before push-region splits", grasp_splits_first),
    ("8.7a", "Fig. 8.4 / 8.7a: grasp regions explored most after the bootstrap, push regions later",
     exploration_order),
    ("8.7b", "Fig. 8.7b: push LP overtakes grasp LP around t ≈ 2500", lp_crossover),
    ("8.8", "Fig. 8.8: LPPA's test error falls below variance-based splitting's after ≈ 1500 interactions",
     lppa_below_variance),
    ("8.8-falls", "Fig. 8.8: the error falls with more interactions for LPPA and variance-based splitting",
     error_falls),
    ("9.1", "Fig. 9.1: hand error falls earlier and faster for grasp than push; they meet near 3000",
     hand_error_order),
    ("9.1-lppa", "Fig. 9.1 as §8.3 explains it: grasp's faster fall is due to LPPA's sampling (LPPA's grasp − push "
     "gap above random region choice's)", hand_order_is_lppas),
    ("9.4", "§9.4: approaches from the far side of the object die out", far_side_die_out),
]


# Claims that a named world was calibrated against (docs/DESIGN.md, "The reference world"): on that world
# they are the calibration's target, not a finding, so their verdict reads "calibrated" (never "reproduced").
CALIBRATED = "calibrated"
CALIBRATED_CLAIMS = {"robot": ("7.2",)}


def calibration_label(v: Verdict, world: str | None) -> Verdict:
    """``v`` relabelled where ``world`` was calibrated against its claim: "calibrated" for a met target,
    "calibrated, off target (…)" otherwise."""
    if v.claim not in CALIBRATED_CLAIMS.get(world or "", ()):
        return v
    label = CALIBRATED if v.verdict == REPRODUCED else f"{CALIBRATED}, off target ({v.verdict})"
    note = f"calibration target of world '{world}' (docs/results/calibration/), not a finding: "
    return dataclasses.replace(v, verdict=label, explanation=note + v.explanation)


# ---------------------------------------------------------------------------------------------------
# runs too short, or with too few seeds, to judge a claim (docs/design/report.md, "Runs that cannot judge a
# claim").  Not part of any rule: the rules and their thresholds are unchanged; this says when a run cannot
# speak to the thesis's statement at all.

TOO_SHORT, TOO_FEW_SEEDS = "too short to judge", "too few seeds to judge"
# The smallest number of seeds at which the share-of-seeds rule (8.2, exact Clopper–Pearson) can decide
# either way (6 of 6 → [0.54, 1]; 0 of 6 → [0, 0.46]); at 6 seeds a Student-t interval is 1.47 × as wide as
# at the thesis's 10 for the same seed spread.  One number for every claim.
MIN_SEEDS = 6
# claim: (f, T): the rule's decisive window starts at b + f·L (a fraction of the run's loop) and must not
# start before the thesis's time T that the claim names.  Claims not listed name no time of the loop (7.2
# is decided on the bootstrap; 8.8-falls: "with more interactions").
THESIS_TIMES = {
    "8.2": (1.0, 3000),         # the split tree of Figs. 8.2 / 8.3 is the end of the thesis's 3000-interaction run
    "8.7a": (LATE_FRAC, 2500),  # push regions explored "later": after ≈ 2500 (LATE = [2500, 3000) in the thesis)
    "8.7b": (LATE_FRAC, 2500),  # push LP overtakes grasp LP around t ≈ 2500
    "8.8": (EARLY_FRAC, 1500),  # LPPA below variance "after ≈ 1500 interactions"
    "9.1": (LATE_FRAC, 2500),   # hand errors "meet near 3000" (LATE = [2500, 3000))
    "9.1-lppa": (EARLY_FRAC, 1500),  # the early fall (EARLY = [500, 1500) in the thesis)
    "9.4": (LATE_FRAC, 2500),   # far-side approaches have died out by the end of the run (LATE)
}


def needed_end(claim: str, b: int) -> int | None:
    """The interaction count a run with bootstrap ``b`` must reach to judge ``claim`` (None: any length):
    the smallest end t = b + L with b + f·L ≥ T (3000 for every timed claim at the thesis's b = 500)."""
    if claim not in THESIS_TIMES:
        return None
    f, T = THESIS_TIMES[claim]
    return max(b + 1, math.ceil(round(b + (T - b) / f, 6)))


def seed_count(summary: dict, arrays: dict) -> int | None:
    """Seeds of the sweep (distinct ``run_seed``; else the bootstrap's per-seed cluster sizes)."""
    if "run_seed" in arrays:
        return int(np.unique(np.asarray(arrays["run_seed"])).size)
    sizes = summary.get("bootstrap", {}).get("cluster_sizes", {}).get("grasp")
    return None if sizes is None else len(sizes)


def judgement_label(v: Verdict, summary: dict, arrays: dict) -> Verdict:
    """``v`` marked "too short to judge (…)" / "too few seeds to judge (…)" where this run cannot speak to
    its claim; the rule's own verdict stays in ``numbers["rule_verdict"]``."""
    why, label = [], None
    if "step_t" in arrays and np.asarray(arrays["step_t"]).size:
        b, L = timeline(arrays)
        need = needed_end(v.claim, b)
        if need is not None and b + L < need:
            f, T = THESIS_TIMES[v.claim]
            window = "the run's end" if f == 1.0 else f"its window t ≥ b + {f:g} L"
            why.append(f"needs t ≥ {need} ({window} must reach the thesis's t ≈ {T}); this run ends at t = {b + L}")
            label = TOO_SHORT
    seeds = seed_count(summary, arrays)
    if seeds is not None and seeds < MIN_SEEDS:
        why.append(f"needs ≥ {MIN_SEEDS} seeds; this run has {seeds}")
        label = label or TOO_FEW_SEEDS
    if label is None:
        return v
    reason = "; ".join(why)
    return dataclasses.replace(v, verdict=f"{label} ({reason})", numbers={**v.numbers, "rule_verdict": v.verdict},
                               explanation=f"On these data the rule gives {v.verdict}: {v.explanation}")


def judged(v: Verdict) -> bool:
    """False where ``judgement_label`` marked the verdict (the run cannot judge the claim)."""
    return not v.verdict.startswith((TOO_SHORT, TOO_FEW_SEEDS))


def all_verdicts(summary: dict, arrays: dict, world: str | None = None) -> list[tuple[str, str, Verdict]]:
    """(claim id, claim text, verdict) for every claim; a rule that raises gives 'inconclusive' with the error.
    ``world``: the sweep's named world (config.json), for the claims it was calibrated against.  Verdicts a
    run is too short or has too few seeds for are marked so (``judgement_label``)."""
    out = []
    for cid, text, fn in CLAIMS:
        try:
            v = fn(summary, arrays)
        except Exception as e:  # noqa: BLE001 - a broken input must not hide the other verdicts
            v = Verdict(cid, INCONCLUSIVE, {}, None, f"rule failed on these files: {type(e).__name__}: {e}")
        out.append((cid, text, judgement_label(calibration_label(v, world), summary, arrays)))
    return out
