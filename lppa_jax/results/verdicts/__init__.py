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

Layout: ``stats`` (the verdict words, intervals, ``decide``, ``combine``), ``verdict`` (the :class:`Verdict`
record), ``runs`` (reading runs.npz: timeline, windows, a point's or a strategy's rows), ``region_claims``
(Chs. 7–8), ``hand_claims`` (Ch. 9), ``judgement`` (the claims' table, calibration and judgement labels,
``all_verdicts``).  Every name is re-exported here: ``from lppa_jax import verdicts; verdicts.X``.
"""
from __future__ import annotations

from lppa_jax.names import STRATEGY_IDS  # every strategy, peers included
from lppa_jax.results.verdicts.hand_claims import (DEFAULT_OBJECT_XY, FAR_SIDE_RATIO, MEET_REL_GAP, RULE_FAR, RULE_HAND,
                                           RULE_HAND_LPPA, far_side_die_out, far_side_share, far_side_shares,
                                           hand_error_order, hand_order_is_lppas)
from lppa_jax.results.verdicts.judgement import (CALIBRATED, CALIBRATED_CLAIMS, CLAIMS, MIN_SEEDS, THESIS_TIMES,
                                         TOO_FEW_SEEDS, TOO_SHORT, all_verdicts, calibration_label, judged,
                                         judgement_label, needed_end, seed_count)
from lppa_jax.results.verdicts.region_claims import (RATIO_FACTOR, RATIO_TARGET, RULE_CLUSTERS, RULE_ERROR_BELOW,
                                             RULE_ERROR_FALLS, RULE_EXPLORATION, RULE_LP, RULE_SPLITS,
                                             clusters_ratio, error_falls, exploration_order, grasp_splits_first,
                                             lp_crossover, lppa_below_variance)
from lppa_jax.results.verdicts.runs import EARLY_FRAC, LATE_FRAC, NOT_PER_RUN, point_arrays, strategy_rows, timeline, windows
from lppa_jax.results.verdicts.stats import (AT_LEAST_ZERO, INCONCLUSIVE, NOT_REPRODUCED, REPRODUCED, SHARE, _r,
                                     clopper_pearson, combine, decide, num, seeds, t_interval, t_quantile)
from lppa_jax.results.verdicts.verdict import Verdict

__all__ = [
    "STRATEGY_IDS",
    # stats
    "REPRODUCED", "NOT_REPRODUCED", "INCONCLUSIVE", "SHARE", "AT_LEAST_ZERO", "num", "seeds", "t_quantile", "t_interval", "clopper_pearson",
    "decide", "combine", "_r",
    # verdict
    "Verdict",
    # runs
    "EARLY_FRAC", "LATE_FRAC", "NOT_PER_RUN", "timeline", "windows", "point_arrays", "strategy_rows",
    # region_claims
    "RATIO_TARGET", "RATIO_FACTOR", "RULE_CLUSTERS", "RULE_SPLITS", "RULE_EXPLORATION", "RULE_LP",
    "RULE_ERROR_BELOW", "RULE_ERROR_FALLS", "clusters_ratio", "grasp_splits_first", "exploration_order",
    "lp_crossover", "lppa_below_variance", "error_falls",
    # hand_claims
    "MEET_REL_GAP", "FAR_SIDE_RATIO", "DEFAULT_OBJECT_XY", "RULE_HAND", "RULE_HAND_LPPA", "RULE_FAR",
    "hand_error_order", "hand_order_is_lppas", "far_side_share", "far_side_shares", "far_side_die_out",
    # judgement
    "CLAIMS", "CALIBRATED", "CALIBRATED_CLAIMS", "calibration_label", "TOO_SHORT", "TOO_FEW_SEEDS", "MIN_SEEDS",
    "THESIS_TIMES", "needed_end", "seed_count", "judgement_label", "judged", "all_verdicts",
]
