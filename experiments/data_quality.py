"""Data quality of each strategy's collected interactions, scored by learners that are no strategy's own.

    python -m experiments.data_quality SWEEP_DIR [SWEEP_DIR ...] --out DIR [--learners knn,forest,lppa_tree]

Reads each sweep's full runs.npz (the interaction memory's floats are needed; a committed record's evidence.npz
lacks them) and its config.json, rebuilds the sweep's held-out test set from its configuration (the same key and
world call as the sweep, ``driver.state.setup``), and for every run fits the learners of
``lppa_jax.results.data_quality`` to that run's valid memory rows.  Writes DIR/table.md and DIR/table.json: per sweep
and learner, each strategy − LPPA paired by seed (mean, 95 % bootstrap and t intervals, both
Bonferroni-corrected over the contrasts against LPPA), beside the same contrast of the sweep's own final test
error (the strategy and its own tree together).  The rebuilt test sets are kept in DIR/cache/ and reused.
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import os
import sys
import time

DEFAULT_LEARNERS = "knn,forest,lppa_tree"
OWN = "own_tree"   # the sweep's own final test error: each strategy with its own tree
LABELS = {OWN: "strategy and its own tree (the sweep's test error)", "knn": "k-nearest neighbours (k = 15)",
          "forest": "random forest (100 trees, random_state 0)",
          "lppa_tree": "LPPA's split rule regrown on the run's data"}


class InputError(Exception):
    pass


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="python -m experiments.data_quality",
        description="Score every strategy's collected interactions (each run's valid memory rows, bootstrap "
                    "included) by the same learners, fitted per run and scored on the sweep's held-out test set by "
                    "the sweep's own test error (mean scaled prediction error of the learner effect); report each "
                    "strategy − LPPA paired by seed, with 95 %% bootstrap and t intervals and their Bonferroni "
                    "correction over the family of contrasts against LPPA.",
        epilog="Learners: knn (k-nearest neighbours, k = 15, on the run's standardised action features), forest "
               "(scikit-learn random forest, 100 trees, random_state 0), lppa_tree (LPPA's learner regrown on the "
               "run's data: its bootstrap state, then each loop interaction told in order to the leaf holding it, "
               "split by LPPA's rule; the slowest). A committed record holds evidence.npz without the memory's "
               "floats; its full runs.npz comes back with "
               "'git show f07f3f3:docs/results/DIR/runs.npz > runs/NAME/runs.npz' (docs/results/README.md), with "
               "its config.json beside it.")
    p.add_argument("sweeps", nargs="+", metavar="SWEEP_DIR", help="a sweep directory holding runs.npz and config.json")
    p.add_argument("--out", required=True, help="directory for table.md, table.json and cache/ (created)")
    p.add_argument("--learners", default=DEFAULT_LEARNERS,
                   help=f"comma-separated, of knn, forest, lppa_tree (default {DEFAULT_LEARNERS})")
    p.add_argument("--reference", default="lppa", help="the strategy every contrast is against (default lppa)")
    p.add_argument("--family-size", type=int, default=None, metavar="M",
                   help="Bonferroni over M contrasts, for contrasts of several sweeps reported as one family (at "
                        "least each sweep's number of contrasts; default: each sweep's own, its strategies other "
                        "than the reference)")
    return p


def check_input(directory: str) -> None:
    """InputError in one line where ``directory`` is not a sweep with its full runs.npz."""
    if not os.path.isdir(directory):
        raise InputError(f"{directory}: no such directory")
    if not os.path.isfile(os.path.join(directory, "runs.npz")):
        if os.path.isfile(os.path.join(directory, "evidence.npz")):
            raise InputError(
                f"{directory} holds evidence.npz, which lacks the interaction memory's floats; recover its full "
                f"runs.npz with 'git show f07f3f3:{directory.rstrip('/')}/runs.npz > runs/NAME/runs.npz' (copy its "
                f"config.json beside it; docs/results/README.md lists which records have one) or rerun its command")
        raise InputError(f"{directory}: no runs.npz (give a sweep's output directory)")
    if not os.path.isfile(os.path.join(directory, "config.json")):
        raise InputError(f"{directory}: no config.json beside runs.npz (copy the sweep's config.json there)")


def check_family(directories, size: int) -> None:
    """InputError in one line where ``size`` is smaller than some sweep's number of contrasts (its strategies but
    the reference)."""
    import numpy as np

    for d in directories:
        with np.load(os.path.join(d, "runs.npz")) as z:
            m = len(z["strategy_names"]) - 1
        if size < max(m, 1):
            raise InputError(f"--family-size {size}: {d} alone holds {m} contrasts; give at least {max(m, 1)}")


def sweep_setup(directory: str):
    """(ExperimentConfig, world, engine record) of a finished sweep, from its config.json."""
    from experiments.options import resolve_args
    from lppa_jax import formats
    from lppa_jax.driver import build

    opts, _ = resolve_args(["--resume", directory])
    cfg = build.experiment_config(opts)
    engine = formats.read_config(os.path.join(directory, "config.json")).get("engine")
    world, _, record = build.world(opts, cfg, engine if isinstance(engine, dict) else None)
    return cfg, world, record


def test_set(directory: str, cfg, world, cache: str):
    """The sweep's held-out test set (numpy dict: actions, effect, valid), rebuilt as the sweep built it or read
    from ``cache``."""
    import numpy as np

    if os.path.isfile(cache):
        with np.load(cache) as z:
            return {k: z[k] for k in z.files}
    from lppa_jax.driver.worlds import WorldCalls, call_world, master_keys
    from lppa_jax.evaluation import make_test_set
    from lppa_jax.protocols import as_world

    w = as_world(world)
    k_world, k_test, _ = master_keys(cfg.seed)
    ts = make_test_set(k_test, cfg.n_test, lambda a: call_world(w, k_world, WorldCalls.TEST, a),
                       cfg.resolved_learner().task)
    out = {"actions": np.asarray(ts.actions), "effect": np.asarray(ts.effect), "valid": np.asarray(ts.valid)}
    os.makedirs(os.path.dirname(cache), exist_ok=True)
    np.savez(cache, **out)
    return out


def lppa_tree_errors(cfg, arrays, test, log) -> tuple:
    """(per-run test error of LPPA's learner regrown on each run's data, check): the check is the largest
    |difference| between the sweep's recorded errors and the same regrowth where it must reproduce them: at the
    bootstrap (every run) and, for the reference strategy's own runs told to their recorded regions, at the end."""
    import jax
    import jax.numpy as jnp
    import numpy as np

    from lppa_jax.results import data_quality as dq
    from lppa_jax import evaluation, learner
    from lppa_jax.driver.worlds import seed_keys
    from lppa_jax.registry import learner_strategies

    lcfg = dataclasses.replace(cfg.resolved_learner(), strategies=learner_strategies(["lppa"]))
    n = cfg.n_bootstrap
    keys = seed_keys(cfg.seed, cfg.n_seeds)
    R = len(arrays["run_seed"])
    states = []
    for r in range(R):
        s, point = int(arrays["run_seed"][r]), int(arrays["run_point"][r])
        params = dataclasses.replace(cfg.point_params(cfg.points[point]), strategy=lcfg.index("lppa"))
        k_learn = jax.random.split(keys[s], 3)[1]
        states.append(learner.init(k_learn, lcfg, dq.bootstrap_result(arrays, r, n), params))
    states = jax.tree.map(lambda *xs: jnp.stack(xs), *states)
    ts = evaluation.TestSet(actions=jnp.asarray(test["actions"]), effect=jnp.asarray(test["effect"]),
                            valid=jnp.asarray(test["valid"]))
    score = jax.jit(jax.vmap(evaluation.test_error, in_axes=(0, None)))
    initial = np.asarray(score(states, ts))
    loop = lambda key: jnp.asarray(arrays[key][:, n:])
    t0 = time.time()
    grown = jax.jit(jax.vmap(dq.replay))(states, loop("memory_actions"), loop("memory_effect"), loop("memory_valid"))
    final = np.asarray(score(grown, ts))
    log(f"  lppa_tree: {R} runs regrown in {time.time() - t0:.0f} s")
    mine = np.flatnonzero(np.asarray(arrays["run_strategy"]) == lcfg.index("lppa"))
    own = jax.tree.map(lambda x: x[mine], states)
    told = jax.jit(jax.vmap(dq.replay))(own, loop("memory_actions")[mine], loop("memory_effect")[mine],
                                         loop("memory_valid")[mine], loop("memory_region")[mine])
    check = {"bootstrap_max_abs_diff": float(np.max(np.abs(initial - arrays["test_error"][:, 0]))),
             "lppa_retold_max_abs_diff": float(np.max(np.abs(np.asarray(score(told, ts)) - arrays["test_error"][mine, -1])))}
    return final, check


def analyse(directory: str, learners, out: str, reference: str, log, family_size: int | None = None) -> dict:
    import numpy as np

    from lppa_jax.results import data_quality as dq
    from lppa_jax.checkpoint import file_digest

    check_input(directory)
    cfg, world, engine = sweep_setup(directory)
    with np.load(os.path.join(directory, "runs.npz")) as z:
        arrays = {k: z[k] for k in z.files}
    from lppa_jax import registry

    swept = [str(s) for s in arrays["strategy_names"]]
    if reference not in swept:
        raise InputError(f"{directory}: no {reference!r} runs (its strategies: {', '.join(swept)})")
    names = list(registry.names())            # run_strategy holds registry ids
    if len(cfg.points) > 1:
        raise InputError(f"{directory}: a grid sweep ({len(cfg.points)} points); give a sweep of one point")
    name = os.path.basename(os.path.normpath(directory))
    t0 = time.time()
    test = test_set(directory, cfg, world, os.path.join(out, "cache", f"{name}-test_set.npz"))
    log(f"{name}: test set of {len(test['valid'])} ({int(test['valid'].sum())} valid) in {time.time() - t0:.0f} s")
    task = cfg.resolved_learner().task
    units = task.units()
    R = len(arrays["run_seed"])
    errors = {OWN: np.asarray(arrays["test_error"][:, -1], np.float64)}
    for learner_name in learners:
        t0 = time.time()
        if learner_name == "lppa_tree":
            errors[learner_name], check = lppa_tree_errors(cfg, arrays, test, log)
            continue
        e = np.empty(R)
        for r in range(R):
            acts, eff = dq.collected(arrays, r)
            if learner_name == "knn":
                e[r] = dq.knn_error(task, units, acts, eff, test["actions"], test["effect"], test["valid"],
                                    arrays["feature_mean"][r], arrays["feature_std"][r])
            else:
                e[r] = dq.forest_error(task, units, acts, eff, test["actions"], test["effect"], test["valid"])
        errors[learner_name] = e
        log(f"  {learner_name}: {R} runs in {time.time() - t0:.0f} s")
    result = {
        "sweep": directory, "runs_npz_sha256": file_digest(os.path.join(directory, "runs.npz")),
        "strategies": swept, "n_train_rows_mean": {names[i]: float(np.mean(
            [arrays["memory_valid"][r].sum() for r in range(R) if arrays["run_strategy"][r] == i]))
            for i in sorted(set(arrays["run_strategy"].tolist()))},
        "test_valid": int(test["valid"].sum()),
        "learners": {},
    }
    if "lppa_tree" in learners:
        result["lppa_tree_check"] = check
    for learner_name, e in errors.items():
        per_strategy = {names[i]: float(np.mean(e[arrays["run_strategy"] == i]))
                        for i in sorted(set(arrays["run_strategy"].tolist()))}
        result["learners"][learner_name] = {
            "label": LABELS[learner_name], "mean_error": per_strategy, "per_run": e.tolist(),
            **dq.contrasts(e, arrays["run_seed"], arrays["run_strategy"], names, reference, family_size=family_size)}
    return result


def _iv(iv) -> str:
    from lppa_jax.results.verdicts.stats import num

    return "—" if iv is None else f"[{num(iv[0], '+.3f')}, {num(iv[1], '+.3f')}]"


def table_md(results: list[dict], argv: list[str]) -> str:
    from lppa_jax.results.verdicts.stats import num

    sizes = sorted({lr["family_size"] for res in results for lr in res["learners"].values()})
    given = "--family-size" in " ".join(argv)
    family = (f"m = {sizes[0]}, given: the contrasts of the sweeps below reported together" if given and len(sizes) == 1
              else "one sweep; m = the strategies other than LPPA")

    lines = ["# Data quality: each strategy − LPPA, paired by seed", "",
             "Command: `python -m experiments.data_quality " + " ".join(argv) + "`", "",
             "Columns: the mean over seeds of (strategy − LPPA) test error (mean scaled prediction error on the sweep's "
             "held-out set, 1.0 = one tolerance; lower is better, so a positive difference means worse than LPPA); its "
             "95 % percentile bootstrap interval and Student-t interval; the same two Bonferroni-corrected over the "
             "family of contrasts against LPPA of one learner (" + family + "; level 1 − 0.05 / m). Row `own_tree` is the sweep's own final test error (the strategy and its own tree "
             "together); the others score every run's collected data by one learner that is the same for all "
             "strategies.", ""]
    for res in results:
        lines += [f"## {os.path.basename(os.path.normpath(res['sweep']))}", "",
                  f"runs.npz SHA-256 {res['runs_npz_sha256'][:12]}; {res['test_valid']} valid test points; mean valid "
                  "training rows per run: " + ", ".join(f"{k} {v:.0f}" for k, v in res["n_train_rows_mean"].items()), ""]
        if "lppa_tree_check" in res:
            c = res["lppa_tree_check"]
            lines += [f"lppa_tree check: regrown bootstrap state vs the sweep's first test error, max |Δ| "
                      f"{c['bootstrap_max_abs_diff']:.2g}; LPPA's runs retold to their recorded regions vs the sweep's "
                      f"final error, max |Δ| {c['lppa_retold_max_abs_diff']:.2g}.", ""]
        lines += ["| learner | strategy | mean error | − LPPA | bootstrap 95 % | t 95 % | Bonferroni bootstrap | "
                  "Bonferroni t | seeds |", "| --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
        for learner_name, lr in res["learners"].items():
            ref = lr["reference"]
            lines.append(f"| {learner_name} | {ref} | {lr['mean_error'][ref]:.4f} | | | | | | |")
            for s, c in lr["contrasts"].items():
                lines.append(f"| {learner_name} | {s} | {lr['mean_error'][s]:.4f} | {num(c['mean'], '+.3f')} | "
                             f"{_iv(c['bootstrap'])} | {_iv(c['t'])} | {_iv(c['bonferroni_bootstrap'])} | "
                             f"{_iv(c['bonferroni_t'])} | {c['n_seeds']} |")
        lines.append("")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    args = parser().parse_args(argv)
    learners = [s.strip() for s in args.learners.split(",") if s.strip()]
    bad = [s for s in learners if s not in LABELS or s == OWN]
    if bad or not learners:
        print(f"data_quality: --learners {args.learners!r}: choose from knn, forest, lppa_tree", file=sys.stderr)
        return 2
    try:
        for d in args.sweeps:
            check_input(d)
        if os.path.exists(args.out) and not os.path.isdir(args.out):
            raise InputError(f"--out {args.out} is a file; give a directory")
        os.makedirs(args.out, exist_ok=True)
        log = lambda msg: print(msg, file=sys.stderr, flush=True)
        if args.family_size is not None:
            check_family(args.sweeps, args.family_size)
        results = [analyse(d, learners, args.out, args.reference, log, args.family_size) for d in args.sweeps]
    except InputError as err:
        print(f"data_quality: {err}", file=sys.stderr)
        return 2
    with open(os.path.join(args.out, "table.json"), "w") as f:
        json.dump({"argv": argv, "results": results}, f, indent=1)
    with open(os.path.join(args.out, "table.md"), "w") as f:
        f.write(table_md(results, argv) + "\n")
    print(f"wrote {os.path.join(args.out, 'table.md')} and table.json")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
