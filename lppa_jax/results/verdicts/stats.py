"""The verdict words and the statistics every rule decides on: the 95 % Student-t interval over seeds
(``t_interval``), the exact Clopper–Pearson interval of a share of seeds (``clopper_pearson``), the three-way
decision against a threshold (``decide``) and the combination of a claim's parts (``combine``)."""
from __future__ import annotations

import math

import numpy as np

REPRODUCED, NOT_REPRODUCED, INCONCLUSIVE = "reproduced", "not reproduced", "inconclusive"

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
AT_LEAST_ZERO = (0.0, math.inf)   # the range of a ratio or a relative gap


def seeds(n: int, kind: str = "") -> str:
    """"1 seed", "3 LPPA seeds": a count of seeds in words."""
    return " ".join(w for w in (str(n), kind, "seed" if n == 1 else "seeds") if w)


def num(x, spec: str = ".4g") -> str:
    """``x`` formatted by ``spec`` for prose, its minus sign "−" (U+2212), as every report line writes it."""
    return format(x, spec).replace("-", "−")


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

