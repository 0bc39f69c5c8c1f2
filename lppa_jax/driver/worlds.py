"""The one numbering of a sweep's world calls and of its master keys, and a set-up call of either kind
of world (the kinds themselves: ``lppa_jax.protocols``).

World calls are numbered (``WorldCalls``): call 0 draws the shared test set, calls 1..S the bootstrap of
each seed, call S + 1 + j the j-th loop step (a group of K interactions per run with ``batch = K``).  A
pure world gets ``fold_in(world_key, call)`` as its key.
"""
from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np

from lppa_jax.outcome import Outcome
from lppa_jax.protocols import HostWorld, JaxWorld, in_chunks


@dataclasses.dataclass(frozen=True)
class WorldCalls:
    """The index of every world call of a sweep (static, hashable)."""

    n_seeds: int
    n_bootstrap: int
    batch: int = 1

    TEST = 0

    @classmethod
    def of(cls, cfg) -> "WorldCalls":
        return cls(cfg.n_seeds, cfg.n_bootstrap, cfg.batch)

    def bootstrap(self, seed: int) -> int:
        return 1 + seed

    def loop(self, t):
        """The call of the loop step that starts at memory time ``t`` (int or traced int32)."""
        return 1 + self.n_seeds + (t - self.n_bootstrap) // self.batch


def master_keys(seed: int) -> tuple[jax.Array, jax.Array, jax.Array]:
    """(world key, test-set key, key of every seed's bootstrap and learner) of master seed ``seed``."""
    k_world, k_test, k_seeds = jax.random.split(jax.random.key(seed), 3)
    return k_world, k_test, k_seeds


def seed_keys(seed: int, n_seeds: int) -> jax.Array:
    """(n_seeds,) keys; seed s splits its own into (bootstrap actions, learner, ask keys)."""
    return jax.random.split(master_keys(seed)[2], n_seeds)


def world_key(cfg) -> jax.Array:
    """The key a pure world's calls are folded from (and that a host toy world must be built with)."""
    return master_keys(cfg.seed)[0]


def hand_key(cfg) -> jax.Array:
    """Key of the hand-model retraining (independent of the learner's keys): fold_in(·, t) per point."""
    return jax.random.fold_in(jax.random.key(cfg.seed), 0x48414E44)


def call_world(world: JaxWorld | HostWorld, key: jax.Array, call: int, actions) -> Outcome:
    """One set-up call (test set, bootstrap) of either kind of world."""
    if isinstance(world, JaxWorld):
        execute, call_key = jax.jit(world.execute), jax.random.fold_in(key, call)
        w = world.setup_width
        if w is None or len(actions) == 0:
            return execute(call_key, jnp.asarray(actions))
        chunked = in_chunks(lambda a: execute(call_key, a), w, np.asarray(actions, np.float32))
        return jax.tree.map(jnp.asarray, chunked)
    return world.execute(call, np.asarray(actions))
