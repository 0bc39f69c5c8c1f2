"""Figs. 8.4 and 8.7: region / family exploration frequencies and learning progress."""
from __future__ import annotations

import numpy as np

from lppa_jax.results.plots.common import FAMILY_COLOURS, FAMILY_NAMES, Run, Skip, band, plt, provenance, save
from lppa_jax.results.verdicts.stats import seeds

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
    save(fig, path, provenance(run))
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
    physical = physical_grasp_share(run.arrays, "lppa", len(fs["t"]))
    if physical is not None:
        ax1.plot(fs["t"], physical, "--", color=FAMILY_COLOURS[1], lw=1.2, label="object lifted (physical grasp)")
    ax1.set_title("(a) exploration frequencies (Fig. 8.7a)", fontsize=9)
    ax1.set_ylabel("share of interactions"), ax1.set_xlabel("interactions")
    ax2.set_title("(b) learning progress (Fig. 8.7b)", fontsize=9)
    ax2.set_ylabel("mean LP of the family's regions"), ax2.set_xlabel("interactions")
    ax2.axhline(0, color="k", lw=0.5)
    n_seeds = len(s.get("test_error", {}).get("per_seed", [])) or "?"
    for ax in (ax1, ax2):
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, title=f"LPPA, mean ± std, {seeds(n_seeds)}", title_fontsize=7)
    save(fig, path, provenance(run),
         caption="(a) solid: share drawn from each family's regions; dashed: share that lifted the object.\n"
         "(b) LP < 0: that family's predictions are becoming less accurate; a leaf with negative LP is chosen "
         "mostly by ε, so a family mean can stay below 0 (eq. 6.1)")
    return ("from summary.json family_share and lp (windows of one chunk); the dashed line is the physical grasp share "
            "of LPPA's interactions (runs.npz memory_effect: lifted > 5 cm)")


def physical_grasp_share(arrays, strategy: str, n_windows: int):
    """(W,) mean over a strategy's runs of the share of loop interactions per window (one chunk each, as
    summary.json's family_share) that lifted the object; None when runs.npz lacks what it needs."""
    from lppa_jax.outcome import GRASP_LIFT_M
    from lppa_jax.results.verdicts import strategy_rows

    need = ("memory_effect", "memory_valid", "step_t", "run_strategy", "run_seed")
    if arrays is None or any(k not in arrays for k in need) or n_windows < 1:
        return None
    try:
        rows = strategy_rows(arrays, strategy)
    except KeyError:
        return None
    if rows.size == 0:
        return None
    st = np.asarray(arrays["step_t"])
    loop = slice(int(st[0]), int(st[0]) + st.size)
    lifted = np.asarray(arrays["memory_effect"])[rows, loop, 2] > GRASP_LIFT_M
    valid = np.asarray(arrays["memory_valid"])[rows, loop]
    edges = np.linspace(0, st.size, n_windows + 1).round().astype(int)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.asarray([(lifted[:, a:b] & valid[:, a:b]).sum() / valid[:, a:b].sum() for a, b in zip(edges[:-1], edges[1:])])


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
    sign = g.get("lp_chosen_sign")
    ax.set_ylim(-0.02, 1.02)
    ax.set_xlabel("interactions"), ax.set_ylabel("share of loop predictions correct")
    ax.set_title("(c) γ per family: correct predictions per window", fontsize=9)
    ax.grid(alpha=0.3)
    n_seeds = len(s.get("test_error", {}).get("per_seed", [])) or "?"
    ax.legend(fontsize=7, title=f"LPPA, mean ± std, {seeds(n_seeds)}", title_fontsize=7)
    chosen = (f"chosen region's LP > 0 / = 0 / < 0 at {sign['positive']:.0%} / {sign['zero']:.0%} / "
              f"{sign['negative']:.0%} of selections" if sign else
              f"some leaf's LP ≠ 0 at {lp_share:.1%} of selections" if lp_share is not None else "")
    note = (f"tolerance {tol['pos_tol_m'] * 100:.1f} cm, {tol['tilt_tol_rad']:.2f} rad tilt; " if tol else "") + chosen
    if note:
        ax.text(0.01, 0.99, note, transform=ax.transAxes, fontsize=6.5, va="top")
    save(fig, path, provenance(run))
    return "from summary.json gamma (windows of one chunk): " + (note or "no tolerance recorded")


def fig_9_4(run: Run, path) -> str:
    """§9.4: the share of approaches from the far side of the object, over the whole memory (the bootstrap's
    uniform actions, then the loop), per strategy, beside the rule's line (half the bootstrap's share)."""
    from lppa_jax.results.plots.common import STRATEGY_COLOURS
    from lppa_jax.results.verdicts import FAR_SIDE_RATIO, far_side_share, strategy_rows

    run.need("memory_actions", "run_strategy", "step_t")
    actions = np.asarray(run.arrays["memory_actions"])
    b, M = run.n_bootstrap, actions.shape[1]
    edges = np.unique(np.concatenate([np.arange(0, b, WINDOW), [b], np.arange(b, M, WINDOW), [M]]))
    fig, ax = plt.subplots(figsize=(6.0, 3.6))
    boot_share = None
    for name in run.summary.get("strategies", {}):
        rows = strategy_rows(run.arrays, name)
        if rows.size == 0:
            continue
        far = far_side_share(actions[rows]).astype(float)                         # (seeds, M)
        per = np.stack([far[:, lo:hi].mean(axis=1) for lo, hi in zip(edges[:-1], edges[1:])], axis=1)
        band(ax, (edges[:-1] + edges[1:]) / 2, per.mean(axis=0), per.std(axis=0), STRATEGY_COLOURS.get(name),
             f"{name} ({seeds(rows.size)})")
        if name == "lppa":
            boot_share = float(far[:, :b].mean())
    ax.axvline(b, color="k", lw=0.5)
    if boot_share is not None:
        ax.axhline(FAR_SIDE_RATIO * boot_share, color=STRATEGY_COLOURS["lppa"], lw=0.8, ls=":",
                   label=f"rule: {FAR_SIDE_RATIO:g} × LPPA's bootstrap share")
    ax.set_ylim(0, 1)
    ax.set_xlabel("interactions"), ax.set_ylabel(f"far-side share per {WINDOW} interactions")
    ax.set_title("approaches from the far side of the object (§9.4), mean ± std", fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    save(fig, path, provenance(run),
         caption="far side: the approach position lies beyond the object as seen from the robot's base;\n"
         "left of the vertical line: the bootstrap's uniform actions")
    return f"windows of {WINDOW} interactions of each run's memory"
