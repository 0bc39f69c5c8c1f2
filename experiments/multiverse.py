"""The multiverse table: every thesis claim's verdict under every reading, on every world.

    python -m experiments.multiverse DIR [DIR ...] --out OUT

Each DIR is a sweep directory whose ``--grid`` spans readings of the learner (docs/design/learner.md, "Open
readings"; the runs of docs/results/multiverse/PREREGISTRATION.md).  For each grid point the unchanged rules
of ``lppa_jax.results.verdicts`` judge that point's runs alone (``verdicts.point_arrays``).  Beside them, per point:

* the control check written before the control ran (PREREGISTRATION.md, "What the positive control must
  show"): in the first 500 loop steps, (a) push − grasp family LP at selection < 0 and (b) LPPA's grasp
  share above random's, paired by seed, each on a 95 % t-interval over seeds;
* what the choices rested on: the sign of the chosen region's LP at selection (positive / zero / negative
  shares of LPPA's steps), and LPPA's *physical* grasp share (object lifted) early and late beside the share
  drawn from grasp-labelled regions.

Writes OUT.md (the table, one section per world) and OUT.json (every number).
"""
from __future__ import annotations

import os
import sys

import numpy as np

from experiments.cli import OneLineParser, check_out_stem, fail, write_md_and_json
from lppa_jax import formats
from lppa_jax.results import evidence
from lppa_jax.results.verdicts.runs import reading_label

CONTROL_STEPS = 500        # "the first 500 loop steps" of the pre-registered control check


def _rows(arrays, name):
    from lppa_jax.results import verdicts as V
    return V.strategy_rows(arrays, name) if V.STRATEGY_IDS[name] in np.asarray(arrays["run_strategy"]) else np.zeros(0, int)


def control_check(arrays) -> dict:
    """The two pre-registered inequalities over the first ``CONTROL_STEPS`` loop steps (see module doc)."""
    from lppa_jax.results import verdicts as V
    from lppa_jax.labels import Family

    st = np.asarray(arrays["step_t"])
    sel = st < st[0] + CONTROL_STEPS
    out = {}
    lppa, rand = _rows(arrays, "lppa"), _rows(arrays, "random")
    if lppa.size:
        lp = np.asarray(arrays["step_lp"], np.float64)[lppa][:, sel]
        d = (lp[..., Family.PUSH] - lp[..., Family.GRASP]).mean(1)
        m, ci, n = V.t_interval(d)
        out["a_lp"] = {"push_minus_grasp_lp": V._r(m, 5), "interval": V._r(ci, 5), "seeds": n,
                       "verdict": V.decide(ci, 0.0, above=False)}
    if lppa.size and rand.size:
        fam = np.asarray(arrays["step_family"])[:, sel]
        g_l = (fam[lppa] == Family.GRASP).mean(1)
        g_r = (fam[rand] == Family.GRASP).mean(1)
        seeds_l, seeds_r = np.asarray(arrays["run_seed"])[lppa], np.asarray(arrays["run_seed"])[rand]
        common = np.intersect1d(seeds_l, seeds_r)
        diff = g_l[np.searchsorted(seeds_l, common)] - g_r[np.searchsorted(seeds_r, common)]
        m, ci, n = V.t_interval(diff)
        out["b_share"] = {"lppa_grasp_share": V._r(float(g_l.mean()), 3), "random_grasp_share": V._r(float(g_r.mean()), 3),
                          "lppa_minus_random": V._r(m, 3), "interval": V._r(ci, 3), "seeds": n,
                          "verdict": V.decide(ci, 0.0)}
    return out


def mechanism(arrays) -> dict:
    """What LPPA's choices rested on, and what it physically did (LPPA rows)."""
    from lppa_jax.results import verdicts as V
    from lppa_jax.labels import Family
    rows = _rows(arrays, "lppa")
    if rows.size == 0:
        return {}
    w = V.windows(arrays)
    st = np.asarray(arrays["step_t"])
    out = {}
    if "step_lp_chosen" in arrays:
        c = np.asarray(arrays["step_lp_chosen"])[rows]
        out["chosen_lp_sign"] = {"positive": V._r(float((c > 0).mean()), 3), "zero": V._r(float((c == 0).mean()), 3),
                                 "negative": V._r(float((c < 0).mean()), 3)}
    mem_t = np.arange(np.asarray(arrays["memory_valid"]).shape[1])
    lifted = np.asarray(arrays["memory_lifted"])[rows]
    valid = np.asarray(arrays["memory_valid"])[rows]
    fam = np.asarray(arrays["step_family"])[rows]
    for name, (lo, hi) in (("early", w["early"]), ("late", (w["late"][0], w["late"][1] + 1))):
        m_sel = (mem_t >= lo) & (mem_t < hi)
        s_sel = (st >= lo) & (st < hi)
        out[f"physical_grasp_share_{name}"] = V._r(float(lifted[:, m_sel][valid[:, m_sel]].mean()), 3)
        out[f"grasp_region_share_{name}"] = V._r(float((fam[:, s_sel] == Family.GRASP).mean()), 3)
    boot = mem_t < w["b"]
    out["physical_grasp_share_bootstrap"] = V._r(float(lifted[:, boot][valid[:, boot]].mean()), 3)
    late = st >= w["late"][0]
    out["late_push_share"] = V._r(float((fam[:, late] == Family.PUSH).mean()), 3)
    out["switch_t"] = switch_time(fam == Family.PUSH, st)
    return out


SWITCH_WINDOW = 100        # loop steps per window of the switch time (docs/results/gamma-estimator/PREREGISTRATION.md)


def switch_time(push: np.ndarray, step_t: np.ndarray, window: int = SWITCH_WINDOW) -> int | None:
    """The first step t of a ``window``-step window from which every later window has a seed-mean push share
    above 0.5 (push: (seeds, T) bool, LPPA's choices); None where there is no such window."""
    n = push.shape[1] // window
    share = push[:, : n * window].reshape(push.shape[0], n, window).mean(axis=(0, 2))      # (n,)
    above = share > 0.5
    for k in range(n):
        if above[k:].all():
            return int(step_t[k * window])
    return None


def judge_sweep(path: str) -> dict:
    """Every point of one sweep directory: its reading, the claims' verdicts, the control check, mechanism."""
    from lppa_jax.results import verdicts as V
    from lppa_jax.learner import LearnerParams

    config, summary = formats.read_config(path), formats.read_summary(path)
    arrays = evidence.load(path)
    defaults = {k: v for k, v in vars(LearnerParams()).items() if v is not None and k != "strategy"}
    points = [g["point"] for g in summary.get("grid", [])] or [{}]   # summary.json lists a grid's points in order
    out = []
    for g, point in enumerate(points):
        a = V.point_arrays(arrays, g)
        verdicts = {cid: v.as_dict() for cid, _, v in V.all_verdicts(summary, a, config.get("world"))}
        out.append({"point": point, "reading": reading_label(point, defaults), "verdicts": verdicts,
                    "control_check": control_check(a), "mechanism": mechanism(a)})
    return {"dir": path, "world": config.get("world"), "strategies": config.get("strategies"), "points": out}


CLAIM_ROWS = ("8.2", "8.7a", "8.7b", "9.4", "8.8", "8.8-falls")


def _cell(verdict: str, interval) -> str:
    short = {"reproduced": "**R**", "not reproduced": "NR", "inconclusive": "inc"}.get(verdict)
    if short is None:
        short = verdict.split(" (")[0]
    if interval is None:
        return short
    return f"{short} [{interval[0]:.3g}, {interval[1]:.3g}]"


def markdown(sweeps: list[dict]) -> str:
    lines = ["# The multiverse: every claim under every reading", "",
             "Made by `python -m experiments.multiverse` from the sweeps below (docs/results/multiverse/"
             "PREREGISTRATION.md). **R** reproduced, NR not reproduced, inc inconclusive; the 95 % interval of "
             "the rule's main number in brackets. The default reading is the headline; a verdict under another "
             "reading is \"reproduced under reading X\".", ""]
    worlds: dict[str, list[dict]] = {}
    for sw in sweeps:                       # one section per world: the points of all its sweeps, in order
        worlds.setdefault(sw["world"], []).append(sw)
    for world, group in worlds.items():
        pts = [p for sw in group for p in sw["points"]]
        dirs = "; ".join(f"{sw['dir']} (strategies {', '.join(sw['strategies'])})" for sw in group)
        lines += [f"## World `{world}`", "", f"Sweeps: {dirs}.", ""]
        lines.append("| reading | " + " | ".join(CLAIM_ROWS) + " | control a: LP | control b: share | chosen LP +/0/− "
                     "| grasp share early: regions / physical | late | late push share | switch t |")
        lines.append("|" + " --- |" * (len(CLAIM_ROWS) + 8))
        for p in pts:
            v = p["verdicts"]
            cells = [_cell(v[c]["verdict"], v[c]["interval"]) if c in v else "–" for c in CLAIM_ROWS]
            cc = p["control_check"]
            ca = _cell(cc["a_lp"]["verdict"], cc["a_lp"]["interval"]) if "a_lp" in cc else "–"
            cb = _cell(cc["b_share"]["verdict"], cc["b_share"]["interval"]) if "b_share" in cc else "–"
            m = p["mechanism"]
            sign = m.get("chosen_lp_sign")
            sign_s = "–" if not sign else f"{sign['positive']:.2f} / {sign['zero']:.2f} / {sign['negative']:.2f}"
            early = f"{m.get('grasp_region_share_early')} / {m.get('physical_grasp_share_early')}"
            late = f"{m.get('grasp_region_share_late')} / {m.get('physical_grasp_share_late')}"
            switch = m.get("switch_t")
            lines.append(f"| {p['reading']} | " + " | ".join(cells) + f" | {ca} | {cb} | {sign_s} | {early} | {late} "
                         f"| {m.get('late_push_share', '–')} | {'none' if switch is None else switch} |")
        lines.append("")
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    parser = OneLineParser(
        prog="python -m experiments.multiverse",
        description="Every thesis claim's verdict under every reading of a --grid sweep, per world: "
                    "a markdown table and a JSON file of every number.")
    parser.add_argument("dirs", nargs="+", metavar="DIR", help="sweep directories (config.json, summary.json, and evidence.npz or runs.npz)")
    parser.add_argument("--out", required=True,
                        help="output path without extension: writes OUT.md and OUT.json (the committed table: "
                             "docs/results/multiverse/table)")
    args = parser.parse_args(argv)
    for d in args.dirs:
        missing = [f for f in ("config.json", "summary.json") if not os.path.isfile(os.path.join(d, f))]
        if not evidence.held(d):
            missing.append(f"{evidence.FILE} or runs.npz")
        if missing:
            print(f"error: {d} is not a finished sweep directory (missing {', '.join(missing)})", file=sys.stderr)
            return 2
    try:
        check_out_stem(args.out)
    except ValueError as err:
        return fail(err)
    sweeps = [judge_sweep(d) for d in args.dirs]
    write_md_and_json(args.out, markdown(sweeps), sweeps)
    return 0


if __name__ == "__main__":
    sys.exit(main())
