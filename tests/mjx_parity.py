"""The same actions through MJX and the C engine, for tests/test_world_engines.py.

Run in its own process (``python tests/mjx_parity.py OUT.npz``) so that XLA compiles MJX at its default
optimisation level: the rest of the suite compiles at level 0 (tests/conftest.py), which would make MJX's
many-step interaction run minutes longer on a CPU.
"""
import os
import sys

import jax
import jax.numpy as jnp
import numpy as np

sys.path.insert(0, os.path.dirname(__file__))
from lppa_jax.outcome import categorize  # noqa: E402
from lppa_jax.world import execute, sample_actions  # noqa: E402
from test_world_engines import aligned_actions  # noqa: E402

a = jnp.concatenate([aligned_actions([-1.5, 2.0, 0.5]), sample_actions(jax.random.key(11), 7)])
out = {}
for name, backend in (("c", "mujoco"), ("m", "mjx")):
    o = execute(a, backend=backend)
    out |= {f"{name}_category": np.asarray(categorize(o)), f"{name}_effect": np.asarray(o.effect),
            f"{name}_contact_time": np.asarray(o.contact_time), f"{name}_hand": np.asarray(o.hand),
            f"{name}_contact": np.asarray(o.contact)}
np.savez(sys.argv[1], **out)
