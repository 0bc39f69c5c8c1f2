"""Targets T1–T4 of the speed-and-scale work, each measured in this run beside its target.

    python -m experiments.bench sweep [--targets T1,T2,T3,T4] [--json FILE] [--scale F] [--world robot|toy]
        [--batch K] [--backend auto|mjx|mujoco] [--hand-warm-steps N]

T1  the whole thesis sweep (3 strategies × 10 seeds × 3000 interactions, 500 bootstrap, hand models on,
    one interaction per run per step), compile included            — target ≤ 300 s on one GPU machine
T2  a 1000-run hyper-parameter grid (100 points of ε × τ × ω × split threshold, × 10 seeds, LPPA) of
    300 loop interactions each after the 500-interaction bootstrap  — target ≤ 600 s on one GPU machine
T3  GPU physics at batch 4096 against the C engine on all host cores, same plans, both timed here, with
    the categories of both engines compared and MJX's solver iterations against their limit — target ≥ 10×
T4  T1 on a CPU-only machine with the C engine                      — target ≤ 1800 s on 2 cores

T1 and T4 are the same measurement: on a machine with a GPU it is reported as T1, on a CPU-only machine
as T4.  T3 needs a GPU.  ``--scale F`` shrinks the interaction counts of T1/T2/T4 by F (bootstrap and loop
alike; for trying the script, not for the table), ``--world toy`` runs them on the analytic toy world.
``--batch K`` runs T1/T2/T4 with K interactions per run per loop step (``sweep --batch``); T1 and T4 ask
for the exact one-at-a-time loop, so with K > 1 they are reported but never counted as met.
``--backend`` is the robot world's engine for T1/T2/T4 (``sweep --backend``); run the command once per backend
on the same machine to compare them.
``--hand-warm-steps N`` runs T1/T4 with warm-started hand retraining (``sweep --hand-warm-steps``); run it
once with and once without on the same machine to compare time and held-out hand error.
"""
from __future__ import annotations

import argparse
import json
import os
import signal
import sys
import threading
import time
from pathlib import Path

from experiments.cli import OneLineParser
from lppa_jax.timing import Phases, active, render as render_phases

TARGETS = {"T1": 300.0, "T2": 600.0, "T3": 10.0, "T4": 1800.0}
GRID = "epsilon=0.05,0.1,0.2,0.3,0.5 tau=5,10 omega=15,25 split_threshold=160,200,240,280,320"


def _targets(text: str) -> list[str]:
    names = [t.strip().upper() for t in text.split(",") if t.strip()]
    bad = [t for t in names if t not in TARGETS]
    if bad or not names:
        raise argparse.ArgumentTypeError(f"unknown target {','.join(bad) or '(none)'}; choose from T1,T2,T3,T4")
    return names


def _scale(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}")
    if not 0.0 < v <= 1.0:
        raise argparse.ArgumentTypeError(f"must be in (0, 1] (got {text})")
    return v


def parse_args(argv):
    p = OneLineParser(prog="python -m experiments.bench sweep", description=__doc__,
                      formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--targets", type=_targets, default=["T1", "T2", "T3", "T4"],
                   help="comma-separated subset of T1,T2,T3,T4 (default: all that this machine can run)")
    p.add_argument("--json", type=Path, default=None, help="write the table as JSON")
    p.add_argument("--scale", type=_scale, default=1.0, help="shrink interaction counts by this factor (default 1)")
    p.add_argument("--world", choices=("robot", "toy"), default="robot", help="world of T1/T2/T4 (default robot)")
    p.add_argument("--t3-batch", type=int, default=4096, help="batch width of T3 (default 4096)")
    p.add_argument("--batch", type=int, default=1,
                   help="interactions per run per loop step for T1/T2/T4 (sweep --batch; default 1, exact)")
    p.add_argument("--backend", choices=("auto", "mjx", "mujoco"), default="auto",
                   help="robot world engine of T1/T2/T4 (sweep --backend; default auto)")
    p.add_argument("--hand-warm-steps", type=int, default=None,
                   help="T1/T4: hand retraining with N Adam steps after the first point (sweep --hand-warm-steps; "
                        "default: the sweep's, warm 300; 0: cold)")
    p.add_argument("--out", default=None, help="output directory of the T1/T4 sweep, kept (default: a temporary "
                                               "one, removed afterwards)")
    args = p.parse_args(argv)
    if args.json is not None and not args.json.parent.is_dir():
        p.error(f"--json {args.json}: directory {args.json.parent} does not exist")
    if args.batch < 1:
        p.error(f"--batch must be ≥ 1 (got {args.batch})")
    if args.hand_warm_steps is not None and args.hand_warm_steps < 0:
        p.error(f"--hand-warm-steps must be ≥ 0 (got {args.hand_warm_steps})")
    if not 1 <= args.t3_batch <= 65536:
        p.error(f"--t3-batch must be in [1, 65536] (got {args.t3_batch})")
    return args


def _world(name: str, backend: str = "auto"):
    """T2's world."""
    from lppa_jax import experiment
    from lppa_jax.worlds import toy
    from lppa_jax.worlds.robot.execute import execute

    if name == "toy":
        return experiment.JaxWorld(toy.execute)
    return lambda actions: execute(actions, backend=backend)


def _scaled(n: int, scale: float, floor: int) -> int:
    return max(floor, int(round(n * scale)))


def thesis_sweep(args) -> dict:
    """T1 / T4: ``python -m experiments.sweep --seeds 10`` itself (figures and report included), timed end to
    end; its outputs land in ``--out``."""
    import subprocess
    import tempfile

    boot = _scaled(500, args.scale, 20)
    out = args.out or tempfile.mkdtemp(prefix="bench-sweep-")
    argv = ["--seeds", "10", "--out", out, "--world", args.world]
    if args.batch > 1:
        argv += ["--batch", str(args.batch)]
    if args.world != "toy" and args.backend != "auto":
        argv += ["--backend", args.backend]
    if args.hand_warm_steps is not None:
        argv += ["--hand-warm-steps", str(args.hand_warm_steps)]
    if args.scale != 1.0:
        argv += ["--bootstrap", str(boot), "--interactions", str(boot + _scaled(2500, args.scale, 10)),
                 "--test", str(_scaled(1000, args.scale, 20))]
    t0 = time.perf_counter()
    code = None
    try:
        code = subprocess.run([sys.executable, "-m", "experiments.sweep", *argv]).returncode
        wall = time.perf_counter() - t0
        if code in (130, 143):          # stopped: the sweep has said where it stopped and how to resume, in one line
            raise SystemExit(code)
        if code != 0:
            raise RuntimeError(f"python -m experiments.sweep {' '.join(argv)} exited with {code}")
        with open(os.path.join(out, "summary.json")) as f:
            timing = json.load(f)["timing"]
        with open(os.path.join(out, "config.json")) as f:
            config = json.load(f)
    finally:
        # nothing is left outside --out unless asked (the sweep's files were a means), but a stopped sweep's
        # directory stays: its one line names it for --resume
        if args.out is None and code not in (130, 143):
            import shutil

            shutil.rmtree(out, ignore_errors=True)
    return {"wall_s": wall, "runs": 10 * len(config["strategies"]), "interactions_per_run": config["interactions"],
            "loop_interactions_per_s": timing["interactions_per_s"], "devices": timing.get("devices", 1),
            "hand_models": config["hand"] is not None, "hand_warm_steps": (config["hand"] or {}).get("warm_steps") if (config["hand"] or {}).get("warm_start") else 0, "batch": args.batch, "out": args.out, "backend": args.backend,
            "phases": timing.get("phases", {}),
            "command": "python -m experiments.sweep " + " ".join(argv)}


def grid_sweep(args) -> dict:
    """T2: 100 grid points × 10 seeds of LPPA, 300 loop interactions each."""
    from lppa_jax import experiment
    from experiments.options import parse_grid

    boot = _scaled(500, args.scale, 20)
    grid = parse_grid(GRID)
    cfg = experiment.ExperimentConfig(n_seeds=10, strategies=("lppa",), n_interactions=boot + _scaled(300, args.scale, 10),
                                      n_bootstrap=boot, n_test=_scaled(1000, args.scale, 20), grid=grid,
                                      batch=args.batch).validate()
    t0 = time.perf_counter()
    result = experiment.run_experiment(cfg, _world(args.world, args.backend),
                                       report=lambda line: None)
    wall = time.perf_counter() - t0
    return {"wall_s": wall, "runs": cfg.n_runs, "grid_points": len(grid), "loop_interactions_per_run":
            cfg.n_interactions - cfg.n_bootstrap, "devices": result.n_devices, "hand_models": cfg.hand is not None,
            "batch": cfg.batch, "backend": args.backend,
            "loop_interactions_per_s": cfg.n_runs * (cfg.n_interactions - cfg.n_bootstrap) / result.loop_s,
            "phases": result.phases}


def gpu_physics(args) -> dict:
    """T3: MJX (Warp when installed) against the C engine on every host core, the same plans."""
    import numpy as np

    from lppa_jax.worlds.robot import DEFAULT
    from lppa_jax.worlds.robot.execute import mjx_backend
    from lppa_jax.worlds.robot.engine_mujoco import CEngine
    from lppa_jax.worlds.robot.timing import plans_for, time_c_engine, time_mjx

    impl = mjx_backend()
    plans = plans_for(args.t3_batch)
    engine = CEngine(DEFAULT)
    c_row, c_cat = time_c_engine(engine, plans)
    g_row, g_cat = time_mjx(impl, plans)
    return {"ratio": g_row["env_steps_per_s"] / c_row["env_steps_per_s"], "mjx": g_row, "c_engine": c_row,
            "category_agreement": float(np.mean(c_cat == g_cat)), "solver_limit": int(engine.model.opt.iterations),
            "impl": impl, "batch": args.t3_batch}


def stop_handler(start: float):
    """The SIGTERM handler (``timeout``, a batch scheduler's limit): print where the time went so far, then
    exit 124, so that a benchmark stopped before its end still says which phase held it."""
    def handler(signum, frame):
        print(f"\nstopped by signal {signum} after {time.perf_counter() - start:.0f} s; phases so far:\n"
              + (active() or Phases()).render(), flush=True)
        sys.exit(124)

    return handler


def main(argv=None) -> int:
    args = parse_args(sys.argv[1:] if argv is None else argv)
    if threading.current_thread() is not threading.main_thread():   # signals can only be set there
        return _run(args)
    before = signal.signal(signal.SIGTERM, stop_handler(time.perf_counter()))
    try:
        return _run(args)
    finally:
        signal.signal(signal.SIGTERM, before)


def _run(args) -> int:
    import jax

    dev = jax.devices()[0]
    gpu = jax.default_backend() != "cpu"
    card = getattr(dev, "device_kind", dev.platform)
    where = f"{card} ({len(jax.devices())} device(s)), {os.cpu_count()} host cores"
    print(f"machine: {where}; scale {args.scale}; world {args.world}; backend {args.backend}", flush=True)
    rows = []
    measured_sweep = None
    for name in args.targets:
        row = {"target": name, "goal": TARGETS[name], "machine": where}
        if name in ("T1", "T4"):
            applies = gpu if name == "T1" else not gpu
            if not applies:
                row["skipped"] = "needs a GPU machine" if name == "T1" else "measured on a CPU-only machine"
            else:
                if measured_sweep is None:
                    print(f"{name}: the thesis sweep …", flush=True)
                    measured_sweep = thesis_sweep(args)
                row.update(measured_sweep, value=measured_sweep["wall_s"], unit="s",
                           met=measured_sweep["wall_s"] <= TARGETS[name] and args.scale == 1.0 and args.batch == 1)
        elif name == "T2":
            print("T2: the 1000-run grid sweep …", flush=True)
            r = grid_sweep(args)
            row.update(r, value=r["wall_s"], unit="s", met=r["wall_s"] <= TARGETS[name] and args.scale == 1.0)
        elif name == "T3":
            if not gpu:
                row["skipped"] = "needs a GPU"
            else:
                print(f"T3: GPU physics at batch {args.t3_batch} …", flush=True)
                r = gpu_physics(args)
                row.update(r, value=r["ratio"], unit="×", met=r["ratio"] >= TARGETS[name] and args.t3_batch >= 4096)
        rows.append(row)
        _print_row(row)
        if row.get("phases"):
            print(render_phases(row["phases"]), flush=True)
    print("\n" + table(rows))
    if args.json:
        args.json.write_text(json.dumps({"machine": where, "scale": args.scale, "world": args.world,
                                         "date": time.strftime("%Y-%m-%d"), "rows": rows}, indent=2, default=float))
    return 0


def _print_row(row: dict) -> None:
    if "skipped" in row:
        print(f"{row['target']}: skipped ({row['skipped']})", flush=True)
    else:
        print(f"{row['target']}: {row['value']:.2f} {row['unit']} (target {row['goal']:g})", flush=True)


def table(rows: list[dict]) -> str:
    lines = ["| target | goal | measured | met | detail |", "| --- | --- | --- | --- | --- |"]
    for r in rows:
        goal = f"≥ {r['goal']:g} ×" if r["target"] == "T3" else f"≤ {r['goal']:g} s"
        if "skipped" in r:
            lines.append(f"| {r['target']} | {goal} | — | — | skipped: {r['skipped']} |")
            continue
        if r["target"] == "T3":
            detail = (f"MJX {r['impl']} {r['mjx']['env_steps_per_s']:.3g} vs C engine "
                      f"{r['c_engine']['env_steps_per_s']:.3g} env-steps/s at batch {r['batch']}; categories agree "
                      f"{100 * r['category_agreement']:.1f} %; solver ≤ {r['mjx']['solver_niter_max'] or '?'}/{r['solver_limit']} "
                      f"iterations; compile {r['mjx']['compile_s']:.0f} s")
            value = f"{r['value']:.2f} ×"
        else:
            detail = (f"{r['runs']} runs, {r['loop_interactions_per_s']:.0f} loop interactions/s, "
                      f"{r['devices']} device(s), hand models {'on' if r['hand_models'] else 'off'}"
                      + (f", {r['batch']} interactions per run per step" if r.get("batch", 1) > 1 else "")
                      + (f", backend {r['backend']}" if r.get("backend", "auto") != "auto" else "")
                      + (f", hand warm start {r['hand_warm_steps']} steps" if r.get("hand_warm_steps") else ""))
            value = f"{r['value']:.0f} s"
        lines.append(f"| {r['target']} | {goal} | {value} | {'yes' if r['met'] else 'no'} | {detail} |")
    return "\n".join(lines)


if __name__ == "__main__":
    sys.exit(main())
