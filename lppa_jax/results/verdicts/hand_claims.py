"""The claims of Ch. 9: the hand model's error falls earlier for grasp than push and the two meet
(Fig. 9.1), that order is due to LPPA's sampling, and approaches from the far side of the object die out
(§9.4).  One pure function per claim, its rule text beside it."""
from __future__ import annotations

import warnings

import numpy as np

from lppa_jax.results.verdicts.runs import EARLY_FRAC, LATE_FRAC, _missing, strategy_rows, windows
from lppa_jax.results.verdicts.stats import AT_LEAST_ZERO, _r, combine, decide, num, seeds, t_interval
from lppa_jax.results.verdicts.verdict import Verdict, _inconclusive
from lppa_jax.worlds.robot.config import DEFAULT

MEET_REL_GAP = 0.25                # hand errors "meet": |push − grasp| / mean(push, grasp) < 25 %
FAR_SIDE_RATIO = 0.5               # "die out": late far-side share below half the uniform (bootstrap) share
DEFAULT_OBJECT_XY = tuple(DEFAULT.object_xy)    # the reference world's cylinder; robot base at the origin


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
    mb, cb, _ = t_interval(gap, AT_LEAST_ZERO)          # a relative gap is ≥ 0
    v = combine([decide(ca, 0.0), decide(cb, MEET_REL_GAP, above=False)])
    nums = {"rel_fall_grasp_minus_push": _r(ma, 3), "rel_fall_ci": _r(ca, 3),
            "late_rel_gap": _r(mb, 3), "late_rel_gap_ci": _r(cb, 3), "seeds": n}
    larger = "grasp's" if ma > 0 else "push's" if ma < 0 else "neither"
    return Verdict("9.1", v, nums, _r(ca, 3),
                   f"early relative fall grasp − push {num(ma, '+.2f')}, {larger} the larger; late relative gap "
                   f"{mb:.2f} (mean of {seeds(n)})", RULE_HAND, interval_of="rel_fall_grasp_minus_push")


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
                   f"grasp − push relative fall: LPPA {num(ml, '+.2f')}, random {num(mr, '+.2f')}, paired difference "
                   f"{num(m, '+.2f')} (mean of {seeds(n)})", RULE_HAND_LPPA, interval_of="lppa_minus_random")


RULE_FAR = ("LPPA: per seed, far-side share = share of interactions whose approach position lies beyond the "
            "object from the robot base (a_xy · û < 0, û = base→object); late (t ≥ b+0.8L) / bootstrap (uniform) "
            "share < 0.5 on a 95 % t-interval")


def far_side_share(actions: np.ndarray, object_xy=DEFAULT_OBJECT_XY) -> np.ndarray:
    """Per action: True when the approach position P = object − (x, y, z) is on the far side of the object."""
    u = np.asarray(object_xy, float)
    u = u / np.linalg.norm(u)
    return (np.asarray(actions)[..., :2] @ u) < 0


def far_side_rows(arrays: dict, rows: np.ndarray, object_xy=DEFAULT_OBJECT_XY) -> np.ndarray:
    """(rows, M) bool far-side flags of every memory row of the run rows ``rows``: from the actions, or from a
    compact evidence's ``memory_far_side`` (``lppa_jax.results.evidence``: flags at the reference object position)."""
    if "memory_actions" in arrays:
        return far_side_share(np.asarray(arrays["memory_actions"])[rows], object_xy)
    if tuple(object_xy) != tuple(DEFAULT_OBJECT_XY):
        raise ValueError(f"the evidence's far-side flags are for the object at {DEFAULT_OBJECT_XY}, not {object_xy}")
    return np.asarray(arrays["memory_far_side"])[rows]


def far_side_shares(arrays: dict, rows: np.ndarray, object_xy=DEFAULT_OBJECT_XY):
    """Per run row of ``rows``: (far-side share in the bootstrap, late, late / bootstrap), as the 9.4 rule
    reads them (late: t ≥ b + 0.8 L)."""
    w = windows(arrays)
    far = far_side_rows(arrays, rows, object_xy)                                  # (seeds, M)
    idx = np.arange(far.shape[1])
    boot = far[:, idx < w["b"]].mean(axis=1)
    late = far[:, (idx >= w["late"][0]) & (idx < w["b"] + w["L"])].mean(axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        return boot, late, late / boot


def far_side_die_out(summary: dict, arrays: dict, object_xy=DEFAULT_OBJECT_XY) -> Verdict:
    """§9.4: approaches from the far side of the object die out."""
    need = _missing(arrays, ["step_t", "run_strategy", "run_seed"])
    if "memory_actions" not in arrays and "memory_far_side" not in arrays:
        need.append("memory_actions")
    if need:
        return _inconclusive("9.4", f"runs.npz lacks {need}", RULE_FAR)
    rows = strategy_rows(arrays, "lppa")
    if rows.size == 0:
        return _inconclusive("9.4", "no LPPA runs in this sweep", RULE_FAR)
    boot, late, ratio = far_side_shares(arrays, rows, object_xy)
    m, ci, n = t_interval(ratio, AT_LEAST_ZERO)
    nums = {"far_share_bootstrap": _r(float(boot.mean()), 3), "far_share_late": _r(float(late.mean()), 3),
            "late_over_bootstrap": _r(m, 3), "seeds": n}
    boot_share, late_share = nums["far_share_bootstrap"], nums["far_share_late"]
    went = "rose" if late_share > boot_share else "fell" if late_share < boot_share else "stayed the same"
    return Verdict("9.4", decide(ci, FAR_SIDE_RATIO, above=False), nums, _r(ci, 3),
                   f"far-side share {went}: {boot_share} in the bootstrap, {late_share} late (ratio {m:.2f}, mean "
                   f"of {seeds(n, 'LPPA')}; rule < 0.5)", RULE_FAR, interval_of="late_over_bootstrap")
