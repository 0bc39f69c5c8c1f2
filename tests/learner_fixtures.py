"""Shared tiny learner setup for the learner / splitting / experiment tests (compiled once per session)."""
import functools

import jax
import numpy as np

from lppa_jax import learner
from lppa_jax.worlds import toy
from lppa_jax.bootstrap import bootstrap
from lppa_jax.learner import LearnerConfig, LearnerParams
from lppa_jax.worlds.robot.action import sample_actions
from lppa_jax.worlds.robot.task import REACH

CONFIG = LearnerConfig(memory_size=260, max_regions=8, capacity=64, gamma_len=40, sample_attempts=64, world=REACH)
PARAMS = LearnerParams(split_threshold=40, min_child=10)
N_BOOT = 120


@functools.lru_cache(maxsize=None)
def boot(seed: int = 0):
    actions = sample_actions(jax.random.key(seed), N_BOOT)
    out = toy.execute(jax.random.key(100 + seed), actions)
    return bootstrap(np.asarray(actions), jax.tree.map(np.asarray, out), seed=seed, world=REACH)


@functools.lru_cache(maxsize=None)
def state(seed: int = 0, strategy: int = 0):
    """The learner's state after the bootstrap (≈ 20 s un-jitted on the CPU; cached: a state is immutable)."""
    import dataclasses
    return learner.init(jax.random.key(seed), CONFIG, boot(seed), dataclasses.replace(PARAMS, strategy=strategy))


ask = jax.jit(learner.ask)
tell = jax.jit(learner.tell)
execute = jax.jit(toy.execute)


def one(out, i=0):
    return jax.tree.map(lambda x: x[i], out)


def sharded_sweep_config():
    """The tiny sweep of tests/test_sharding.py: 2 seeds × 2 grid points × 2 strategies = 8 runs, hand models
    on.  One config for the 4-device run and the two-process run, so that one single-device reference serves
    both.  Split threshold 20: the 60 loop steps over two regions must split some."""
    import dataclasses

    from lppa_jax import experiment as ex
    from lppa_jax.hand.model import HandModelConfig

    return ex.ExperimentConfig(n_seeds=2, strategies=("lppa", "random"), n_interactions=180, n_bootstrap=120,
                               n_test=60, chunk=30, learner=CONFIG,
                               params=dataclasses.replace(PARAMS, split_threshold=20),
                               grid=((("epsilon", 0.1),), (("epsilon", 0.5), ("tau", 8))),
                               hand=HandModelConfig(hidden_size=8, steps=5, batch_size=8, retrain_interval=60))
