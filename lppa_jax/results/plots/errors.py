"""Figs. 8.8 and 9.1: generalisation error of the strategies; hand-trajectory error."""
from __future__ import annotations

from lppa_jax.names import PURE_WORLDS
from lppa_jax.results.plots.common import STRATEGY_COLOURS, Run, Skip, band, plt, provenance, save
from lppa_jax.results.verdicts.stats import seeds
from lppa_jax.results.plots.hand import plot_hand_error


def fig_8_8(run: Run, path) -> str:
    strat = run.summary.get("strategies", {})
    have = {n: s["test_error"] for n, s in strat.items() if s.get("test_error", {}).get("t")}
    if not have:
        raise Skip("summary.json has no test_error")
    fig, ax = plt.subplots(figsize=(6.0, 3.6))
    for n, e in have.items():
        band(ax, e["t"], e["mean"], e["std"], STRATEGY_COLOURS.get(n, None), f"{n} ({seeds(len(e['per_seed']))})")
    ax.set_xlabel("interactions"), ax.set_ylabel("held-out effect error (scaled units)")
    ax.set_title("generalisation error, mean ± std (Fig. 8.8)", fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    analytic = run.config.get("world") in PURE_WORLDS
    save(fig, path, provenance(run),
         caption="error: distance between predicted and observed effect, each component in units of the default "
         "tolerance;\nthis analytic world has no physical units" if analytic else
         "error: distance between predicted and observed effect, each component in its unit: "
         "position in object radii,\ntilt in the tilt that moves the object's rim by one radius "
         "(reference world: 3.5 cm and 0.51 rad; lppa_jax/effects.py)")
    return ", ".join(have)


def fig_9_1(run: Run, path) -> str:
    he = run.summary.get("strategies", {}).get("lppa", {}).get("hand_error", {})
    if not he.get("t"):
        raise Skip("summary.json strategies.lppa.hand_error is empty (no hand error recorded by this sweep)")
    plot_hand_error(he, path, provenance(run), title="Hand forward model, LPPA (Fig. 9.1)",
                    physical=run.config.get("world") not in PURE_WORLDS)
    return "LPPA runs"
