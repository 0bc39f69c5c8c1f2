"""The hand models' warm start, judged and its step budget chosen by the rule written before (docs/design/
hand_model.md, "Warm start, the rule replaced"), from one finished sweep's own data, with no physics rerun.

    python -m experiments.hand_budget SWEEP_DIR [--budgets 50,100,150,300] [--verify first,last|all] [--json FILE]

The hand LSTMs never feed the learner, so a finished sweep's newest checkpoint (t = the end) holds everything
each of its retraining points saw: every run's hand trajectories and memory (rows are written once: a row's
validity and family never change after its interaction), the held-out set and its hand paths, and the
regions with their birth times (the leaves at t, through which a held-out point is routed to its family's
model). The retraining at point t is replayed exactly by masking the rows ≥ t out and the leaves born after.

1. **The replay's check**: the sweep's own hand configuration replayed at the ``--verify`` points (its first
   and last, or all) must give its ``hand_error`` to the bit (else the replay is not the sweep, and the tool stops).
2. **Each warm budget b**: the first point trains cold (as the sweep's), every later point continues from the
   previous point's models for b Adam steps, keyed as the sweep keys them.  What the sweep's warm run would
   compute, since nothing the learner does depends on it.
3. **The rule**: (acceptance, one-sided) at every point, for each strategy and each family with data, the warm
   mean over seeds ≤ the cold mean + the cold standard deviation over seeds; (budget) the smallest b whose
   final error, for every strategy and family, lies within the cold run's final seed standard deviation of
   the final error at the largest budget.

The sweep must have run with cold hand models (``--hand-warm-steps 0``; the sweep's default is warm since
2026-12-22, by this rule's result).
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import sys
import time
from pathlib import Path

from experiments.cli import OneLineParser


def parse_args(argv):
    p = OneLineParser(prog="python -m experiments.hand_budget", description=__doc__,
                      formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("sweep", type=Path, help="a finished sweep's output directory (config.json, checkpoints/)")
    p.add_argument("--budgets", default="50,100,150,300", help="warm step budgets, comma-separated (default 50,100,150,300)")
    p.add_argument("--verify", default="first,last",
                   help="retraining points replayed cold and compared bit for bit with the sweep: 'first,last' "
                        "(default: the bootstrap's end and the end, after every split) or 'all'")
    p.add_argument("--json", type=Path, default=None, help="write everything measured here")
    args = p.parse_args(argv)
    try:
        args.budgets = sorted({int(b) for b in args.budgets.split(",") if b})
    except ValueError:
        p.error(f"--budgets: not a comma-separated list of integers: {args.budgets!r}")
    if not args.budgets or min(args.budgets) < 1:
        p.error("--budgets: give at least one budget ≥ 1")
    if args.verify not in ("first,last", "all"):
        p.error("--verify: 'first,last' or 'all' (the replay is checked before it is used)")
    for f in ("config.json", "runs.npz"):
        if not (args.sweep / f).is_file():
            p.error(f"{args.sweep}: no {f} (not a finished sweep's output directory)")
    if not (args.sweep / "checkpoints").is_dir():
        p.error(f"{args.sweep}: no checkpoints/ (the replay reads the final checkpoint)")
    if args.json is not None and not args.json.parent.is_dir():
        p.error(f"--json: directory {args.json.parent} does not exist")
    return args


def load(sweep: Path):
    """(cfg, final state, runs.npz arrays) of a finished sweep with cold hand models."""
    import numpy as np

    from experiments.options import resolve_args, validate
    from lppa_jax.driver.build import experiment_config
    from lppa_jax.checkpoint import CheckpointStore
    from lppa_jax.driver.codec import load_checkpoint

    args, _ = resolve_args(["--resume", str(sweep)])
    cfg = experiment_config(args, validate(args))
    if cfg.hand is None:
        raise SystemExit(f"error: {sweep} ran with hand models off (--hand-interval 0): nothing to replay")
    if cfg.hand.warm_start:
        raise SystemExit(f"error: {sweep} ran with warm hand models; the rule compares against a cold sweep")
    if cfg.hand_models != "family":
        raise SystemExit(f"error: {sweep} ran with --hand-models {cfg.hand_models}; the replay assumes 'family' "
                         "(a leaf's members at t are not in the final checkpoint)")
    store = CheckpointStore(str(sweep / "checkpoints"), keep=2)
    try:
        state, _ = load_checkpoint(store, cfg, report=lambda line: print(line, file=sys.stderr))
    finally:
        store.close()
    if int(state.t) != cfg.n_interactions:
        raise SystemExit(f"error: {sweep}'s newest checkpoint is at t = {int(state.t)}, not the end "
                         f"({cfg.n_interactions}): finish it with --resume first")
    return cfg, state, dict(np.load(sweep / "runs.npz"))


def regions_at(regions, t: int):
    """The batched regions (R, S) with the leaves they had at boundary t: a split at the step of memory time s
    gives children born s, so at t a node is a leaf if it exists (an initial region, or born < t) and none of
    its children was born before t.  (Boxes and families never change; a held-out point's leaf, and so its
    family where the two initial boxes overlap, does: ``regions.assign`` puts it where it is most central.)"""
    import jax.numpy as jnp

    parent, born, used = regions.parent, regions.born, regions.used
    exists = used & ((parent < 0) | (born < t))
    slots = jnp.arange(parent.shape[-1])
    is_child_of = (parent[:, None, :] == slots[None, :, None]) & (born[:, None, :] < t)   # (R, node, child)
    return regions.replace(leaf=exists & ~jnp.any(is_child_of, axis=-1))


def replay(cfg, state, hand_cfg, points, verbose=True, first=None):
    """(held-out hand error (R, P, 2), the models after each point) at ``points`` with ``hand_cfg``, exactly as the
    sweep's boundary computes it with the memory as it was at each point.  ``first``: (models, error) of the
    first point, already computed (it trains cold whatever the budget), so that it is not trained again."""
    import jax
    import jax.numpy as jnp
    import numpy as np

    from lppa_jax.hand import model as hand_model
    from lppa_jax.driver.boundary import hand_inputs
    from lppa_jax.driver.worlds import hand_key

    params = state.hand_params
    out = np.full((cfg.n_runs, len(points), 2), np.nan, np.float32)
    models = []
    for i, t in enumerate(points):
        start = time.perf_counter()
        if first is not None and i == 0 and t == cfg.n_bootstrap:
            params, err = first
            out[:, 0] = np.asarray(err)
            models.append(params)
            continue
        learners = state.learners.replace(regions=regions_at(state.learners.regions, t))
        owned, slot, family, mask = hand_inputs(learners, state.test, state.test_hand, cfg.hand_models)
        owned = owned & (jnp.arange(owned.shape[-1]) < t)   # the memory as it was at t: rows ≥ t not yet written
        params, err = hand_model.retrain_and_evaluate(
            params, jax.random.fold_in(hand_key(cfg), t), state.hand, owned, state.test_hand, slot, family, mask,
            hand_cfg.at_point(first=t == cfg.n_bootstrap))
        out[:, i] = np.asarray(err)
        models.append(params)
        if verbose:
            print(f"    t = {t}: {time.perf_counter() - start:.0f} s", file=sys.stderr, flush=True)
    return out, models


def judge(cold, warm_by_budget, run_strategy, names, points):
    """The rule's two parts on (R, P, 2) errors (m); every figure in mm for the report."""
    import numpy as np

    def stats(err, s):
        e = err[run_strategy == s] * 1e3                      # (seeds, P, 2)
        return np.nanmean(e, axis=0), np.nanstd(e, axis=0)    # (P, 2)

    out = {"budgets": {}, "points": [int(t) for t in points]}
    for b, warm in warm_by_budget.items():
        ok, rows = True, {}
        for s, name in enumerate(names):
            cm, cs = stats(cold, s)
            wm, _ = stats(warm, s)
            has = np.isfinite(cm) & np.isfinite(wm)
            accepted = bool(np.all(wm[has] <= cm[has] + cs[has]))
            ok &= accepted
            rows[name] = {"accepted": accepted, "warm_mean_mm": np.round(wm, 3).tolist(),
                          "cold_mean_mm": np.round(cm, 3).tolist(), "cold_std_mm": np.round(cs, 3).tolist()}
        out["budgets"][str(b)] = {"accepted_everywhere": ok, "by_strategy": rows}
    largest = max(warm_by_budget)
    chosen = None
    for b in sorted(warm_by_budget):
        within = True
        for s, name in enumerate(names):
            _, cs = stats(cold, s)
            fb, _ = stats(warm_by_budget[b], s)
            fl, _ = stats(warm_by_budget[largest], s)
            has = np.isfinite(fb[-1]) & np.isfinite(fl[-1])
            within &= bool(np.all(np.abs(fb[-1][has] - fl[-1][has]) <= cs[-1][has]))
        out["budgets"][str(b)]["final_within_cold_std_of_largest"] = within
        if chosen is None and within and out["budgets"][str(b)]["accepted_everywhere"]:
            chosen = b
    out["chosen"] = chosen
    return out


def main(argv=None) -> int:
    args = parse_args(sys.argv[1:] if argv is None else argv)
    import numpy as np

    t0 = time.perf_counter()
    cfg, state, arrays = load(args.sweep)
    points = [int(t) for t in arrays["hand_t"]]
    names = [str(n) for n in arrays["strategy_names"]]
    swept = np.asarray(arrays["hand_error"], np.float32)
    check = list(range(len(points))) if args.verify == "all" else sorted({0, len(points) - 1})
    print(f"{args.sweep}: {cfg.n_runs} runs, {len(points)} retraining points; replaying t = "
          f"{[points[i] for i in check]} cold ({cfg.hand.steps} steps, each point from a fresh init) to check the "
          f"replay", file=sys.stderr, flush=True)
    again, models = replay(cfg, state, cfg.hand, [points[i] for i in check])
    first = (models[0], again[:, 0]) if check[0] == 0 else None
    if not np.array_equal(again, swept[:, check], equal_nan=True):
        diff = float(np.nanmax(np.abs(again - swept[:, check])))
        raise SystemExit(f"error: the replay is not the sweep (hand error differs by up to {diff:.3g} m at "
                         f"t = {[points[i] for i in check]}): the rule cannot be judged this way")
    print(f"  the replay equals the sweep's hand error bit for bit at t = {[points[i] for i in check]}",
          file=sys.stderr)
    warm = {}
    for b in args.budgets:
        print(f"  warm, {b} steps after the first point:", file=sys.stderr, flush=True)
        hand_cfg = dataclasses.replace(cfg.hand, warm_start=True, warm_steps=b)
        warm[b] = replay(cfg, state, hand_cfg, points, first=first)[0]
    result = judge(swept, warm, np.asarray(arrays["run_strategy"]), names, points)
    result.update({"sweep": str(args.sweep), "command": "python -m experiments.hand_budget " +
                   " ".join(sys.argv[1:] if argv is None else argv), "verified_points": [points[i] for i in check],
                   "cold_steps": cfg.hand.steps, "wall_s": time.perf_counter() - t0,
                   "date": time.strftime("%Y-%m-%d"),
                   "warm_hand_error_m": {str(b): np.asarray(w).tolist() for b, w in warm.items()}})
    for b in args.budgets:
        r = result["budgets"][str(b)]
        finals = ", ".join(f"{k} {v['warm_mean_mm'][-1][1]:.1f}/{v['warm_mean_mm'][-1][0]:.1f}"
                           for k, v in r["by_strategy"].items())
        print(f"  {b:4d} steps: accepted {'everywhere' if r['accepted_everywhere'] else 'NOT everywhere'}; final "
              f"within the cold std of {max(args.budgets)}'s: {r['final_within_cold_std_of_largest']}; final error "
              f"grasp/push (mm) {finals}")
    cold_final = result["budgets"][str(args.budgets[0])]["by_strategy"]
    print("  cold final grasp/push (mm): " + ", ".join(
        f"{k} {v['cold_mean_mm'][-1][1]:.1f}/{v['cold_mean_mm'][-1][0]:.1f}" for k, v in cold_final.items()))
    print(f"chosen budget: {result['chosen']}" if result["chosen"] is not None else
          "no budget passes both parts of the rule: the warm start stays off")
    if args.json:
        args.json.write_text(json.dumps(result, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
