"""The claims of Chs. 7–8 (Figs. 7.2–8.8): the bootstrap's two effect clusters, and the region learner's
splits, exploration order, learning-progress crossover and test error.  One pure function per claim, its
rule text beside it."""
from __future__ import annotations

import math

import numpy as np

from lppa_jax.labels import Family
from lppa_jax.results.verdicts.runs import (EARLY_FRAC, _families_present, _lppa_rows_with_both_families, _missing, late_errors_paired,
                                    strategy_rows, timeline, windows)
from lppa_jax.results.verdicts.stats import (INCONCLUSIVE, NOT_REPRODUCED, REPRODUCED, SHARE, _r, clopper_pearson, combine,
                                     decide, num, seeds, t_interval)
from lppa_jax.results.verdicts.verdict import Verdict, _inconclusive

RATIO_TARGET, RATIO_FACTOR = 2.0, 1.5   # "push ≈ 2 × grasp": ratio within a factor 1.5 of 2 → [1.33, 3]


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
                   f"push/grasp cluster sizes {ratio:.2f}× (geometric mean over {seeds(n)}; thesis ≈ 2×)", RULE_CLUSTERS,
                   interval_of="ratio_push_over_grasp")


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
    leads = [tp - tg for tg, tp in first]
    if any(d > 0 for d in leads) and any(d < 0 for d in leads):    # runs went opposite ways: no mean of them
        nums["grasp_lead_per_run"] = [_lead(tg, tp, end) for tg, tp in first]
    else:
        nums["mean_lead_interactions"] = _r(float(np.mean(leads)), 1)
    return Verdict("8.2", decide(ci, 0.5), nums, _r(ci, 3),
                   f"grasp split first in {k} of the {len(first)} LPPA runs that split"
                   + ("" if len(first) == n_both else f" (of {n_both} LPPA runs with both families)"), RULE_SPLITS,
                   interval_of="share_grasp_first")


def _lead(tg: int, tp: int, end: int):
    """How many interactions one run's first grasp split came before its first push split (negative: after);
    a family that never split (``end``) bounds it: "> 81" for a push that never split, "< −71" for a grasp."""
    if tp == end:
        return f"> {end - 1 - tg}"
    if tg == end:
        return f"< {num(tp - (end - 1), 'd')}"
    return tp - tg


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
                   f"grasp share early {mg:.2f}, push share late {mp:.2f} (mean of {seeds(n, 'LPPA')}; thesis > 0.5 both)",
                   RULE_EXPLORATION, interval_of="grasp_share_early")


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
                   f"push−grasp LP early {num(me, '+.4f')}, late {num(ml, '+.4f')} (mean of {seeds(n, 'LPPA')}; thesis < 0 "
                   f"then > 0)", RULE_LP, interval_of="D_late")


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
    if strategy_rows(arrays, "lppa").size == 0 or strategy_rows(arrays, "variance").size == 0:
        return _inconclusive("8.8", "the sweep lacks the lppa or the variance strategy", RULE_ERROR_BELOW)
    w = windows(arrays)
    if not (np.asarray(arrays["eval_t"]) >= w["b"] + EARLY_FRAC * w["L"]).any():
        return _inconclusive("8.8", "no evaluation after b + 0.4 L", RULE_ERROR_BELOW)
    _, ev, el = late_errors_paired(arrays, "variance", "lppa")     # contrast()'s two halves, once
    m, ci, n = t_interval(ev - el)
    nums = {"variance_minus_lppa": _r(m, 4), "lppa_error": _r(float(el.mean()), 4),
            "variance_error": _r(float(ev.mean()), 4), "seeds": n,
            "from_t": int(w["b"] + EARLY_FRAC * w["L"])}
    side = "below" if m > 0 else "above" if m < 0 else "equal to"
    return Verdict("8.8", decide(ci, 0.0), nums, _r(ci, 4),
                   f"after t = {nums['from_t']} LPPA's test error is {abs(m):.4f} scaled units {side} variance's: "
                   f"variance − LPPA = {num(m, '+.4f')}, mean of {seeds(n, 'paired')}", RULE_ERROR_BELOW,
                   interval_of="variance_minus_lppa")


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
                   f"error first→late: LPPA {_change(nums.get('lppa_drop'))}, variance "
                   f"{_change(nums.get('variance_drop'))} scaled units (mean over seeds; thesis: it falls for both)",
                   RULE_ERROR_FALLS, interval_of="lppa_drop")


def _change(drop: float | None) -> str:
    """A mean drop (first − late) in words: "fell by 0.03", "rose by 0.03" (a negative drop), "unchanged"."""
    if drop is None:
        return "not measured"
    return f"fell by {drop}" if drop > 0 else f"rose by {-drop}" if drop < 0 else "unchanged"
