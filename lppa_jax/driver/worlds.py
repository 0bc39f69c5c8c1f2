"""The world a sweep drives, and the one numbering of its calls and of the sweep's master keys.

Two kinds of world, both batch first (actions (n, 5) -> ``Outcome`` with (n, …) fields):

* ``JaxWorld(execute)`` — pure JAX, ``execute(key, actions)``; the sweep's loop is a ``lax.scan`` around it
  (the toy world, ``toy_world.execute``; the robot world on MJX, ``world.fused.robot_world``).
* ``HostWorld(execute)`` — a host callable, ``execute(call, actions numpy)``; ``call`` is the index of
  the world call (below), so a world that draws random numbers (``toy_world.host_world``) folds it into
  its key and a resumed sweep continues at the right call without writing into the world.  Any plain
  callable ``world(actions)`` (the robot world, whose physics is deterministic) is a host world that
  ignores the index (``as_world``).

World calls are numbered (``WorldCalls``): call 0 draws the shared test set, calls 1..S the bootstrap of
each seed, call S + 1 + j the j-th loop step (a group of K interactions per run with ``batch = K``).  A
pure world gets ``fold_in(world_key, call)`` as its key.
"""
from __future__ import annotations

import dataclasses
from typing import Callable

import jax
import jax.numpy as jnp
import numpy as np

from lppa_jax.outcome import Outcome


@dataclasses.dataclass(frozen=True)
class JaxWorld:
    """A pure JAX world: ``execute(key, actions (n, 5)) -> Outcome`` (batch first).

    ``setup_width``: None (default) runs each set-up call (test set, bootstrap) as one call of its own
    width.  An int W runs them in chunks of W rows through the same jitted function, the last chunk padded
    with copies of its first row and the padding cut off, all chunks with the call's key: for a world whose
    rows are independent and whose outcome does not depend on the key (the robot world on MJX, where every
    width is a compile of minutes on a CPU), so that set-up and loop share one compiled width."""

    execute: Callable
    setup_width: int | None = None


@dataclasses.dataclass(frozen=True)
class HostWorld:
    """A host world: ``execute(call: int, actions (n, 5) numpy) -> Outcome`` (batch first)."""

    execute: Callable


def as_world(world) -> JaxWorld | HostWorld:
    """``world`` itself if it is a ``JaxWorld`` or ``HostWorld``; a plain callable ``world(actions)`` as a
    ``HostWorld`` that ignores the call index."""
    if isinstance(world, (JaxWorld, HostWorld)):
        return world
    if not callable(world):
        raise TypeError(f"a world is a JaxWorld, a HostWorld or a callable world(actions); got {type(world).__name__}")
    return HostWorld(lambda call, actions: world(actions))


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


def in_chunks(fn: Callable, width: int, *rows):
    """``fn(*rows)`` for row arrays of n rows, computed in calls of exactly ``width`` rows: the last call padded
    with copies of its first row and the padding cut off, the pieces joined (numpy leaves).  For a batch-first
    ``fn`` whose rows are independent and whose every new width is a compile (an MJX world)."""
    rows = [np.asarray(x) for x in rows]
    n, pieces = rows[0].shape[0], []
    for start in range(0, n, width):
        k = min(width, n - start)
        padded = [np.concatenate([x[start:start + k], np.repeat(x[start:start + 1], width - k, axis=0)])
                  for x in rows]
        pieces.append(jax.tree.map(lambda y, k=k: np.asarray(y)[:k], fn(*padded)))
    return jax.tree.map(lambda *xs: np.concatenate(xs), *pieces)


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
