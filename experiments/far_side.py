"""§9.4 link by link: why far-side approaches do (not) die out (docs/results/far-side/PREREGISTRATION.md).

    python -m experiments.far_side NAME=DIR [NAME=DIR ...] --out OUT [--n 2000] [--seed 11]

NAME is a robot world (``--world``'s names), DIR that world's sweep (its evidence.npz or runs.npz).  §9.4 explains the thesis's
observation by a chain, and each link is measured on its own ("far side": the approach position lies beyond
the object from the robot's base, the verdict 9.4's definition):

* **L1** the hand hits the object on its way to a far-side approach position: the share of ``--n`` reaches of
  the world's own action distribution whose first contact comes before the approach waypoint, far minus near
  (C engine; 95 % normal interval of the difference of two shares);
* **L2** far-side consequences are less predictable: the share of the loop's scored predictions that were
  correct (what γ counts), near minus far, per seed, for random region choice and LPPA (t-interval);
* **L3** the regions carry the side: the correlation ratio η² of the far-side indicator on the region each
  loop interaction was drawn from, LPPA (mean over seeds);
* **L4** LP-based sampling then avoids the far side: far-side share late / in the bootstrap (the verdict 9.4's
  numbers), LPPA and random.

Each link is judged by the rule written before it was computed (the PREREGISTRATION's table).  Writes OUT.md,
OUT.json and OUT.png (L1 and L2 by side, per world).
"""
from __future__ import annotations

import os
import sys

import numpy as np

from experiments.cli import OneLineParser, check_out_stem, fail, parse_named_dirs, write_md_and_json
from lppa_jax.results import evidence

L1_MARGIN = 0.10     # L1 holds when far − near en-route contact share is above this on its 95 % interval
L3_MIN_ETA2 = 0.10   # L3 holds when the regions explain at least this share of the side's variance
Z95 = 1.959964


def en_route_contacts(config, n: int, seed: int) -> dict:
    """L1 on ``n`` actions of ``config``'s own distribution (seed ``seed``), on the C engine."""
    import jax

    from lppa_jax.labels import Category
    from lppa_jax.outcome import categorize
    from lppa_jax.results.verdicts import far_side_share
    from lppa_jax.worlds.robot.execute import execute
    from lppa_jax.worlds.robot.action import sample_actions

    actions = np.asarray(sample_actions(jax.random.key(seed), n, config))
    out = execute(actions, backend="mujoco", config=config)
    valid = np.asarray(out.valid)
    ct = np.asarray(out.contact_time)
    en_route = np.asarray(out.contact) & (ct >= 0) & (ct < config.segment_waypoints[0])
    cat = np.asarray(categorize(out))
    far = far_side_share(actions, config.object_xy)
    sides = {}
    for name, mask in (("far", far & valid), ("near", ~far & valid)):
        k = int(mask.sum())
        sides[name] = {"n": k, "en_route_contact": float(en_route[mask].mean()) if k else None,
                       "grasp": float((cat[mask] == Category.GRASP).mean()) if k else None,
                       "push": float((cat[mask] == Category.PUSH).mean()) if k else None,
                       "miss": float((cat[mask] == Category.MISS).mean()) if k else None}
    f, m = sides["far"], sides["near"]
    diff = ci = None
    if f["n"] and m["n"]:
        diff = f["en_route_contact"] - m["en_route_contact"]
        se = np.sqrt(f["en_route_contact"] * (1 - f["en_route_contact"]) / f["n"]
                     + m["en_route_contact"] * (1 - m["en_route_contact"]) / m["n"])
        ci = (diff - Z95 * se, diff + Z95 * se)
    holds = None if ci is None else ("holds" if ci[0] > L1_MARGIN else "does not hold" if ci[1] < L1_MARGIN
                                     else "undecided")
    return {"n": n, "seed": seed, "invalid": int((~valid).sum()), "sides": sides, "far_minus_near": diff,
            "interval": ci, "link": holds}


def _loop(arrays) -> slice:
    return slice(int(np.asarray(arrays["step_t"])[0]), None)


def predictability(arrays, object_xy, strategy: str) -> dict:
    """L2 for one strategy: per seed, near − far share of correct loop predictions among the scored ones."""
    from lppa_jax.results.verdicts import strategy_rows, t_interval
    from lppa_jax.results.verdicts.hand_claims import far_side_rows

    rows = strategy_rows(arrays, strategy)
    loop = _loop(arrays)
    per_seed, left_out = [], 0
    for r in rows:
        far = far_side_rows(arrays, np.asarray([r]), object_xy)[0, loop]
        scored = np.asarray(arrays["memory_scored"])[r, loop] & np.asarray(arrays["memory_valid"])[r, loop]
        correct = np.asarray(arrays["memory_correct"])[r, loop]
        nf, nn = int((scored & far).sum()), int((scored & ~far).sum())
        if nf == 0 or nn == 0:
            left_out += 1
            continue
        per_seed.append({"far": float(correct[scored & far].mean()), "near": float(correct[scored & ~far].mean()),
                         "n_far": nf, "n_near": nn})
    m, ci, k = t_interval([p["near"] - p["far"] for p in per_seed])
    link = None if ci is None else ("holds" if ci[0] > 0 else "does not hold" if (ci[1] < 0 or m <= 0) else "undecided")
    return {"strategy": strategy, "seeds": k, "seeds_left_out": left_out,
            "correct_far": float(np.mean([p["far"] for p in per_seed])) if per_seed else None,
            "correct_near": float(np.mean([p["near"] for p in per_seed])) if per_seed else None,
            "scored_far": int(sum(p["n_far"] for p in per_seed)), "scored_near": int(sum(p["n_near"] for p in per_seed)),
            "near_minus_far": m, "interval": ci, "link": link}


def eta_squared(indicator: np.ndarray, groups: np.ndarray) -> float:
    """Share of ``indicator``'s variance that lies between the ``groups`` (the correlation ratio η²)."""
    x = np.asarray(indicator, float)
    total = x.var() * x.size
    if total == 0:
        return 0.0
    between = sum(x[groups == g].size * (x[groups == g].mean() - x.mean()) ** 2 for g in np.unique(groups))
    return float(between / total)


def regions_carry_side(arrays, object_xy) -> dict:
    """L3: η² of the far-side indicator on the region each LPPA loop interaction was drawn from."""
    from lppa_jax.results.verdicts import strategy_rows
    from lppa_jax.results.verdicts.hand_claims import far_side_rows

    loop = _loop(arrays)
    per_seed = []
    for r in strategy_rows(arrays, "lppa"):
        far = far_side_rows(arrays, np.asarray([r]), object_xy)[0, loop]
        region = np.asarray(arrays["memory_region"])[r, loop]
        keep = region >= 0
        shares = [float(far[keep & (region == g)].mean()) for g in np.unique(region[keep])
                  if (keep & (region == g)).sum() >= 50]
        per_seed.append({"eta2": eta_squared(far[keep], region[keep]), "regions": int(np.unique(region[keep]).size),
                         "far_share_range": [min(shares), max(shares)] if shares else None})
    eta = np.asarray([p["eta2"] for p in per_seed])
    mean = float(eta.mean()) if eta.size else None
    return {"seeds": len(per_seed), "eta2_mean": mean, "eta2_max": float(eta.max()) if eta.size else None,
            "far_share_range_of_regions_with_50": [p["far_share_range"] for p in per_seed],
            "link": None if mean is None else ("holds" if mean >= L3_MIN_ETA2 else "does not hold")}


def avoidance(arrays, object_xy, strategy: str) -> dict:
    """L4 for one strategy: far-side share in the bootstrap and late, and their ratio (the verdict 9.4's)."""
    import math

    from lppa_jax.results.verdicts import FAR_SIDE_RATIO, decide, far_side_shares, strategy_rows, t_interval

    boot, late, ratio = far_side_shares(arrays, strategy_rows(arrays, strategy), object_xy)
    m, ci, n = t_interval(ratio, (0.0, math.inf))
    verdict = decide(ci, FAR_SIDE_RATIO, above=False)
    return {"strategy": strategy, "seeds": n, "far_share_bootstrap": float(np.mean(boot)),
            "far_share_late": float(np.mean(late)), "late_over_bootstrap": m, "interval": ci,
            "link": "holds" if verdict == "reproduced" else "does not hold"}


def world_links(config, arrays, n: int, seed: int) -> dict:
    xy = config.object_xy
    return {"L1": en_route_contacts(config, n, seed),
            "L2": {s: predictability(arrays, xy, s) for s in ("random", "lppa")},
            "L3": regions_carry_side(arrays, xy),
            "L4": {s: avoidance(arrays, xy, s) for s in ("lppa", "random")}}


def first_broken(links: dict) -> str:
    """The reading fixed before the runs: the first link (L1, L2 on random choice, L3) that does not hold."""
    for name, link in (("L1", links["L1"]["link"]), ("L2", links["L2"]["random"]["link"]), ("L3", links["L3"]["link"])):
        if link != "holds":
            return f"{name} ({link})"
    return "none: the chain as measured does not explain it" if links["L4"]["lppa"]["link"] != "holds" else "none"


def _ci(ci) -> str:
    return "–" if ci is None else f"[{ci[0]:+.3f}, {ci[1]:+.3f}]"


def markdown(result: dict, n: int, seed: int) -> str:
    lines = ["# §9.4 link by link", "",
             f"Made by `python -m experiments.far_side` (L1 on {n} actions of each world's own distribution, seed "
             f"{seed}, C engine; L2–L4 from each world's committed sweep). Rules: docs/results/far-side/PREREGISTRATION.md.", "",
             "| world | L1 en-route contact, far / near (far − near, 95 %) | L2 correct predictions near / far, random (near − far) "
             "| L2 LPPA | L3 η² of side on region (LPPA) | L4 far share late / bootstrap, LPPA · random | first link that fails |",
             "|" + " --- |" * 7]
    for name, (path, r) in result.items():
        l1, l3 = r["L1"], r["L3"]
        s = l1["sides"]
        c1 = (f"{s['far']['en_route_contact']:.3f} / {s['near']['en_route_contact']:.3f} ({l1['far_minus_near']:+.3f} "
              f"{_ci(l1['interval'])}): {l1['link']}")

        def l2(x):
            if x["near_minus_far"] is None or x["correct_near"] is None:
                return "–"
            return (f"{x['correct_near']:.3f} / {x['correct_far']:.3f} ({x['near_minus_far']:+.3f} {_ci(x['interval'])}, "
                    f"{x['seeds']} seeds): {x['link']}")
        c3 = "–" if l3["eta2_mean"] is None else f"{l3['eta2_mean']:.3f} (max {l3['eta2_max']:.3f}): {l3['link']}"
        l4 = r["L4"]
        c4 = " · ".join(f"{l4[k]['late_over_bootstrap']:.2f} {_ci(l4[k]['interval'])}" for k in ("lppa", "random"))
        lines.append(f"| `{name}` | {c1} | {l2(r['L2']['random'])} | {l2(r['L2']['lppa'])} | {c3} | {c4} | {first_broken(r)} |")
    lines += ["", "Physical outcome by side (L1's reaches): grasp / push / miss share.", "",
              "| world | far side (n) | near side (n) |", "| --- | --- | --- |"]
    for name, (path, r) in result.items():
        s = r["L1"]["sides"]
        cell = lambda x: f"{x['grasp']:.3f} / {x['push']:.3f} / {x['miss']:.3f} ({x['n']})"  # noqa: E731
        lines.append(f"| `{name}` | {cell(s['far'])} | {cell(s['near'])} |")
    return "\n".join(lines) + "\n"


def figure(result: dict, path: str, line: str) -> None:
    """OUT.png: L1 and L2 side by side per world, far against near (the two links the text's reason rests on);
    ``line``: its provenance (``plots.common.command_provenance``)."""
    from lppa_jax.results.plots.common import plt, save

    names = list(result)
    x = np.arange(len(names))
    fig, axes = plt.subplots(1, 3, figsize=(10, 3.2))
    panels = [("L1: first contact before the approach position", lambda r, side: r["L1"]["sides"][side]["en_route_contact"]),
              ("L2: correct loop predictions, random choice", lambda r, side: r["L2"]["random"][f"correct_{side}"]),
              ("L2: correct loop predictions, LPPA", lambda r, side: r["L2"]["lppa"][f"correct_{side}"])]
    for ax, (title, get) in zip(axes, panels):
        for k, (side, colour) in enumerate((("far", "tab:purple"), ("near", "tab:olive"))):
            values = [get(result[w][1], side) or 0.0 for w in names]
            ax.bar(x + (k - 0.5) * 0.38, values, 0.38, color=colour, label=f"{side} side")
        ax.set_xticks(x, [w.removeprefix("robot-") if w != "robot" else "robot (ref.)" for w in names], fontsize=7)
        ax.set_title(title, fontsize=8)
        ax.set_ylabel("share", fontsize=7)
        ax.tick_params(labelsize=7)
    near = [result[w][1]["L1"]["sides"]["near"]["en_route_contact"] or 0.0 for w in names]
    axes[0].hlines([v + L1_MARGIN for v in near], x - 0.4, x + 0.4, colors="k", linestyles="--", linewidth=0.8,
                   label="near + 0.10 (L1 holds above)")
    axes[0].set_ylim(0, max(near) + L1_MARGIN + 0.12)
    axes[0].legend(fontsize=7, loc="upper right")
    save(fig, path, line, "§9.4: far-side reaches are said to hit the object on the way and so be unpredictable "
                          "(docs/results/far-side/PREREGISTRATION.md)")


def main(argv=None) -> int:
    parser = OneLineParser(prog="python -m experiments.far_side",
                           description="§9.4's explanation of why far-side approaches die out, tested link by link "
                                       "(docs/results/far-side/PREREGISTRATION.md).")
    parser.add_argument("worlds", nargs="+", metavar="NAME=DIR", help="a robot world's name and a sweep directory of it")
    parser.add_argument("--n", type=int, default=2000, help="reaches for L1 (default %(default)s)")
    parser.add_argument("--seed", type=int, default=11, help="PRNG seed of L1's actions (default %(default)s)")
    parser.add_argument("--out", required=True,
                        help="output path without extension: OUT.md, OUT.json, OUT.png (the committed record: "
                             "docs/results/far-side/links)")
    args = parser.parse_args(argv)
    from lppa_jax.worlds.robot.config import WORLDS           # jax-free: bad input is refused before jax loads

    try:
        pairs = parse_named_dirs(args.worlds)
        for item, (name, path) in zip(args.worlds, pairs):
            if name not in WORLDS or not evidence.held(path):
                raise ValueError(f"{item!r} is not NAME=DIR with NAME one of {', '.join(WORLDS)} and DIR/evidence.npz "
                                 f"or DIR/runs.npz")
    except ValueError as err:
        return fail(err)
    if args.n < 2:
        print(f"error: --n {args.n}: at least 2 reaches", file=sys.stderr)
        return 2
    try:
        check_out_stem(args.out)
    except ValueError as err:
        return fail(err)
    result = {}
    for name, path in pairs:
        arrays = evidence.load(path)
        print(f"{name}: {args.n} reaches on the C engine …", file=sys.stderr, flush=True)
        result[name] = (path, world_links(WORLDS[name], arrays, args.n, args.seed))
    numbers = {name: {"dir": path, **r, "first_link_that_fails": first_broken(r)} for name, (path, r) in result.items()}
    write_md_and_json(args.out, markdown(result, args.n, args.seed), numbers)
    from lppa_jax.host import machine_cpu
    from lppa_jax.results.plots.common import command_provenance

    figure(result, args.out + ".png", command_provenance("python -m experiments.far_side",
                                                         sys.argv[1:] if argv is None else argv, machine_cpu()))
    print(f"wrote {args.out}.png")
    return 0


if __name__ == "__main__":
    sys.exit(main())
