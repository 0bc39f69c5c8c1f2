"""Shared tiny learner setup for the learner / splitting / experiment tests (compiled once per session)."""
import functools

import jax
import numpy as np

from lppa_jax import learner, toy_world
from lppa_jax.bootstrap import bootstrap
from lppa_jax.learner import LearnerConfig, LearnerParams
from lppa_jax.world.action import sample_actions

CONFIG = LearnerConfig(memory_size=260, max_regions=8, capacity=64, gamma_len=40, sample_attempts=64)
PARAMS = LearnerParams(split_threshold=40, min_child=10)
N_BOOT = 120


@functools.lru_cache(maxsize=None)
def boot(seed: int = 0):
    actions = sample_actions(jax.random.key(seed), N_BOOT)
    out = toy_world.execute(jax.random.key(100 + seed), actions)
    return bootstrap(np.asarray(actions), jax.tree.map(np.asarray, out), seed=seed)


@functools.lru_cache(maxsize=None)
def state(seed: int = 0, strategy: int = 0):
    """The learner's state after the bootstrap (≈ 20 s un-jitted on the CPU; cached: a state is immutable)."""
    import dataclasses
    return learner.init(jax.random.key(seed), CONFIG, boot(seed), dataclasses.replace(PARAMS, strategy=strategy))


ask = jax.jit(learner.ask)
tell = jax.jit(learner.tell)
execute = jax.jit(toy_world.execute)


def one(out, i=0):
    return jax.tree.map(lambda x: x[i], out)
