"""Throughput of the two physics engines on the same reach plans: one timed batch → a table row and the
batch's categories (``python -m experiments.bench world`` and ``bench sweep``'s T3)."""
from __future__ import annotations

import time

import jax
import numpy as np

from lppa_jax.outcome import categorize
from lppa_jax.worlds.robot.action import sample_actions
from lppa_jax.worlds.robot.config import DEFAULT
from lppa_jax.worlds.robot.execute import finalize, plan_batch


def plans_for(n: int, config=None):
    """The reach plans of n uniform actions (key n: every engine and run measures the same ones)."""
    config = config or DEFAULT
    return plan_batch(sample_actions(jax.random.key(n), n, config), config)


def time_c_engine(engine, plans, repeats: int = 3) -> tuple[dict, np.ndarray]:
    """The median of ``repeats`` timed C-engine batches (after a warm-up) → (table row, categories)."""
    cfg = engine.config
    n, steps = plans.arm.shape[0], cfg.steps_per_interaction
    arm, fingers = np.asarray(plans.arm), np.asarray(plans.fingers)
    engine.run(arm[:min(n, engine.nthread)], fingers[:min(n, engine.nthread)])
    walls = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        raw = engine.run(arm, fingers)
        walls.append(time.perf_counter() - t0)
    wall = float(np.median(walls))
    cats = np.asarray(categorize(finalize(np, raw, np.asarray(plans.reachable), cfg)))
    lanes = f"{engine.lanes} lane{'s' if engine.lanes > 1 else ''}"
    return {"engine": f"mujoco C ({engine.nthread} threads, {lanes})", "batch": n, "compile_s": 0.0,
            "solver_niter_max": None, "wall_s": wall, "interactions_per_s": n / wall,
            "env_steps_per_s": n * steps / wall, "ms_per_batched_step": 1e3 * wall / steps}, cats


def time_mjx(impl: str, plans, config=None, graph_mode: str | None = None) -> tuple[dict, np.ndarray]:
    """Compile (timed separately), one untimed and one timed MJX batch → (table row, categories).
    ``graph_mode``: Warp's graph capture (``engine_mjx.make_simulate``); None: MJX's default."""
    from lppa_jax.worlds.robot.engine_mjx import batched_simulate   # MJX (and Warp) only where MJX is timed

    config = config or DEFAULT
    n, steps = plans.arm.shape[0], config.steps_per_interaction
    fn = batched_simulate(config, None if impl == "jax" else impl, n, graph_mode)
    t0 = time.perf_counter()
    compiled = fn.lower(plans.arm, plans.fingers).compile()
    compile_s = time.perf_counter() - t0
    jax.block_until_ready(compiled(plans.arm, plans.fingers))   # first run (allocations)
    t0 = time.perf_counter()
    raw = jax.block_until_ready(compiled(plans.arm, plans.fingers))
    wall = time.perf_counter() - t0
    cats = np.asarray(categorize(finalize(jax.numpy, raw, plans.reachable, config)))
    engine = f"mjx ({impl})" if graph_mode is None else f"mjx ({impl}, graph {graph_mode})"
    return {"engine": engine, "batch": n, "compile_s": compile_s, "wall_s": wall,
            "solver_niter_max": (lambda k: None if k < 0 else k)(int(np.max(raw["solver_niter"]))),
            "interactions_per_s": n / wall,
            "env_steps_per_s": n * steps / wall, "ms_per_batched_step": 1e3 * wall / steps}, cats
