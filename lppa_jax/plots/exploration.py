"""Figs. 8.4 and 8.7: region / family exploration frequencies and learning progress."""
from __future__ import annotations

import numpy as np

from lppa_jax.plots.common import FAMILY_COLOURS, FAMILY_NAMES, Run, Skip, band, plt, save

WINDOW = 100


def fig_8_4(run: Run, path) -> str:
    run.need("step_t", "step_region", "region_used", "region_family")
    r = run.single_run()
    a = run.arrays
    st, reg = a["step_t"], a["step_region"][r]
    ends = np.arange(WINDOW, st.size + 1, WINDOW)
    fig, ax = plt.subplots(figsize=(6.0, 3.6))
    for i in np.flatnonzero(a["region_used"][r]):
        freq = np.array([(reg[e - WINDOW:e] == i).mean() for e in ends])
        if not freq.any():
            continue
        ax.plot(st[0] + ends, freq, "-o", ms=2.5, color=FAMILY_COLOURS[int(a["region_family"][r, i])], lw=1)
        k = int(np.argmax(freq))
        ax.text(st[0] + ends[k], freq[k], str(int(i)), fontsize=6)
    ax.set_xlabel("interactions"), ax.set_ylabel(f"share of the last {WINDOW} interactions")
    ax.set_title(f"region frequencies, LPPA seed {int(a['run_seed'][r])} (Fig. 8.4; red push, green grasp)",
                 fontsize=9)
    ax.grid(alpha=0.3)
    save(fig, path)
    return f"windows of {WINDOW} interactions; a region's frequency counts the steps that selected it"


def fig_8_7(run: Run, path) -> str:
    s = run.summary.get("strategies", {}).get("lppa")
    if not s or not s.get("family_share", {}).get("t"):
        raise Skip("summary.json lacks strategies.lppa.family_share")
    fs, lp = s["family_share"], s.get("lp", {})
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(9.0, 3.4))
    for f in (0, 1):
        n = FAMILY_NAMES[f]
        band(ax1, fs["t"], fs[n], fs[f"{n}_std"], FAMILY_COLOURS[f], n)
        if lp.get("t"):
            band(ax2, lp["t"], lp[n], lp[f"{n}_std"], FAMILY_COLOURS[f], n)
    ax1.set_title("(a) exploration frequencies (Fig. 8.7a)", fontsize=9)
    ax1.set_ylabel("share of interactions"), ax1.set_xlabel("interactions")
    ax2.set_title("(b) learning progress (Fig. 8.7b)", fontsize=9)
    ax2.set_ylabel("mean LP of the family's regions"), ax2.set_xlabel("interactions")
    ax2.axhline(0, color="k", lw=0.5)
    n_seeds = len(s.get("test_error", {}).get("per_seed", [])) or "?"
    for ax in (ax1, ax2):
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, title=f"LPPA, mean ± std, {n_seeds} seeds", title_fontsize=7)
    save(fig, path)
    return "from summary.json family_share and lp (windows of one chunk)"


def fig_gamma(run: Run, path) -> str:
    """γ per family over time (ours, beside Fig. 8.7): did LP have anything to work with?"""
    s = run.summary.get("strategies", {}).get("lppa")
    g = (s or {}).get("gamma", {})
    if not g.get("t"):
        raise Skip("summary.json lacks strategies.lppa.gamma")
    fig, ax = plt.subplots(figsize=(5.4, 3.4))
    for f in (0, 1):
        n = FAMILY_NAMES[f]
        mean = np.asarray([np.nan if v is None else v for v in g[n]], float)
        std = np.asarray([np.nan if v is None else v for v in g[f"{n}_std"]], float)
        share = g.get("correct_share", {}).get(n)
        band(ax, g["t"], mean, std, FAMILY_COLOURS[f], n if share is None else f"{n} (loop: {share:.1%} correct)")
    tol = g.get("tolerance", {})
    lp_share = g.get("lp_nonzero_share")
    ax.set_ylim(-0.02, 1.02)
    ax.set_xlabel("interactions"), ax.set_ylabel("share of loop predictions correct")
    ax.set_title("(c) γ per family: correct predictions per window", fontsize=9)
    ax.grid(alpha=0.3)
    n_seeds = len(s.get("test_error", {}).get("per_seed", [])) or "?"
    ax.legend(fontsize=7, title=f"LPPA, mean ± std, {n_seeds} seeds", title_fontsize=7)
    note = (f"tolerance {tol['pos_tol_m'] * 100:.1f} cm, {tol['rot_tol_rad']:.2f} rad tilt; " if tol else "") + (
        f"LP ≠ 0 at {lp_share:.1%} of selections" if lp_share is not None else "")
    if note:
        ax.text(0.01, 0.99, note, transform=ax.transAxes, fontsize=6.5, va="top")
    save(fig, path)
    return "from summary.json gamma (windows of one chunk): " + (note or "no tolerance recorded")
