"""Figs. 7.2 and 8.1: the bootstrap's effect clusters and the latent space with the initial regions."""
from __future__ import annotations

import matplotlib.patches as mpatches
import numpy as np

from lppa_jax.results.plots.common import FAMILY_COLOURS, FAMILY_NAMES, Run, Skip, plt, provenance, save


def fig_7_2(run: Run, path) -> str:
    """Object displacement of the bootstrap interactions of the single run's seed, coloured by cluster."""
    run.need("memory_effect", "memory_family", "step_t")
    r, b = run.single_run(), run.n_bootstrap
    d = run.arrays["memory_effect"][r, :b, :3]
    lab = run.arrays["memory_family"][r, :b]
    fig = plt.figure(figsize=(8.5, 3.6))
    ax = fig.add_subplot(1, 2, 1, projection="3d")
    ax2 = fig.add_subplot(1, 2, 2)
    for f in (-1, 0, 1):
        m = lab == f
        if not m.any():
            continue
        ax.scatter(d[m, 0], d[m, 1], d[m, 2], s=5, c=FAMILY_COLOURS[f], label=f"{FAMILY_NAMES[f]} ({m.sum()})")
        ax2.scatter(np.linalg.norm(d[m, :2], axis=1), d[m, 2], s=5, c=FAMILY_COLOURS[f])
    ax.set_xlabel("Δx (m)"), ax.set_ylabel("Δy (m)"), ax.set_zlabel("Δz (m)")
    ax.legend(loc="upper left", fontsize=7)
    ax.set_title("effect clusters (Fig. 7.2)", fontsize=9)
    ax2.set_xlabel("horizontal displacement (m)"), ax2.set_ylabel("Δz (m)")
    ax2.set_title(f"seed {int(run.arrays['run_seed'][r])}, {b} bootstrap interactions", fontsize=9)
    save(fig, path, provenance(run))
    return "colour = spectral cluster (misses/invalid grey, not clustered)"


def fig_8_1(run: Run, path) -> str:
    """Bootstrap interactions in the 2D latent space with the two initial regions' boxes."""
    run.need("memory_latent", "memory_family", "region_lo", "region_hi", "region_parent", "region_used",
             "region_family", "step_t")
    r, b = run.single_run(), run.n_bootstrap
    z = run.arrays["memory_latent"][r, :b]
    lab = run.arrays["memory_family"][r, :b]
    fig, ax = plt.subplots(figsize=(5.0, 4.0))
    for f in (0, 1):
        m = lab == f
        ax.scatter(z[m, 0], z[m, 1], s=5, c=FAMILY_COLOURS[f], label=f"{FAMILY_NAMES[f]} ({m.sum()})")
    roots = np.flatnonzero(run.arrays["region_used"][r] & (run.arrays["region_parent"][r] < 0))
    if roots.size == 0:
        raise Skip("no initial region in runs.npz (region_parent has no root)")
    for i in roots:
        lo, hi = run.arrays["region_lo"][r, i], run.arrays["region_hi"][r, i]
        ax.add_patch(mpatches.Rectangle(lo, *(hi - lo), fill=False, ec="k", lw=1.2))
        ax.text(lo[0], hi[1], f" {FAMILY_NAMES[int(run.arrays['region_family'][r, i])]} region", fontsize=7,
                va="bottom")
    ax.set_xlabel("latent 1 (LDA discriminant)"), ax.set_ylabel("latent 2")
    ax.set_title("initial regions in latent space (Fig. 8.1)", fontsize=9)
    ax.legend(fontsize=7)
    save(fig, path, provenance(run))
    return "black boxes = initial regions (latent bounding boxes of the clusters)"
