"""What LPPA's choices would be if learning progress carried no signal: the noise model of the γ-estimator
pre-registration (docs/results/gamma-estimator/PREREGISTRATION.md).

    python -m experiments.lp_noise NAME=DIR [NAME=DIR ...] [--replicas 2000] [--out OUT]

Each DIR is a finished sweep with random-region-choice runs (evidence.npz or runs.npz).  From them alone it
measures the model's inputs: the leaves each random run ends with, each with its family and its own share
of correct loop predictions (γ under the executed-prediction estimator, over the loop interactions drawn for
it; a leaf with fewer than τ + ω + 1 of them takes its family's share).  The model, one simulated run per
random run in turn: that run's leaves, present from the first loop step with empty histories; each visit of
a leaf adds a γ of 1 with the leaf's probability, else 0, independently (no learning: accuracy is
constant); eq. 6.1 on
each leaf's own visits (τ, ω of the sweep); ε-greedy on that LP with random tie-breaks, for the sweep's loop
length.  It prints, and writes to OUT.json, the model's share of push choices in the late window (the last
20 % of the loop, as the 8.7a rule reads it) with the 2.5–97.5 % range of a 10-run mean, the share of
choices whose LP was exactly 0, and its inputs.

If LPPA's late push share under the executed-prediction estimator lies in that range, its choices are what
a noise-driven argmax gives; if not, LP carries something the model leaves out.
"""
from __future__ import annotations

import json
import sys

import numpy as np

from experiments.cli import OneLineParser, check_out_stem, fail, parse_named_dirs
from lppa_jax import formats
from lppa_jax.results import evidence
from lppa_jax.labels import Family

LATE_FRAC = 0.8


def inputs(directory: str) -> dict:
    """The model's inputs, measured from a sweep's random-choice runs (KeyError-free: ValueError naming what
    is missing)."""
    from lppa_jax.names import STRATEGY_IDS

    arrays = evidence.load(directory)
    config = formats.read_config(directory)
    rows = np.flatnonzero((np.asarray(arrays["run_strategy"]) == STRATEGY_IDS["random"])
                          & (np.asarray(arrays.get("run_point", np.zeros_like(arrays["run_strategy"]))) == 0))
    if rows.size == 0:
        raise ValueError(f"{directory} has no random-choice runs (of grid point 0)")
    scored = np.asarray(arrays["memory_scored"])[rows]
    correct = np.asarray(arrays["memory_correct"])[rows]
    fam = np.asarray(arrays["memory_family"])[rows]
    leaf = np.asarray(arrays["region_leaf"])[rows]
    rfam = np.asarray(arrays["region_family"])[rows]
    params = config.get("params", {})
    out = {"runs": int(rows.size), "loop_steps": int(np.asarray(arrays["step_t"]).size),
           "epsilon": float(params.get("epsilon", 0.1)), "tau": int(params.get("tau", 5)),
           "omega": int(params.get("omega", 25))}
    for f in Family:
        name = f.name.lower()
        m = scored & (fam == f)
        out[f"{name}_gamma"] = float(correct[m].mean()) if m.any() else 0.0
        out[f"{name}_leaves"] = float((leaf & (rfam == f)).sum(1).mean())
    region = np.asarray(arrays["memory_region"])[rows]
    runs = []
    for i in range(rows.size):
        leaves = []
        for slot in np.flatnonzero(leaf[i]):
            own = scored[i] & (region[i] == slot)
            family_share = out[f"{Family(rfam[i, slot]).name.lower()}_gamma"]
            share = float(correct[i][own].mean()) if own.sum() >= out["tau"] + out["omega"] + 1 else family_share
            leaves.append([int(rfam[i, slot] == Family.PUSH), round(share, 4)])
        runs.append(leaves)
    out["leaves_per_run"] = runs            # [is push, share correct] of each leaf of each random run
    return out


def simulate(p: dict, replicas: int, seed: int = 0) -> dict:
    """The noise model (module doc) for inputs ``p``: replicas × loop steps of ε-greedy choice on the LP of
    constant-accuracy leaves."""
    rng = np.random.default_rng(seed)
    sets = p["leaves_per_run"]
    k = max(len(s) for s in sets)
    run_of = np.arange(replicas) % len(sets)
    acc = np.zeros((replicas, k))        # a padded slot has accuracy 0 and is never chosen (LP −inf)
    is_push = np.zeros((replicas, k), bool)
    real = np.zeros((replicas, k), bool)
    for b, i in enumerate(run_of):
        for j, (push_leaf, share) in enumerate(sets[i]):
            acc[b, j], is_push[b, j], real[b, j] = share, bool(push_leaf), True
    tau, omega = p["tau"], p["omega"]
    g = tau + omega + 1
    hist = np.zeros((replicas, k, g))          # newest last
    count = np.zeros((replicas, k), int)
    steps = p["loop_steps"]
    push = np.zeros((replicas, steps), bool)
    zero = np.zeros((replicas, steps), bool)
    r = np.arange(replicas)
    for t in range(steps):
        lp = (hist[..., -(omega + 1):].sum(-1) - hist[..., -(tau + omega + 1):-tau].sum(-1)) / (omega + 1)
        lp = np.where(real, np.where(count >= g, lp, 0.0), -np.inf)
        best = lp >= lp.max(1, keepdims=True)
        greedy = np.argmax(np.where(best, rng.random((replicas, k)), -1.0), 1)
        any_leaf = np.argmax(np.where(real, rng.random((replicas, k)), -1.0), 1)
        explore = rng.random(replicas) < p["epsilon"]
        chosen = np.where(explore, any_leaf, greedy)
        push[:, t], zero[:, t] = is_push[r, chosen], lp[r, chosen] == 0
        gamma = rng.random(replicas) < acc[r, chosen]
        hist[r, chosen] = np.concatenate([hist[r, chosen, 1:], gamma[:, None].astype(float)], 1)
        count[r, chosen] += 1
    late = push[:, int(LATE_FRAC * steps):].mean(1)
    tens = late[: replicas // 10 * 10].reshape(-1, 10).mean(1)
    return {"late_push_share": round(float(late.mean()), 3),
            "late_push_share_10_run_range": [round(float(np.percentile(tens, 2.5)), 3),
                                             round(float(np.percentile(tens, 97.5)), 3)],
            "early_push_share": round(float(push[:, : int(0.4 * steps)].mean()), 3),
            "chosen_lp_zero": round(float(zero.mean()), 3), "replicas": replicas}


def main(argv=None) -> int:
    parser = OneLineParser(prog="python -m experiments.lp_noise", description=__doc__.split("\n\n")[0])
    parser.add_argument("named", nargs="+", metavar="NAME=DIR", help="world name and a sweep with random-choice runs")
    parser.add_argument("--replicas", type=int, default=2000, help="simulated runs per world (default %(default)s)")
    parser.add_argument("--out", default=None, help="output path without extension: writes OUT.json")
    args = parser.parse_args(argv)
    try:
        named = parse_named_dirs(args.named)
        if args.replicas < 10:
            raise ValueError(f"--replicas {args.replicas}: at least 10 (a 10-run mean's range)")
        if args.out:
            check_out_stem(args.out)
        result = {}
        for name, directory in named:
            p = inputs(directory)
            result[name] = {"inputs": p, "prediction": simulate(p, args.replicas)}
    except ValueError as err:
        return fail(err)
    for name, r in result.items():
        q, p = r["prediction"], r["inputs"]
        print(f"{name}: late push share {q['late_push_share']} (10-run range {q['late_push_share_10_run_range']}), "
              f"early {q['early_push_share']}, chosen LP = 0 at {q['chosen_lp_zero']}; inputs: γ grasp "
              f"{p['grasp_gamma']:.3f} / push {p['push_gamma']:.3f}, leaves {p['grasp_leaves']:.1f} / "
              f"{p['push_leaves']:.1f} per run")
    if args.out:
        with open(args.out + ".json", "w") as f:
            json.dump(result, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
