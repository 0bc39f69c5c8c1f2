"""The three strategies §8.2.2 compares, as values of ``strategy.Strategy``:

* ``LPPA``     — ε-greedy choice of the region with the highest learning progress; split by the
                 children's prediction accuracy (§6.3, §6.4).
* ``RANDOM``   — region chosen uniformly at random among the leaves; LPPA splitting.
* ``VARIANCE`` — LP choice as LPPA; split minimising the size-weighted variance of the children's
                 (scaled) effects, the IAC criterion of Oudeyer et al. (2007).

The two peers from the learning-progress literature, R-IAC and ALP-GMM, are ``lppa_jax.peers.hooks.RIAC`` /
``ALPGMM`` (docs/design/peers.md).  ``THESIS`` is the learner's default tuple; its indices 0, 1, 2 are the
``LearnerParams.strategy`` of these three in every sweep.
"""
from __future__ import annotations

import jax
import jax.numpy as jnp

from lppa_jax.learner.models import region_interest
from lppa_jax.splitting import choose_cut
from lppa_jax.strategy import Strategy

__all__ = ["LPPA", "RANDOM", "VARIANCE", "THESIS", "choose_by_lp", "choose_uniformly", "cut_by_variance"]


def _keys(key: jax.Array) -> tuple[jax.Array, jax.Array, jax.Array]:
    key_eps, key_any, key_tie = jax.random.split(key, 3)
    return key_eps, key_any, key_tie


def _any_leaf(key_any: jax.Array, leaf: jax.Array) -> jax.Array:
    return jnp.argmax(jnp.where(leaf, jax.random.uniform(key_any, leaf.shape), -1.0)).astype(jnp.int32)


def choose_by_lp(own, key: jax.Array, state) -> jax.Array:
    """ε-greedy (§6.3): a uniformly random leaf with probability ε, else the leaf of highest LP (|LP| where
    ``params.lp_abs`` is 1: ``learner_models.region_interest``); ties broken uniformly at random."""
    key_eps, key_any, key_tie = _keys(key)
    leaf = state.regions.leaf
    lp = jnp.where(leaf, region_interest(state), -jnp.inf)
    best = leaf & (lp >= jnp.max(lp))
    greedy = jnp.argmax(jnp.where(best, jax.random.uniform(key_tie, leaf.shape), -1.0))
    explore = jax.random.uniform(key_eps) < state.params.epsilon
    return jnp.where(explore, _any_leaf(key_any, leaf), greedy).astype(jnp.int32)


def choose_uniformly(own, key: jax.Array, state) -> jax.Array:
    """A leaf uniformly at random (the leaf ``choose_by_lp`` explores with the same key)."""
    _, key_any, _ = _keys(key)
    return _any_leaf(key_any, state.regions.leaf)


def cut_by_variance(own, state, region, dims, values, scores) -> tuple[jax.Array, jax.Array]:
    """The candidate cut of lowest size-weighted variance of the children's scaled effects (IAC)."""
    return choose_cut(scores, state.params.min_child, True)


LPPA = Strategy("lppa", choose=choose_by_lp)
RANDOM = Strategy("random", choose=choose_uniformly)
VARIANCE = Strategy("variance", choose=choose_by_lp, cut=cut_by_variance)
THESIS = (LPPA, RANDOM, VARIANCE)
