"""report.md of a sweep directory: each thesis claim beside our figure, with the verdict and the
numbers computed by lppa_jax.results.verdicts — no text about results is written by hand here."""
from __future__ import annotations

import json
from pathlib import Path

from lppa_jax.results import verdicts as V

# which of our figures each claim is judged beside (ids of lppa_jax.results.plots.FIGURES)
CLAIM_FIGURES = {"7.2": ("7.2", "8.1"), "8.2": ("8.2", "8.3"), "8.7a": ("8.4", "8.7"), "8.7b": ("8.7", "8.7c"),
                 "8.8": ("8.8",), "8.8-falls": ("8.8",), "9.1": ("9.1",), "9.1-lppa": ("9.1",), "9.4": ("9.4",)}
# what the reader of Fig. 8.7b needs to read its sign (eq. 6.1, lppa_jax/progress.py)
LP_SIGN = ("**Reading the sign of LP.** A region's LP = γ̄ now − γ̄ τ of its own scored interactions ago (eq. 6.1; "
           "γ̄ = the share of correct predictions among its last ω + 1 = 26, τ = 5): LP < 0 means its predictions "
           "are becoming *less* accurate, LP > 0 more accurate, LP = 0 no change or fewer than τ + ω + 1 = 31 "
           "scored interactions. The curves are the mean over a family's leaves at each selection. A mean that "
           "stays below zero does not say that every region gets worse: selection is greedy in LP, so a leaf "
           "whose LP has turned negative is chosen again mostly by ε-exploration (whenever another leaf's LP is "
           "higher), and its LP stays frozen below zero while the leaves that are chosen sit near zero "
           "(docs/design/learner.md, \"LP dynamics seen on the toy world\"). The claim is about which family's "
           "LP is higher, not about its sign.")
# the thesis's claims that are shown as figures but have no numeric decision rule
SHOWN_ONLY = [("8.5", "Fig. 8.5 / 8.6: leaf regions are lateralised primitives (grasp-from-left / -right, "
               "push-from-left, …)", ("8.5", "8.6"))]


# how every interval of the report is computed, said once
INTERVALS = ("**Intervals.** Each is the 95 % interval of the number named beside it: Student-t over seeds, "
             "exact Clopper–Pearson for a share of runs (Fig. 8.2 / 8.3). An interval of a quantity with a range "
             "of its own (a share: [0, 1]; a ratio or a relative gap: ≥ 0) is cut at that range, so an end at 0 or "
             "1 may be a cut one; no verdict changes by the cut, as every rule's threshold lies inside the range.")


def _fmt(x) -> str:
    if isinstance(x, bool):
        return str(x)
    if isinstance(x, (float, int)):
        return V.num(x, ".4g" if isinstance(x, float) else "d")
    if isinstance(x, (list, tuple)):
        return "[" + ", ".join(_fmt(v) for v in x) + "]"
    return "—" if x is None else str(x)


def _seeds(n) -> str:
    return f"{n} seed{'' if n == 1 else 's'}"


def _interval(v) -> str:
    """A verdict's interval with the number it is of: "`share_grasp_first` [0.54, 1]"."""
    if v.interval is None:
        return "—"
    return (f"`{v.interval_of}` " if v.interval_of else "") + _fmt(v.interval)


def render(summary: dict, arrays: dict, figures: list, config: dict | None = None, results: list | None = None) -> str:
    """report.md's text; ``results``: ``verdicts.all_verdicts``'s list, computed here when not given."""
    figs = {f.fig: f for f in figures}

    def fig_cell(ids):
        parts = []
        for i in ids:
            f = figs.get(i)
            if f is None:
                parts.append(f"Fig. {i}: not drawn")
            elif f.skipped:
                parts.append(f"Fig. {i}: {f.note}")
            else:
                parts.append(f"![Fig. {i}]({f.file})")
        return "\n\n".join(parts)

    cfg = config or {}
    seeds = cfg.get("seeds", "?")
    lines = ["# Reproduction report", "",
             f"World `{cfg.get('world', '?')}`, {_seeds(seeds) if isinstance(seeds, int) else f'{seeds} seeds'}, "
             f"{cfg.get('interactions', '?')} interactions, {cfg.get('bootstrap', '?')} of them bootstrap; "
             f"strategies {', '.join(cfg.get('strategies', []) or summary.get('strategies', {}).keys())}.",
             "Verdicts and numbers are computed by `lppa_jax/results/verdicts/` from summary.json and runs.npz; the "
             "rules are in docs/design/report.md (\"Verdict rules\"), fixed before the 10-seed robot run.", "",
             INTERVALS, "",
             "| claim | verdict | numbers | 95 % interval of |", "| --- | --- | --- | --- |"]
    results = V.all_verdicts(summary, arrays, cfg.get("world")) if results is None else results
    unjudged = [cid for cid, _, v in results if not V.judged(v)]
    keys: dict[str, str] = {}          # each reason a run cannot judge a claim, once: reason → its key
    for _, _, v in results:
        for _, reason in v.unjudged:
            keys.setdefault(reason, f"R{len(keys) + 1}")
    if unjudged:
        lines[-2:-2] = [
            f"**{len(unjudged)} of {len(results)} claims cannot be judged on this run**: "
            f"{', '.join(unjudged)}. A claim that names a time of the thesis's loop, t ≈ 1500, 2500 or 3000, needs "
            f"a run whose window reaches that time, which at the thesis's 500 bootstrap interactions is t = 3000; "
            f"every claim needs ≥ {V.MIN_SEEDS} seeds; docs/design/report.md, \"Runs that cannot judge a claim\", "
            f"gives the reasoning. Their verdicts read **{V.INCONCLUSIVE}** with the key of each reason below; "
            f"what the rule alone gives on these data is in their numbers as `rule_verdict`.", "",
            *[f"- **{key}**: {reason}." for reason, key in keys.items()], ""]

    def verdict_text(v):
        if V.judged(v):
            return f"**{v.verdict}**"
        if not v.unjudged:                  # marked by an older judgement, without its reasons apart
            return f"**{V.INCONCLUSIVE}**: {v.verdict}"
        return f"**{V.INCONCLUSIVE}**: " + ", ".join(f"{label} ({keys[reason]})" for label, reason in v.unjudged)

    for cid, text, v in results:
        lines.append(f"| {text} | {verdict_text(v)} | {v.explanation} | {_interval(v)} |")
    for cid, text, _ in SHOWN_ONLY:
        lines.append(f"| {text} | shown, not judged | no numeric rule (qualitative in the thesis) | — |")
    lines.append("")
    for cid, text, v in results:
        lines += [f"## {text}", "", f"**Verdict:** {verdict_text(v)}. {v.explanation}", "",
                  f"Rule: {v.rule}", "", "Numbers: " + "; ".join(f"`{k}` = {_fmt(x)}" for k, x in v.numbers.items()),
                  "", (f"95 % interval of `{v.interval_of}`: " if v.interval_of else "95 % interval: ")
                  + _fmt(v.interval), ""]
        if cid == "8.7b":
            lines += [LP_SIGN, ""]
        lines += [fig_cell(CLAIM_FIGURES.get(cid, ())), ""]
    for cid, text, ids in SHOWN_ONLY:
        lines += [f"## {text}", "", "**Shown, not judged** (no numeric decision rule).", "", fig_cell(ids), ""]
    skipped = [f for f in figures if f.skipped]
    if skipped:
        lines += ["## Figures not drawn", ""] + [f"- Fig. {f.fig} ({f.caption}): {f.note}" for f in skipped] + [""]
    return "\n".join(lines)


def write_verdicts(run_dir) -> list:
    """Every claim's verdict from the sweep's summary.json and runs.npz, written to verdicts.json (the step
    after the summary, before and without figures); returns ``verdicts.all_verdicts``'s list."""
    from lppa_jax.results.plots.common import load_run
    run = load_run(run_dir)
    results = V.all_verdicts(run.summary, run.arrays, run.config.get("world"))
    (Path(run_dir) / "verdicts.json").write_text(json.dumps({cid: v.as_dict() for cid, _, v in results}, indent=1,
                                                            default=str))
    return results


def write_report(run_dir, figures: list, results: list | None = None) -> Path:
    """report.md beside the figures; ``results``: the verdicts ``write_verdicts`` returned (else computed)."""
    from lppa_jax.results.plots.common import load_run
    run = load_run(run_dir)
    path = Path(run_dir) / "report.md"
    path.write_text(render(run.summary, run.arrays, figures, run.config, results))
    return path
