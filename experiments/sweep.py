"""The whole thesis experiment (§8.2, SPEC §10): bootstrap + developmental loop, seeds × strategies.

    python -m experiments.sweep --seeds 10 [--interactions 3000] [--bootstrap 500]
        [--strategies lppa,random,variance] [--world robot|toy] [--backend auto|mjx|mujoco] [--out DIR]

Writes DIR/config.json (resolved configuration), DIR/summary.json (SPEC §10 keys) and DIR/runs.npz
(per-run arrays; see docs/design/learner.md).
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import os
import sys
import time

from lppa_jax.strategies import STRATEGY_NAMES


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, no usage dump, exit 2
        print(f"error: {message}", file=sys.stderr)
        raise SystemExit(2)


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(
        prog="python -m experiments.sweep",
        description="Run LPPA and its comparison strategies (thesis §8.2) for several seeds, vmapped together.",
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    p.add_argument("--seeds", type=int, default=10, help="independent runs per strategy (different bootstrap samples)")
    p.add_argument("--interactions", type=int, default=3000, help="interactions per run, bootstrap included")
    p.add_argument("--bootstrap", type=int, default=500, help="uniformly random bootstrap interactions per run")
    p.add_argument("--strategies", default=",".join(STRATEGY_NAMES), help="comma-separated subset of lppa,random,variance")
    p.add_argument("--world", choices=("robot", "toy"), default="robot", help="robot (UR10 simulation) or toy (analytic)")
    p.add_argument("--backend", choices=("auto", "mjx", "mujoco"), default="auto", help="physics engine (robot world only)")
    p.add_argument("--out", default=None, help="output directory (default: runs/sweep-<world>-<time>)")
    p.add_argument("--test", type=int, default=1000, help="held-out interactions for the generalisation error")
    p.add_argument("--chunk", type=int, default=100, help="steps between evaluations and progress updates")
    p.add_argument("--seed", type=int, default=0, help="master random seed")
    p.add_argument("--split-threshold", type=int, default=None, help="split a region owning more interactions than this (default 280)")
    return p


def validate(args) -> list[str]:
    """Check the arguments before anything compiles; returns the strategy list."""
    strategies = [s.strip() for s in args.strategies.split(",") if s.strip()]
    bad = [s for s in strategies if s not in STRATEGY_NAMES]
    if bad or not strategies:
        raise ValueError(f"--strategies: unknown {','.join(bad) or '(empty)'}; choose from {','.join(STRATEGY_NAMES)}")
    if len(set(strategies)) != len(strategies):
        raise ValueError(f"--strategies: duplicates in {args.strategies}")
    if args.seeds < 1:
        raise ValueError(f"--seeds must be ≥ 1 (got {args.seeds})")
    if args.bootstrap < 10:
        raise ValueError(f"--bootstrap must be ≥ 10 (got {args.bootstrap})")
    if args.interactions <= args.bootstrap:
        raise ValueError(f"--interactions ({args.interactions}) must exceed --bootstrap ({args.bootstrap})")
    if args.test < 1:
        raise ValueError(f"--test must be ≥ 1 (got {args.test})")
    if args.chunk < 1:
        raise ValueError(f"--chunk must be ≥ 1 (got {args.chunk})")
    if args.world == "toy" and args.backend != "auto":
        raise ValueError("--backend applies to --world robot only")
    if args.out is not None and os.path.exists(args.out) and not os.path.isdir(args.out):
        raise ValueError(f"--out {args.out} exists and is not a directory")
    return strategies


def make_world(args):
    """(world for experiment.run_experiment, device description, backend name)."""
    import jax

    from lppa_jax import experiment, toy_world

    device = f"{jax.devices()[0].platform}:{jax.devices()[0].device_kind}"
    if args.world == "toy":
        return experiment.JaxWorld(toy_world.execute), device, "toy (pure JAX)"
    try:
        from lppa_jax.world import execute  # the robot world (written separately)
    except ImportError as err:
        raise RuntimeError(f"--world robot is not available yet (lppa_jax.world.execute: {err}); use --world toy") from None
    backend = args.backend
    return (lambda actions: execute(actions, backend=backend)), device, backend


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        strategies = validate(args)
    except ValueError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2

    import numpy as np
    from tqdm import tqdm

    from lppa_jax import experiment
    from lppa_jax.learner import LearnerParams

    params = LearnerParams() if args.split_threshold is None else LearnerParams(split_threshold=args.split_threshold)
    cfg = experiment.ExperimentConfig(
        n_seeds=args.seeds, strategies=tuple(strategies), n_interactions=args.interactions,
        n_bootstrap=args.bootstrap, n_test=args.test, chunk=args.chunk, seed=args.seed, params=params,
    )
    try:
        cfg.validate()
        world, device, backend = make_world(args)
    except (ValueError, RuntimeError) as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    out = args.out or os.path.join("runs", f"sweep-{args.world}-{time.strftime('%Y%m%d-%H%M%S')}")
    os.makedirs(out, exist_ok=True)
    resolved = {
        "argv": sys.argv[1:] if argv is None else list(argv), "world": args.world, "backend": backend,
        "seeds": cfg.n_seeds, "strategies": list(cfg.strategies), "interactions": cfg.n_interactions,
        "bootstrap": cfg.n_bootstrap, "test": cfg.n_test, "chunk": cfg.chunk, "seed": cfg.seed,
        "learner": {k: v for k, v in dataclasses.asdict(cfg.resolved_learner()).items() if k != "world"},
        "params": {f.name: np.asarray(getattr(cfg.params, f.name)).tolist() for f in dataclasses.fields(cfg.params)},
    }
    with open(os.path.join(out, "config.json"), "w") as f:
        json.dump(resolved, f, indent=2)

    n_steps = cfg.n_interactions - cfg.n_bootstrap
    bar = tqdm(total=n_steps, desc=f"{cfg.n_runs} runs", unit="step")
    done = [0]

    def progress(steps):
        bar.update(steps - done[0])
        done[0] = steps

    result = experiment.run_experiment(cfg, world, progress=progress)
    bar.close()
    summary = experiment.summarize(result)
    summary["timing"] = {
        "wall_s": result.wall_s, "loop_s": result.loop_s,
        "interactions_per_s": cfg.n_runs * n_steps / max(result.loop_s, 1e-9),
        "device": device, "backend": backend,
    }
    with open(os.path.join(out, "summary.json"), "w") as f:
        json.dump(summary, f, indent=1)
    np.savez_compressed(os.path.join(out, "runs.npz"), **experiment.run_arrays(result))
    for name, s in summary["strategies"].items():
        print(f"{name:9s} test error {s['test_error']['mean'][0]:.3f} → {s['test_error']['mean'][-1]:.3f} "
              f"(scaled units), leaves {np.mean(s['counts']['leaves']):.1f}")
    print(f"wrote {out}/config.json, summary.json, runs.npz  ({result.wall_s:.1f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
