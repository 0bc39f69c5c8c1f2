"""Figures of the thesis reproduced from sweep results (matplotlib, Agg backend; files only).

``draw_all(run_dir)`` redraws every figure into ``run_dir/figures/`` from config.json, summary.json and
runs.npz (``python -m experiments.plot DIR``).  A figure that cannot be drawn from the files is skipped
with a one-line reason, never faked.
"""
from __future__ import annotations

import dataclasses
from pathlib import Path

FIGURES = (  # (id, file name, module, function, thesis caption)
    ("7.2", "fig7_2_effect_clusters.png", "bootstrap", "fig_7_2", "effect clusters of the bootstrap"),
    ("8.1", "fig8_1_latent_initial_regions.png", "bootstrap", "fig_8_1", "latent space with the initial regions"),
    ("8.2", "fig8_2_split_tree.png", "tree", "fig_8_2", "split tree (one run)"),
    ("8.3", "fig8_3_leaf_regions.png", "tree", "fig_8_3", "leaf regions in latent space (one run)"),
    ("8.4", "fig8_4_region_frequencies.png", "exploration", "fig_8_4", "region frequencies over time (one run)"),
    ("8.5", "fig8_5_leaf_means_motor.png", "motor", "fig_8_5", "leaf-region means in motor space (one run)"),
    ("8.6", "fig8_6_snapshots.png", "motor", "fig_8_6", "robot at leaf-region means (one run)"),
    ("8.7", "fig8_7_family_share_lp.png", "exploration", "fig_8_7", "family frequencies and LP, mean ± std"),
    ("8.7c", "fig8_7c_gamma.png", "exploration", "fig_gamma", "γ per family over time, mean ± std (ours, beside 8.7)"),
    ("8.8", "fig8_8_test_error.png", "errors", "fig_8_8", "test error of the strategies, mean ± std"),
    ("9.1", "fig9_1_hand_error.png", "errors", "fig_9_1", "hand-trajectory error, grasp vs push"),
    ("9.4", "fig9_4_far_side.png", "exploration", "fig_9_4", "far-side approaches over time, per strategy"),
)


@dataclasses.dataclass
class FigureResult:
    fig: str
    file: str | None     # path relative to the sweep directory; None when skipped
    note: str            # what it shows, or why it was skipped
    caption: str

    @property
    def skipped(self) -> bool:
        return self.file is None


def draw_all(run_dir, only: tuple[str, ...] | None = None) -> list[FigureResult]:
    import importlib

    from lppa_jax.results.plots.common import Skip, load_run, plt

    run = load_run(run_dir)
    out_dir = Path(run_dir) / "figures"
    out_dir.mkdir(exist_ok=True)
    results = []
    for fid, name, module, func, caption in FIGURES:
        if only and fid not in only:
            continue
        fn = getattr(importlib.import_module(f"lppa_jax.results.plots.{module}"), func)
        try:
            note = fn(run, out_dir / name)
            results.append(FigureResult(fid, f"figures/{name}", note, caption))
        except Skip as e:
            plt.close("all")
            (out_dir / name).unlink(missing_ok=True)
            results.append(FigureResult(fid, None, f"skipped: {e}", caption))
    return results
