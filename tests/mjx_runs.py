"""Every MJX program the suite runs, in one process: the engine parity of tests/test_world_engines.py.

    python tests/mjx_runs.py OUT_DIR

Run in its own process so that XLA compiles MJX at optimisation level 2 (the suite compiles at level 0,
tests/conftest.py, under which one MJX interaction runs for minutes on a CPU; at XLA's default, level 3, it
runs ≈ 7× slower than at level 2 on the 2-core CPU).  MJX compiles once, at width ``WIDTH``.  Writes

- OUT_DIR/engines.npz: ten actions through the C engine and through MJX (the plan, each engine's raw
  output, then ``finalize``, so that their reflex flags can be compared too);
- OUT_DIR/timing.json.
"""
import json
import os
import sys
import time

import jax
import jax.numpy as jnp
import numpy as np

sys.path.insert(0, os.path.dirname(__file__))
from lppa_jax.protocols import in_chunks  # noqa: E402
from lppa_jax.outcome import categorize  # noqa: E402
from lppa_jax.worlds.robot import DEFAULT  # noqa: E402
from lppa_jax.worlds.robot.action import sample_actions
from lppa_jax.worlds.robot.engine_mjx import batched_simulate  # noqa: E402
from lppa_jax.worlds.robot.engine_mujoco import CEngine  # noqa: E402
from lppa_jax.worlds.robot.execute import finalize, plan_batch  # noqa: E402
from test_world_apparatus import BRIEF_CONTACT_ACTION  # noqa: E402
from test_world_engines import aligned_actions  # noqa: E402

WIDTH = 2    # interactions per MJX call

out_dir = sys.argv[1]
timing = {}


def timed(name, fn):
    t = time.perf_counter()
    value = fn()
    timing[name] = time.perf_counter() - t
    return value


def outcome_arrays(name, o):
    """The Outcome ``o``'s fields and categories as npz entries ``name_field``."""
    arrays = {f"{name}_{f}": np.asarray(getattr(o, f))
              for f in ("effect", "hand", "contact", "contact_time", "valid", "lifted")}
    arrays[f"{name}_category"] = np.asarray(categorize(jax.tree.map(jnp.asarray, o)))
    return arrays


def engine_parity():
    """Three palm-aligned reaches, six uniform actions and one whose contact falls between control instants,
    through both engines from the same plans; MJX in calls of WIDTH rows (rows are independent)."""
    a = jnp.concatenate([aligned_actions([-1.5, 2.0, 0.5]), sample_actions(jax.random.key(11), 6),
                         jnp.asarray([BRIEF_CONTACT_ACTION], jnp.float32)])
    plans = plan_batch(a, DEFAULT)
    arm, fingers = np.asarray(plans.arm), np.asarray(plans.fingers)
    raws = {"c": CEngine(DEFAULT).run(arm, fingers),
            "m": in_chunks(batched_simulate(DEFAULT, None, WIDTH), WIDTH, arm, fingers)}
    out = {}
    for name, raw in raws.items():
        o = finalize(np, {k: np.asarray(v) for k, v in raw.items()}, np.asarray(plans.reachable), DEFAULT)
        out |= outcome_arrays(name, o) | {f"{name}_reflex": np.asarray(raw["reflex"])}
    return out


np.savez(os.path.join(out_dir, "engines.npz"), **timed("engine parity: C engine and MJX, 10 interactions",
                                                       engine_parity))
with open(os.path.join(out_dir, "timing.json"), "w") as f:
    json.dump(timing, f, indent=1)
print(json.dumps(timing, indent=1))
