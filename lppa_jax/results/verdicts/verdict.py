"""The :class:`Verdict` record every rule returns, and the inconclusive one a rule returns when it cannot test
its claim."""
from __future__ import annotations

import dataclasses

from lppa_jax.results.verdicts.stats import INCONCLUSIVE


@dataclasses.dataclass(frozen=True)
class Verdict:
    claim: str                     # short id, e.g. "8.8"
    verdict: str                   # reproduced | not reproduced | inconclusive; "too short to judge (…)" /
                                   # "too few seeds to judge (…)" where the run cannot (judgement_label)
    numbers: dict                  # the number(s) it rests on
    interval: tuple | None         # 95 % interval over seeds of the main number (None where none applies)
    explanation: str               # one line
    rule: str = ""                 # the rule, one line
    interval_of: str = ""          # the key in ``numbers`` of the number ``interval`` is the interval of
    unjudged: tuple = ()           # (label, reason) pairs where the run cannot judge the claim (judgement_label)

    def as_dict(self) -> dict:
        return dataclasses.asdict(self)


def _inconclusive(claim, why, rule, numbers=None) -> Verdict:
    return Verdict(claim, INCONCLUSIVE, numbers or {}, None, why, rule)
