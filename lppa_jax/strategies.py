"""The three exploration strategies compared in §8.2.2 (SPEC §7), as configurations of one loop.

A strategy is an int32 *traced* value in the learner's parameters, so runs of different strategies are
rows of one vmapped batch:

* ``LPPA``     — ε-greedy choice of the region with the highest learning progress; split by the
                 children's prediction accuracy (§6.3, §6.4).
* ``RANDOM``   — region chosen uniformly at random among the leaves; LPPA splitting.
* ``VARIANCE`` — LP choice as LPPA; split minimising the size-weighted variance of the children's
                 (scaled) effects, the IAC criterion of Oudeyer et al. (2007).
"""
from __future__ import annotations

import jax
import jax.numpy as jnp

LPPA, RANDOM, VARIANCE = 0, 1, 2
STRATEGY_NAMES = ("lppa", "random", "variance")
STRATEGY_IDS = {name: i for i, name in enumerate(STRATEGY_NAMES)}


def strategy_id(name: str) -> int:
    """Integer id of a strategy name; ValueError naming the allowed ones otherwise."""
    try:
        return STRATEGY_IDS[name]
    except KeyError:
        raise ValueError(f"unknown strategy {name!r}; choose from {', '.join(STRATEGY_NAMES)}") from None


def chooses_randomly(strategy: jax.Array) -> jax.Array:
    """True where regions are chosen uniformly instead of by learning progress."""
    return jnp.asarray(strategy) == RANDOM


def splits_by_variance(strategy: jax.Array) -> jax.Array:
    """True where the cut minimises effect variance instead of maximising prediction accuracy."""
    return jnp.asarray(strategy) == VARIANCE
