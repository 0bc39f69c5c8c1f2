"""What the initial regions separate, per world (thesis §8.1.2).

    python -m experiments.separability NAME=DIR [NAME=DIR ...] --out OUT

Each DIR is a sweep directory (its evidence.npz or runs.npz holds every seed's bootstrap: the latent images of
its uniform actions, their physical categories, the latent map and the two initial boxes).  Per world, over seeds:

* the LDA axis's absolute weight per action dimension, on standardised features (θ's cos and sin summed):
  does z dominate, as §8.1.2 says of the thesis's world ("z position was found to have a high weight");
* the overlap of the two initial boxes: the share of the smaller box's area that lies in the other, and the
  share of the bootstrap's actions that lie in both;
* the in-box purity the learner sees: of the bootstrap's uniform actions whose latent image lies in a box,
  the share whose physical outcome (object lifted → grasp, moved → push; misses count against) is that
  box's family.

Writes OUT.md and OUT.json.
"""
from __future__ import annotations

import os
import sys

import numpy as np

from experiments.cli import OneLineParser, check_out_stem, fail, parse_named_dirs, write_md_and_json
from lppa_jax.results import evidence

DIMS = ("x", "y", "z", "θ", "ϑ")


def seed_rows(arrays) -> dict[int, int]:
    """seed → the first run row of that seed (every run of a seed shares its bootstrap)."""
    seeds = np.asarray(arrays["run_seed"])
    return {int(s): int(np.flatnonzero(seeds == s)[0]) for s in np.unique(seeds)}


def world_separability(arrays) -> dict:
    from lppa_jax.labels import Category, Family

    b = int(np.asarray(arrays["step_t"])[0])
    per_seed = []
    for s, r in seed_rows(arrays).items():
        raw = np.abs(np.asarray(arrays["latent_matrix"])[r][:, 0])
        w = raw * np.asarray(arrays["feature_std"])[r]
        w = np.asarray([w[0], w[1], w[2], w[3] + w[4], w[5]]) / w.sum()
        lo, hi = np.asarray(arrays["region_lo"])[r][:2], np.asarray(arrays["region_hi"])[r][:2]
        fam = np.asarray(arrays["region_family"])[r][:2]
        z = np.asarray(arrays["bootstrap_latent"])[r][:b]
        cat = np.asarray(arrays["bootstrap_categories"])[s][:b]
        inter = np.prod(np.maximum(np.minimum(hi[0], hi[1]) - np.maximum(lo[0], lo[1]), 0.0))
        smaller = min(np.prod(hi[0] - lo[0]), np.prod(hi[1] - lo[1]))
        inside = np.stack([np.all((z >= lo[k]) & (z <= hi[k]), axis=1) for k in range(2)])
        purity = {}
        for k in range(2):
            name = "grasp" if fam[k] == Family.GRASP else "push"
            want = Category.GRASP if fam[k] == Family.GRASP else Category.PUSH
            n = int(inside[k].sum())
            purity[name] = None if n == 0 else float((cat[inside[k]] == want).mean())
            purity[f"n_{name}"] = n
        per_seed.append({"seed": s, "lda_weight": dict(zip(DIMS, map(float, w))),
                         "z_weight_raw_units": float(raw[2] / raw.sum()),
                         "box_overlap": float(inter / smaller) if smaller > 0 else None,
                         "in_both_boxes": float((inside[0] & inside[1]).mean()), "purity": purity,
                         "two_families": bool(len(set(fam.tolist())) == 2),
                         "grasp_share_of_contacts": float((cat == Category.GRASP).sum()
                                                          / max(((cat == Category.GRASP) | (cat == Category.PUSH)).sum(), 1))})
    ok = [p for p in per_seed if p["two_families"]]

    def stat(get):
        v = np.asarray([x for x in map(get, ok) if x is not None], float)
        return None if v.size == 0 else {"mean": float(v.mean()), "std": float(v.std()), "n": int(v.size)}

    return {"seeds": len(per_seed), "seeds_with_both_families": len(ok),
            "lda_weight": {d: stat(lambda p, d=d: p["lda_weight"][d]) for d in DIMS},
            "z_weight_raw_units": stat(lambda p: p["z_weight_raw_units"]),
            "box_overlap": stat(lambda p: p["box_overlap"]), "in_both_boxes": stat(lambda p: p["in_both_boxes"]),
            "purity_grasp_box": stat(lambda p: p["purity"]["grasp"]), "purity_push_box": stat(lambda p: p["purity"]["push"]),
            "grasp_share_of_contacts": stat(lambda p: p["grasp_share_of_contacts"]), "per_seed": per_seed}


def markdown(result: dict) -> str:
    f = lambda s: "–" if s is None else f"{s['mean']:.2f} ± {s['std']:.2f}"  # noqa: E731
    lines = ["# What the initial regions separate", "",
             "Made by `python -m experiments.separability` from each world's committed sweep (every seed's "
             "bootstrap of uniform actions). LDA weight: share of the discriminant's absolute weight on "
             "standardised features (z raw: z's share of the weights as they act on metres and radians, which "
             "is large only because z spans 5 cm; it is not a measure of importance). Overlap: share of the smaller initial box inside the other. Purity: of the "
             "bootstrap's uniform actions inside a box, the share whose physical outcome is the box's family "
             "(lifted → grasp, moved on the table → push). Mean ± std over the seeds with both families.", "",
             "| world (sweep) | seeds | grasp share of contacts | LDA weight x / y / z / θ / ϑ | z raw | box overlap "
             "| actions in both boxes | purity: grasp box | push box |", "|" + " --- |" * 9]
    for name, (path, r) in result.items():
        lw = " / ".join("–" if r["lda_weight"][d] is None else f"{r['lda_weight'][d]['mean']:.2f}" for d in DIMS)
        lines.append(f"| `{name}` ({path}) | {r['seeds_with_both_families']} of {r['seeds']} | {f(r['grasp_share_of_contacts'])} "
                     f"| {lw} | {f(r['z_weight_raw_units'])} | {f(r['box_overlap'])} | {f(r['in_both_boxes'])} | {f(r['purity_grasp_box'])} "
                     f"| {f(r['purity_push_box'])} |")
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    parser = OneLineParser(
        prog="python -m experiments.separability",
        description="What each world's initial regions separate: LDA weights per action dimension, box overlap and "
                    "in-box purity of uniform actions, from the bootstraps of committed sweeps.")
    parser.add_argument("worlds", nargs="+", metavar="NAME=DIR", help="a world's name and a sweep directory of it")
    parser.add_argument("--out", required=True,
                        help="output path without extension: OUT.md and OUT.json (the committed table: "
                             "docs/results/world/separability)")
    args = parser.parse_args(argv)
    try:
        pairs = parse_named_dirs(args.worlds)
        for item, (_, path) in zip(args.worlds, pairs):
            if not evidence.held(path):
                raise ValueError(f"{item!r}: {path} holds neither {evidence.FILE} nor runs.npz")
        check_out_stem(args.out)
    except ValueError as err:
        return fail(err)
    result = {name: (path, world_separability(evidence.load(path))) for name, path in pairs}
    write_md_and_json(args.out, markdown(result), {name: {"dir": path, **r} for name, (path, r) in result.items()})
    return 0


if __name__ == "__main__":
    sys.exit(main())
