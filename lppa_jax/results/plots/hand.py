"""Fig. 9.1: held-out hand-trajectory prediction error along the developmental timeline, grasp vs push."""
from __future__ import annotations

import os
import warnings

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from lppa_jax.results.plots.common import save  # noqa: E402
from lppa_jax.results.verdicts.stats import seeds  # noqa: E402

# The thesis's colours: green for grasping, red for pushing (Fig. 9.1 caption).
FAMILY_COLOURS = {"grasp": "tab:green", "push": "tab:red"}


def _as_array(values) -> np.ndarray:
    return np.array([np.nan if v is None else v for v in values], dtype=np.float64)


def plot_hand_error(hand_error_summary: dict, path: str | os.PathLike, line: str, title: str | None = None,
                    physical: bool = True) -> None:
    """Draw hand error (cm; ``physical=False``: in the world's own units, for an analytic world, which has no
    cm) vs interactions, grasp vs push, mean ± std over seeds, into ``path``; ``line``: its provenance along
    the bottom edge (a sweep's figure passes ``plots.common.provenance(run)``).

    ``hand_error_summary`` is the ``hand_error`` entry of summary.json (``hand_model.hand_error_summary``):
    keys ``t``, ``grasp``, ``push``, ``per_seed_grasp``, ``per_seed_push``; the std band is computed from
    the per-seed lists (``grasp_std`` / ``push_std`` are used when those are absent).
    """
    t = np.asarray(hand_error_summary["t"], dtype=np.float64)
    fig, ax = plt.subplots(figsize=(6.0, 3.8))
    for family, colour in FAMILY_COLOURS.items():
        per_seed = hand_error_summary.get(f"per_seed_{family}")
        if per_seed:
            runs = np.array([_as_array(row) for row in per_seed])
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)  # a point with no finite seed: NaN
                mean, std = np.nanmean(runs, axis=0), np.nanstd(runs, axis=0)
            n_seeds = runs.shape[0]
        else:
            mean = _as_array(hand_error_summary[family])
            std = _as_array(hand_error_summary.get(f"{family}_std", [0.0] * len(t)))
            n_seeds = None
        label = family if n_seeds is None else f"{family} (mean ± std, {seeds(n_seeds)})"
        scale = 100.0 if physical else 1.0
        ax.plot(t, scale * mean, "o-", color=colour, label=label, markersize=3)
        ax.fill_between(t, scale * (mean - std), scale * (mean + std), color=colour, alpha=0.2, linewidth=0)
    ax.set_xlabel("interactions")
    ax.set_ylabel("held-out trajectory error " + ("(cm)" if physical else "(world units)"))
    ax.set_ylim(bottom=0)
    ax.set_title(title or "Hand forward model (Fig. 9.1)")
    ax.grid(alpha=0.3)
    ax.legend()
    save(fig, path, line, dpi=120)
