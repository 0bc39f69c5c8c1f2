"""Do more Newton iterations bring MJX Warp's categories back to the C engine's?  (a one-off check)

    python docs/results/gpu/2026-12-22-warp-h100/warp_iterations.py N ITERS      e.g. 200 8,32

Needs warp-lang (``pip install -e ".[warp]"``); Warp's kernels run on the CPU as well, so this runs anywhere.
``N`` uniform actions of seed 11 (the physics-cut rule's held-out seed), planned once; at each iteration
limit in ``ITERS`` both engines read the same limit (the compiled model's ``opt.iterations``) and the
categories are compared: Warp against the C engine, and each engine against itself across the limits.
"""
import sys

import jax
import jax.numpy as jnp
import numpy as np

import lppa_jax.world.engine_mjx as engine_mjx
from lppa_jax.outcome import categorize
from lppa_jax.world import DEFAULT, sample_actions
from lppa_jax.world.engine_mujoco import CEngine
from lppa_jax.world.execute import finalize, plan_batch


def categories(raw, reachable):
    return np.asarray(categorize(jax.tree.map(jnp.asarray, finalize(np, raw, reachable, DEFAULT))))


def main(n: int, limits: list[int]) -> None:
    plans = plan_batch(np.asarray(sample_actions(jax.random.key(11), n, DEFAULT)), DEFAULT)
    arm, fingers, reachable = np.asarray(plans.arm), np.asarray(plans.fingers), np.asarray(plans.reachable)
    build_scene = engine_mjx.build_scene
    cats = {}
    for limit in limits:
        def scene_at_limit(config, path=None, limit=limit):
            scene = build_scene(config, path)
            scene.model.opt.iterations = limit
            return scene
        engine_mjx.build_scene = scene_at_limit           # MJX's model is put from this scene
        engine_mjx.make_simulate.cache_clear()
        engine_mjx.batched_simulate.cache_clear()
        c = CEngine(DEFAULT, options={"iterations": limit})
        try:
            c_raw = c.run(arm, fingers)
        finally:
            c.close()
        w_raw = jax.tree.map(np.asarray, engine_mjx.batched_simulate(DEFAULT, "warp", n)(plans.arm, plans.fingers))
        cats[limit] = categories(c_raw, reachable), categories(w_raw, reachable)
        niter = w_raw["solver_niter"]
        print(f"limit {limit}: Warp vs C engine categories agree {np.mean(cats[limit][0] == cats[limit][1]):.3f}; "
              f"Warp's most iterations per reach: median {np.median(niter):.0f}, at the limit in "
              f"{np.mean(niter >= limit):.1%} of reaches", flush=True)
    engine_mjx.build_scene = build_scene
    first, last = limits[0], limits[-1]
    print(f"C engine {first} vs {last}: {np.mean(cats[first][0] == cats[last][0]):.3f}; "
          f"Warp {first} vs {last}: {np.mean(cats[first][1] == cats[last][1]):.3f}")


if __name__ == "__main__":
    main(int(sys.argv[1]), [int(x) for x in sys.argv[2].split(",")])
