"""Figs. 8.2 and 8.3: the split tree and the leaf regions in latent space (single run)."""
from __future__ import annotations

import matplotlib.patches as mpatches
import numpy as np

from lppa_jax.results.plots.common import FAMILY_COLOURS, FAMILY_NAMES, Run, plt, provenance, save

SPLIT_KEYS = ("split_t", "split_parent", "split_dim", "split_value", "split_family", "split_children", "split_n",
              "region_used", "region_parent", "region_family", "region_leaf", "region_born")


def _splits(run: Run, r: int) -> list[dict]:
    a = run.arrays
    n = int(a["split_n"][r])
    return [dict(t=int(a["split_t"][r, i]) + 1, parent=int(a["split_parent"][r, i]), dim=int(a["split_dim"][r, i]),
                 value=float(a["split_value"][r, i]), children=[int(c) for c in a["split_children"][r, i]])
            for i in range(n)]


def fig_8_2(run: Run, path) -> str:
    run.need(*SPLIT_KEYS)
    r = run.single_run()
    a = run.arrays
    used = np.flatnonzero(a["region_used"][r])
    children = {int(i): [] for i in used}
    info = {s["children"][0]: s for s in _splits(run, r)} | {s["children"][1]: s for s in _splits(run, r)}
    roots = [int(i) for i in used if a["region_parent"][r, i] < 0]
    for i in used:
        p = int(a["region_parent"][r, i])
        if p >= 0:
            children[p].append(int(i))
    pos, depth = {}, {}
    leaves = [0]

    def place(i, d):
        depth[i] = d
        if not children[i]:
            pos[i] = leaves[0]
            leaves[0] += 1
        else:
            for c in children[i]:
                place(c, d + 1)
            pos[i] = np.mean([pos[c] for c in children[i]])

    for i in roots:
        place(i, 1)
    n_leaf = max(leaves[0], 1)
    max_d = max(depth.values(), default=1)
    fig, ax = plt.subplots(figsize=(max(4.0, 1.3 * n_leaf), 1.0 + 1.0 * max_d))
    ax.plot([np.mean([pos[i] for i in roots])], [0], "ks")
    ax.text(np.mean([pos[i] for i in roots]), 0, " root", va="center", fontsize=7)
    for i in used:
        i = int(i)
        p = int(a["region_parent"][r, i])
        px, py = (np.mean([pos[j] for j in roots]), 0) if p < 0 else (pos[p], depth[p])
        ax.plot([px, pos[i]], [-py, -depth[i]], "k-", lw=0.8)
    for i in used:
        i = int(i)
        fam = int(a["region_family"][r, i])
        s = info.get(i)
        label = f"{i}\n{FAMILY_NAMES[fam]}" if s is None else \
            f"{i}\nd{s['dim'] + 1} {'<' if i == s['children'][0] else '≥'} {s['value']:.2f}\nt={s['t']}"
        ax.text(pos[i], -depth[i], label, ha="center", va="center", fontsize=6.5,
                bbox=dict(boxstyle="round", fc="white", ec=FAMILY_COLOURS[fam], lw=1.5 if a["region_leaf"][r, i] else 0.8))
    ax.set_xlim(-0.7, n_leaf - 0.3)
    ax.set_ylim(-max_d - 0.6, 0.5)
    ax.axis("off")
    ax.set_title(f"split tree, LPPA seed {int(a['run_seed'][r])} (Fig. 8.2)", fontsize=9)
    save(fig, path, provenance(run))
    return f"{len(_splits(run, r))} splits; box colour = family, label = region, cut (dimension, value), time"


def fig_8_3(run: Run, path) -> str:
    run.need(*SPLIT_KEYS, "region_lo", "region_hi", "memory_latent", "memory_family")
    r = run.single_run()
    a = run.arrays
    fig, ax = plt.subplots(figsize=(5.0, 4.0))
    z, fam = a["memory_latent"][r], a["memory_family"][r]
    for f in (0, 1):
        m = fam == f
        ax.scatter(z[m, 0], z[m, 1], s=2, c=FAMILY_COLOURS[f], alpha=0.3)
    leaves = np.flatnonzero(a["region_leaf"][r] & a["region_used"][r])
    for i in leaves:
        lo, hi = a["region_lo"][r, i], a["region_hi"][r, i]
        ax.add_patch(mpatches.Rectangle(lo, *(hi - lo), fill=False, ec=FAMILY_COLOURS[int(a["region_family"][r, i])],
                                        lw=1.2, ls="--"))
        ax.text(*(0.5 * (lo + hi)), str(int(i)), ha="center", va="center", fontsize=7,
                bbox=dict(boxstyle="square", fc="white", ec="k", lw=0.5))
    ax.set_xlabel("latent 1"), ax.set_ylabel("latent 2")
    ax.set_title(f"leaf regions, LPPA seed {int(a['run_seed'][r])} (Fig. 8.3)", fontsize=9)
    save(fig, path, provenance(run))
    return f"{leaves.size} leaf regions (dashed boxes); points = all interactions of the run"
