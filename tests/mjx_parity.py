"""The same actions through MJX and the C engine, for tests/test_world_engines.py.

Run in its own process (``python tests/mjx_parity.py OUT.npz``) so that XLA compiles MJX at its default
optimisation level: the rest of the suite compiles at level 0 (tests/conftest.py), which would make MJX's
many-step interaction run minutes longer on a CPU.  The engines are called directly (the plan, then each
engine's raw output, then ``finalize``) so that their reflex flags can be compared too.
"""
import os
import sys

import jax
import jax.numpy as jnp
import numpy as np

sys.path.insert(0, os.path.dirname(__file__))
from lppa_jax.outcome import categorize  # noqa: E402
from lppa_jax.world import DEFAULT, sample_actions  # noqa: E402
from lppa_jax.world.engine_mjx import batched_simulate  # noqa: E402
from lppa_jax.world.engine_mujoco import CEngine  # noqa: E402
from lppa_jax.world.execute import finalize, plan_batch  # noqa: E402
from test_world_apparatus import BRIEF_CONTACT_ACTION  # noqa: E402
from test_world_engines import aligned_actions  # noqa: E402

a = jnp.concatenate([aligned_actions([-1.5, 2.0, 0.5]), sample_actions(jax.random.key(11), 6),
                     jnp.asarray([BRIEF_CONTACT_ACTION], jnp.float32)])
plans = plan_batch(a, DEFAULT)
raws = {"c": CEngine(DEFAULT).run(np.asarray(plans.arm), np.asarray(plans.fingers)),
        "m": jax.tree.map(np.asarray, batched_simulate(DEFAULT, None, a.shape[0])(plans.arm, plans.fingers))}
out = {}
for name, raw in raws.items():
    o = finalize(np, {k: np.asarray(v) for k, v in raw.items()}, np.asarray(plans.reachable), DEFAULT)
    o = jax.tree.map(jnp.asarray, o)
    out |= {f"{name}_category": np.asarray(categorize(o)), f"{name}_effect": np.asarray(o.effect),
            f"{name}_contact_time": np.asarray(o.contact_time), f"{name}_hand": np.asarray(o.hand),
            f"{name}_contact": np.asarray(o.contact), f"{name}_reflex": np.asarray(raw["reflex"])}
np.savez(sys.argv[1], **out)
