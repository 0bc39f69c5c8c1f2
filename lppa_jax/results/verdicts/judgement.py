"""The claims' table and what a verdict finally reads: "calibrated" on the world calibrated against a claim
(``calibration_label``), "too short / too few seeds to judge" where a run cannot speak to it
(``judgement_label``, ``needed_end``, ``seed_count``, ``judged``), and every claim's verdict (``all_verdicts``)."""
from __future__ import annotations

import dataclasses
import math
from typing import Callable

import numpy as np

from lppa_jax.results.verdicts.hand_claims import far_side_die_out, hand_error_order, hand_order_is_lppas
from lppa_jax.results.verdicts.region_claims import (clusters_ratio, error_falls, exploration_order, grasp_splits_first,
                                             lp_crossover, lppa_below_variance)
from lppa_jax.results.verdicts.runs import EARLY_FRAC, LATE_FRAC, timeline
from lppa_jax.results.verdicts.stats import INCONCLUSIVE, REPRODUCED
from lppa_jax.results.verdicts.verdict import Verdict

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
    its claim, each (label, reason) also apart in ``unjudged`` (the report's legend gives each reason once);
    the rule's own verdict stays in ``numbers["rule_verdict"]``."""
    why = []
    if "step_t" in arrays and np.asarray(arrays["step_t"]).size:
        b, L = timeline(arrays)
        need = needed_end(v.claim, b)
        if need is not None and b + L < need:
            f, T = THESIS_TIMES[v.claim]
            window = "the run's end" if f == 1.0 else f"its window t ≥ b + {f:g} L"
            why.append((TOO_SHORT, f"needs t ≥ {need}: {window} must reach the thesis's t ≈ {T}, and this run "
                                   f"ends at t = {b + L}"))
    seeds = seed_count(summary, arrays)
    if seeds is not None and seeds < MIN_SEEDS:
        why.append((TOO_FEW_SEEDS, f"needs ≥ {MIN_SEEDS} seeds, and this run has {seeds}"))
    if not why:
        return v
    reason = "; ".join(text for _, text in why)
    return dataclasses.replace(v, verdict=f"{why[0][0]} ({reason})", numbers={**v.numbers, "rule_verdict": v.verdict},
                               explanation=f"On these data the rule gives {v.verdict}: {v.explanation}",
                               unjudged=tuple(why))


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
