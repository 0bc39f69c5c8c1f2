"""Two sweep directories side by side: each thesis claim's verdict, and the numbers behind the headline.

    python -m experiments.compare DIR_A DIR_B [--out FILE.md] [--hand-plot FILE.png]

For asking whether a change of configuration (``--batch K``, a new engine, another seed range) changes the
findings: one row per claim of ``verdicts.json`` (A's verdict, B's, and whether they differ), then the final
generalisation error, the number of leaves and the final grasp share of every strategy (mean ± std over
seeds, from ``summary.json``), the held-out hand-model error at every retraining point where both sweeps
trained hand models (B's mean against A's mean ± A's seed spread), and the configurations' differing options
(``config.json`` ``args``).
Reads the files only (every sweep writes verdicts.json; for a directory without one, run
``python -m experiments.plot DIR`` first).
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from experiments.cli import OneLineParser, check_out_file, fail, finish
from experiments.options import OPTIONS
from lppa_jax.results.read import load

IGNORED_ARGS = ("out",)   # options that name where a sweep went, not what it computed


def _mean_std(values) -> str:
    import numpy as np

    v = np.asarray(values, float)
    v = v[np.isfinite(v)]
    return "—" if v.size == 0 else f"{v.mean():.3g} ± {v.std():.2g}"


def headline(summary: dict) -> dict[str, tuple[str, str, str]]:
    """Per strategy: (final test error, leaves, final grasp share), each mean ± std over seeds."""
    out = {}
    for name, st in summary["strategies"].items():
        error = [seed[-1] for seed in st["test_error"]["per_seed"]]
        share = st["family_share"]
        out[name] = (_mean_std(error), _mean_std(st["counts"]["leaves"]),
                     f"{share['grasp'][-1]:.2f} ± {share['grasp_std'][-1]:.2f}")
    return out


def compare(a: dict, b: dict, names: tuple[str, str]) -> tuple[str, int]:
    """(markdown, number of claims whose verdict differs); ``names``: how A and B are introduced."""
    lines = [f"A = {names[0]}, B = {names[1]}", "", "| claim | A | B | same |", "| --- | --- | --- | --- |"]
    changed = 0
    for claim in sorted(set(a["verdicts"]) | set(b["verdicts"])):
        va = a["verdicts"].get(claim, {}).get("verdict", "—")
        vb = b["verdicts"].get(claim, {}).get("verdict", "—")
        changed += va != vb
        lines.append(f"| {claim} | {va} | {vb} | {'yes' if va == vb else '**no**'} |")
    lines += ["", "| strategy | final test error (A) | (B) | leaves (A) | (B) | grasp share (A) | (B) |",
              "| --- | --- | --- | --- | --- | --- | --- |"]
    ha, hb = headline(a["summary"]), headline(b["summary"])
    for name in sorted(set(ha) | set(hb)):
        ra, rb = ha.get(name, ("—",) * 3), hb.get(name, ("—",) * 3)
        lines.append(f"| {name} | {ra[0]} | {rb[0]} | {ra[1]} | {rb[1]} | {ra[2]} | {rb[2]} |")
    lines += hand_errors(a["summary"], b["summary"], hand_unit(a, b))
    keys = sorted((set(a["args"]) | set(b["args"])) - set(IGNORED_ARGS))
    arg = lambda run, k: run["args"].get(k, OPTIONS.get(k, (None,))[0])   # absent: predates the option
    diff = [f"{k}: {arg(a, k)} → {arg(b, k)}" for k in keys if arg(a, k) != arg(b, k)]
    lines += ["", "options that differ: " + ("; ".join(diff) if diff else "none"),
              f"verdicts that differ: {changed} of {len(set(a['verdicts']) | set(b['verdicts']))}"]
    if not diff:
        lines += ["", same_configuration(a["summary"], b["summary"], changed)]
    return "\n".join(lines), changed


def hand_unit(*runs) -> tuple[float, str]:
    """(scale, unit) of the hand errors of these sweeps: millimetres on the robot worlds, the world's own units
    (scale 1) where any of them is an analytic world, which has no metres."""
    from lppa_jax.names import PURE_WORLDS

    analytic = any(run["args"].get("world", "robot") in PURE_WORLDS for run in runs)
    return (1.0, "world units") if analytic else (1e3, "mm")


def _scaled(values, scale: float):
    """A summary.json list of errors (null = NaN) as a float array times ``scale``."""
    import numpy as np

    return np.asarray([np.nan if v is None else v for v in values], float) * scale


def hand_errors(sa: dict, sb: dict, unit: tuple[float, str] = (1e3, "mm")) -> list[str]:
    """Markdown lines: per strategy and family, the held-out hand error (``unit``: scale and name; the robot's
    mm by default) of A (mean ± std over seeds) and
    B (mean) at every retraining point both have, and at how many points B's mean lies within A's seed
    spread (|B − A| ≤ std_A) — the rule a cheaper hand training (e.g. a warm start) must meet everywhere.
    Nothing when either sweep has no hand models."""
    import numpy as np

    rows = []
    for name in sorted(set(sa["strategies"]) & set(sb["strategies"])):
        ha, hb = sa["strategies"][name].get("hand_error"), sb["strategies"][name].get("hand_error")
        if not ha or not hb or not ha["t"] or ha["t"] != hb["t"]:   # a sweep without hand models has t = []
            continue
        for family in ("grasp", "push"):
            ma, sd, mb = (_scaled(x, unit[0]) for x in (ha[family], ha[f"{family}_std"], hb[family]))
            ok = np.abs(mb - ma) <= sd
            f = ".1f" if unit[0] != 1.0 else ".4f"          # mm to a tenth; a world's own units to 4 places
            cells = " ".join(f"{x:{f}}/{y:{f}}±{z:{f}}" for x, y, z in zip(mb, ma, sd))
            rows.append(f"| {name} | {family} | {int(ok.sum())} / {ok.size} | {cells} |")
    if not rows:
        return []
    t = sa["strategies"][next(iter(sa["strategies"]))]["hand_error"]["t"]
    return ["", f"held-out hand error ({unit[1]}), B / A ± std_A at t = {', '.join(map(str, t))}:", "",
            "| strategy | family | B within A's seed spread | B / A ± std_A per point |", "| --- | --- | --- | --- |",
            *rows]


def plot_hand_errors(sa: dict, sb: dict, names: tuple[str, str], path, line: str,
                     unit: tuple[float, str] = (1e3, "mm")) -> None:
    """Both sweeps' held-out hand error against t, one panel per family: every strategy's mean over seeds
    with a ±1 std band, A solid, B dashed; ``line``: its provenance along the bottom edge."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    from lppa_jax.results.plots.common import STRATEGY_COLOURS, save

    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8), sharey=True)
    drawn = False
    for ax, family in zip(axes, ("grasp", "push")):
        for summary, style, label in ((sa, "-", names[0]), (sb, "--", names[1])):
            for name, st in summary["strategies"].items():
                h = st.get("hand_error")
                if not h:
                    continue
                t = np.asarray(h["t"])
                m, sd = _scaled(h[family], unit[0]), _scaled(h[f"{family}_std"], unit[0])
                color = STRATEGY_COLOURS.get(name, "k")
                ax.plot(t, m, style, color=color, label=f"{name}, {label}")
                ax.fill_between(t, m - sd, m + sd, color=color, alpha=0.12)
                drawn = True
        ax.set_title(f"{family} family")
        ax.set_xlabel("interactions t")
        ax.grid(alpha=0.3)
    if not drawn:
        plt.close(fig)
        raise ValueError("--hand-plot: neither sweep has hand-model errors (hand models were off)")
    axes[0].set_ylabel(f"held-out hand error ({unit[1]})")
    axes[1].legend(fontsize=7, loc="upper right")
    save(fig, path, line, dpi=110)


def same_configuration(sa: dict, sb: dict, changed: int) -> str:
    """Two runs of one configuration, judged by what is promised (docs/FINDINGS.md, "Reproducibility, as it is"): bit-identical
    on the same machine and thread count; elsewhere agreement in distribution — every strategy's final
    test-error means within two standard errors of their difference (seed spread), and the same verdicts."""
    import numpy as np

    finals = {}
    for name in sorted(set(sa["strategies"]) & set(sb["strategies"])):
        ea = np.asarray([seed[-1] for seed in sa["strategies"][name]["test_error"]["per_seed"]], float)
        eb = np.asarray([seed[-1] for seed in sb["strategies"][name]["test_error"]["per_seed"]], float)
        finals[name] = (ea, eb)
    if all(ea.shape == eb.shape and np.array_equal(ea, eb) for ea, eb in finals.values()) and not changed:
        return "same configuration: **bit-identical** final test errors and the same verdicts"
    parts, agree = [], changed == 0
    for name, (ea, eb) in finals.items():
        se = float(np.sqrt(ea.var(ddof=1) / ea.size + eb.var(ddof=1) / eb.size)) if min(ea.size, eb.size) > 1 else 0.0
        gap = float(abs(ea.mean() - eb.mean()))
        ok = gap <= 2 * se
        agree &= ok
        parts.append(f"{name} |Δ| {gap:.3g} {'≤' if ok else '>'} 2 SE {2 * se:.3g}")
    verdict = "agree in distribution" if agree else "do **not** agree in distribution"
    return (f"same configuration: not bit-identical; the runs {verdict} (final test error: "
            + "; ".join(parts) + f"; verdicts that differ: {changed})")


def main(argv=None) -> int:
    p = OneLineParser(prog="python -m experiments.compare", description=__doc__,
                      formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("a", help="first sweep directory (e.g. the reference, --batch 1)")
    p.add_argument("b", help="second sweep directory")
    p.add_argument("--out", type=Path, default=None, help="also write the tables to this markdown file")
    p.add_argument("--hand-plot", type=Path, default=None,
                   help="also draw both sweeps' held-out hand error against t into this PNG (A solid, B dashed)")
    args = p.parse_args(sys.argv[1:] if argv is None else argv)
    try:
        check_out_file(args.out)
        check_out_file(args.hand_plot, flag="--hand-plot")
        a, b = load(args.a), load(args.b)
        text, _ = compare(a, b, (args.a, args.b))
        if args.hand_plot is not None:
            from lppa_jax.results.plots.common import command_provenance

            line = command_provenance("python -m experiments.compare", sys.argv[1:] if argv is None else argv,
                                      f"A on {a['hardware']}; B on {b['hardware']}")
            plot_hand_errors(a["summary"], b["summary"], (args.a, args.b), args.hand_plot, line, hand_unit(a, b))
    except (FileNotFoundError, ValueError) as err:
        return fail(err)
    except (KeyError, TypeError, IndexError) as err:   # a summary.json of another shape
        return fail(f"{args.a} or {args.b}: summary.json / verdicts.json not as a sweep writes them "
                    f"({type(err).__name__}: {err})")
    return finish(text, args.out)


if __name__ == "__main__":
    sys.exit(main())
