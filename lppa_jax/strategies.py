"""The exploration strategies, as configurations of one loop: the three compared in §8.2.2 and two
peers from the learning-progress literature (docs/design/peers.md).

A strategy is an int32 *traced* value in the learner's parameters, so runs of different strategies are
rows of one vmapped batch:

* ``LPPA``     — ε-greedy choice of the region with the highest learning progress; split by the
                 children's prediction accuracy (§6.3, §6.4).
* ``RANDOM``   — region chosen uniformly at random among the leaves; LPPA splitting.
* ``VARIANCE`` — LP choice as LPPA; split minimising the size-weighted variance of the children's
                 (scaled) effects, the IAC criterion of Oudeyer et al. (2007).
* ``RIAC``     — R-IAC (Baranes & Oudeyer 2009): a node of the whole region tree ∝ its interest
                 |Δ prediction error|, with random and near-error modes; split by the largest interest gap
                 between the children (``lppa_jax.peers.riac``).
* ``ALPGMM``   — ALP-GMM (Portelas et al. 2019): actions from a Gaussian mixture over (action features,
                 absolute learning progress), refitted every N interactions; LPPA splitting for the forward
                 models (``lppa_jax.peers.alpgmm``).

The peers are plug-ins with state of their own (``lppa_jax.peers.plugin.Peer``, registered in
``lppa_jax.peers.registry``, named by ``LearnerConfig.peers``); it exists
only in sweeps that include them, so a sweep of the thesis's three strategies computes exactly what it did
before they were added.  The names and ids live in ``lppa_jax.names`` (no imports).
"""
from __future__ import annotations

import jax
import jax.numpy as jnp

from lppa_jax.names import STRATEGY_IDS, STRATEGY_NAMES

LPPA, RANDOM, VARIANCE, RIAC, ALPGMM = (STRATEGY_IDS[n] for n in STRATEGY_NAMES)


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
