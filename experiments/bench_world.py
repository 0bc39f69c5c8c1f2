"""Physics throughput of both engines at several batch widths.

    python -m experiments.bench world [--sizes 1,30,1024,4096] [--c-sizes 1,30,256] [--c-lanes 1,2]
                                      [--plan-sizes 32,256] [--json FILE] [--calibrate] [--mjx-cpu]
                                      [--impl auto|jax|warp] [--graph-modes WARP,NONE] [--c-repeats N]

Reports, per engine and batch width, interactions/s and physics env-steps/s of whole reach interactions
(the same plans on both engines), with MJX's compile time measured separately, and the IK planner's
time per batch of plans on each device (JAX's default device and, on a GPU machine, the host CPU).
``--calibrate`` stores the smallest measured width at which MJX beat the C engine, which
``backend="auto"`` then uses on this machine.  MJX on a CPU is ~100× slower than the C engine and is
skipped there unless ``--mjx-cpu``.  ``--graph-modes`` times MJX Warp once per CUDA graph capture mode
(``engine_mjx.make_simulate``); ``--c-repeats`` is the number of timed C-engine batches (their median).
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

from experiments.cli import OneLineParser


def _sizes(text: str) -> list[int]:
    if text.strip().lower() == "none":
        return []
    try:
        sizes = [int(s) for s in text.split(",") if s]
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a comma-separated list of integers: {text!r}")
    if not sizes or min(sizes) < 1 or max(sizes) > 65536:
        raise argparse.ArgumentTypeError(f"batch sizes must be in [1, 65536]: {text!r}")
    return sizes


def parse_args(argv):
    p = OneLineParser(prog="python -m experiments.bench world", description=__doc__,
                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--sizes", type=_sizes, default=None,
                   help="MJX batch widths, or none (default 1,30,1024,4096 on a GPU; 1,4 with --mjx-cpu)")
    p.add_argument("--c-sizes", type=_sizes, default=None,
                   help="C-engine batch widths, or none (default 1,30,256; on a GPU host also 1024)")
    p.add_argument("--c-lanes", type=_sizes, default=None,
                   help="lane counts the C engine is timed with, e.g. 1,2 (default: its default, 2 lanes)")
    p.add_argument("--plan-sizes", type=_sizes, default=[32, 256],
                   help="widths the IK planner is timed at on each device, or none (default 32,256)")
    p.add_argument("--json", type=Path, default=None, help="write the table as JSON")
    p.add_argument("--calibrate", action="store_true", help="store the measured MJX/C crossover for auto")
    p.add_argument("--mjx-cpu", action="store_true", help="also time MJX when JAX runs on the CPU")
    p.add_argument("--impl", choices=("auto", "jax", "warp"), default="auto",
                   help="MJX implementation (default: warp when installed on a GPU, else jax)")
    p.add_argument("--graph-modes", default=None,
                   help="Warp only: comma-separated graph capture modes to time each MJX width with, from "
                        "WARP,NONE,WARP_STAGED,WARP_STAGED_EX (default: MJX's own, WARP on a GPU)")
    p.add_argument("--c-repeats", type=int, default=3, help="timed C-engine batches per width, median (default 3)")
    args = p.parse_args(argv)
    if args.c_repeats < 1:
        p.error(f"--c-repeats must be ≥ 1 (got {args.c_repeats})")
    if args.graph_modes is not None:
        modes = [m.strip().upper() for m in args.graph_modes.split(",") if m.strip()]
        bad = [m for m in modes if m not in GRAPH_MODES]
        if bad or not modes:
            p.error(f"--graph-modes: unknown mode {','.join(bad) or '(none)'}; choose from {','.join(GRAPH_MODES)}")
        if args.impl == "jax":
            p.error("--graph-modes is a Warp option; it cannot go with --impl jax")
        args.graph_modes = modes
    return args


GRAPH_MODES = ("WARP", "NONE", "WARP_STAGED", "WARP_STAGED_EX")


def time_plans(widths, repeats: int = 20) -> list[dict]:
    """``plan_batch`` per width on JAX's default device and, where that is not the CPU, the host CPU:
    first call (compile included) and the median of ``repeats`` timed calls, arm targets fetched (a sweep
    plans on the default device, ``execute.plan_batch``)."""
    import jax
    import numpy as np

    from lppa_jax.worlds.robot import DEFAULT
    from lppa_jax.worlds.robot.action import sample_actions
    from lppa_jax.worlds.robot.execute import plan_batch

    devices = [("default", None)] + ([("host cpu", jax.devices("cpu")[0])] if jax.default_backend() != "cpu" else [])
    rows = []
    for n in widths:
        actions = np.asarray(sample_actions(jax.random.key(n), n, DEFAULT), np.float32)
        for name, device in devices:
            t0 = time.perf_counter()
            np.asarray(plan_batch(actions, DEFAULT, device).arm)
            first = time.perf_counter() - t0
            times = []
            for _ in range(repeats):
                t0 = time.perf_counter()
                np.asarray(plan_batch(actions, DEFAULT, device).arm)
                times.append(time.perf_counter() - t0)
            where = jax.devices()[0].platform if device is None else "cpu"
            rows.append({"width": n, "device": f"{name} ({where})", "first_s": first,
                         "median_ms": 1e3 * float(np.median(times))})
        for row in rows[-len(devices):]:
            print(f"  IK plans, width {n} on {row['device']}: first call {row['first_s']:.1f} s, "
                  f"then {row['median_ms']:.1f} ms (median of {repeats})", flush=True)
    return rows


def main(argv=None) -> int:
    args = parse_args(sys.argv[1:] if argv is None else argv)
    import jax
    import numpy as np

    from lppa_jax.labels import CATEGORY_NAMES
    from lppa_jax.worlds.robot import DEFAULT
    from lppa_jax.worlds.robot.execute import mjx_backend
    from lppa_jax.worlds.robot.engine_mujoco import CEngine
    from lppa_jax.worlds.robot.execute import CALIBRATION_FILE, machine_key
    from lppa_jax.worlds.robot.timing import plans_for, time_c_engine, time_mjx

    gpu = jax.default_backend() != "cpu"
    impl = {"auto": mjx_backend()}.get(args.impl, args.impl)
    mjx_sizes = args.sizes if args.sizes is not None else (
        [1, 30, 1024, 4096] if gpu else ([1, 4] if args.mjx_cpu else []))
    c_sizes = args.c_sizes if args.c_sizes is not None else ([1, 30, 256, 1024] if gpu else [1, 30, 256])
    steps = DEFAULT.steps_per_interaction
    rows, cats = [], {}
    dev = jax.devices()[0]
    print(f"device: {getattr(dev, 'device_kind', dev.platform)}; host cores: {os.cpu_count()}; "
          f"{steps} physics steps per interaction (dt {DEFAULT.timestep} s)", flush=True)

    def partial():   # rows so far, in case a long benchmark is cut off
        if args.json:
            args.json.write_text(json.dumps({"device": str(getattr(dev, "device_kind", dev.platform)),
                                             "host_cores": os.cpu_count(), "partial": True, "rows": rows}, indent=2))

    plan_rows = time_plans(args.plan_sizes)
    for lanes in args.c_lanes or [None]:
        engine = CEngine(DEFAULT, lanes=lanes)
        for n in c_sizes:
            row, cats[("c", n)] = time_c_engine(engine, plans_for(n), repeats=args.c_repeats)
            rows.append(row)
            partial()
            print(f"  C engine, {engine.lanes} lane(s), batch {n}: {row['interactions_per_s']:.1f} interactions/s",
                  flush=True)
    if args.graph_modes is not None and impl != "warp":
        print(f"--graph-modes needs MJX Warp; this machine's MJX is {impl}", file=sys.stderr)
        return 2
    for n, mode in [(n, m) for n in mjx_sizes for m in (args.graph_modes or [None])]:
        row, cat = time_mjx(impl, plans_for(n), graph_mode=mode)
        row["graph_mode"] = mode
        if mode is None or mode == args.graph_modes[0]:
            cats[("mjx", n)] = cat
        rows.append(row)
        partial()
        print(f"  {row['engine']}, batch {n}: compile {row['compile_s']:.1f} s, {row['interactions_per_s']:.1f} "
              f"interactions/s, {row['env_steps_per_s']:.0f} env-steps/s, solver ≤ {row['solver_niter_max']} "
              f"iterations (None: not reported by this backend)", flush=True)

    limit = engine.model.opt.iterations
    print(f"\n{'engine':34s} {'batch':>6s} {'compile s':>10s} {'interact/s':>11s} {'env-steps/s':>12s} {'ms/step':>8s}"
          f" {'solver it':>9s}")
    for r in rows:
        print(f"{r['engine']:34s} {r['batch']:6d} {r['compile_s']:10.1f} {r['interactions_per_s']:11.1f} "
              f"{r['env_steps_per_s']:12.0f} {r['ms_per_batched_step']:8.3f} "
              + (f"{r['solver_niter_max']:4d}/{limit}" if r["solver_niter_max"] is not None else "        —"))
    print("solver it: most constraint-solver iterations any MJX physics step used, against the limit "
          "(— where the backend does not report it: the C engine here, MJX's JAX backend)")
    c_rate = {r["batch"]: r["env_steps_per_s"] for r in rows if r["engine"].startswith("mujoco")}
    best_c = max(c_rate.values()) if c_rate else 0.0
    for r in rows:
        if r["engine"].startswith("mjx") and best_c:
            r["speedup_vs_best_c"] = r["env_steps_per_s"] / best_c
            print(f"  MJX at {r['batch']}: {r['speedup_vs_best_c']:.2f}× the C engine's best ({best_c:.0f} env-steps/s)")
    for r in rows:
        key = ("c" if r["engine"].startswith("mujoco") else "mjx", r["batch"])
        r["fractions"] = {name: float(np.mean(cats[key] == i)) for i, name in enumerate(CATEGORY_NAMES)}
    agreement = {n: float(np.mean(cats[("c", n)] == cats[("mjx", n)])) for (kind, n) in cats
                 if kind == "mjx" and ("c", n) in cats}
    for n, a in sorted(agreement.items()):
        print(f"  same {n} actions on both engines: categories agree on {100 * a:.1f} %")
    result = {"device": str(getattr(dev, "device_kind", dev.platform)), "host_cores": os.cpu_count(),
              "steps_per_interaction": steps, "rows": rows, "category_agreement": agreement, "plans": plan_rows}
    if args.calibrate:
        wins = sorted(r["batch"] for r in rows if r.get("speedup_vs_best_c", 0) > 1.0)
        crossover = wins[0] if wins else 1 << 30
        table = {}
        if CALIBRATION_FILE.exists():
            try:
                table = json.loads(CALIBRATION_FILE.read_text())
            except ValueError:
                table = {}
        table.setdefault(machine_key(), {})[impl] = crossover
        CALIBRATION_FILE.parent.mkdir(parents=True, exist_ok=True)
        CALIBRATION_FILE.write_text(json.dumps(table, indent=2))
        result["crossover"] = crossover
        print(f"calibration: MJX ({impl}) from batch {crossover} on {machine_key()} -> {CALIBRATION_FILE}")
    if args.json:
        args.json.write_text(json.dumps(result, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
