"""What happens at a chunk boundary, between two stretches of the loop: the generalisation error of every
run (§8.2.2) and the retraining of the hand LSTMs (§6.2.2, §8.3), all runs in one vmapped call each."""
from __future__ import annotations

import functools
from typing import Callable

import jax
import jax.numpy as jnp
import numpy as np

from lppa_jax.hand import model as hand_model
from lppa_jax.driver.config import ExperimentConfig
from lppa_jax.driver.state import ExperimentState
from lppa_jax.driver.worlds import hand_key
from lppa_jax.evaluation import TestSet, test_error
from lppa_jax.labels import Family
from lppa_jax.learner import LearnerState
from lppa_jax.regions import assign, to_latent
from lppa_jax.sharding import to_host

test_errors = jax.jit(jax.vmap(test_error, in_axes=(0, None)))   # (R,) of batched states, one shared test set


@functools.partial(jax.jit, static_argnames=("hand_models",))
def hand_inputs(states: LearnerState, test: TestSet, test_hand: jax.Array, hand_models: str):
    """(owned (R, M, N), test_slot (R, T), test_family (R, T), test_mask (T,)) for ``retrain_and_evaluate``.

    A test point is routed through each run's regions as for the generalisation error (``regions.assign``
    of its latent image); its family is that leaf's family; it is predicted by that leaf's LSTM
    (``"leaf"``) or by its family's LSTM (``"family"``).  Per family, a model owns every valid memory row
    drawn from (or clustered into) a region of its family; per leaf, the leaf's members (``owned_mask``).
    """
    def one(state):
        leaf = jax.vmap(lambda z: assign(state.regions, z))(to_latent(state.latent_map, test.actions,
                                                                      state.config.task))
        family = state.regions.family[leaf]
        if hand_models == "family":
            owned = state.memory.valid[None, :] & (state.memory.family[None, :] == jnp.arange(len(Family))[:, None])
            slot = jnp.clip(family, Family.PUSH, Family.GRASP)
        else:
            owned = hand_model.owned_mask(state.regions.members, state.memory.valid, state.regions.leaf)
            slot = leaf
        return owned, slot, family

    owned, slot, family = jax.vmap(one)(states)
    mask = test.valid & jnp.all(jnp.isfinite(test_hand), axis=(-2, -1))
    return owned, slot, family, mask


def retrain_hand(cfg: ExperimentConfig, state: ExperimentState, t: int,
                 whole: Callable = lambda x: x) -> tuple[dict, np.ndarray]:
    """One retraining point: all runs × model slots in one vmapped ``hand_model.retrain_and_evaluate``
    (the first point, at the end of the bootstrap, trains from a fresh init even with a warm start)."""
    owned, slot, family, mask = hand_inputs(state.learners, state.test, state.test_hand, cfg.hand_models)
    params, err = hand_model.retrain_and_evaluate(
        state.hand_params, whole(jax.random.fold_in(hand_key(cfg), t)), state.hand, owned, state.test_hand, slot,
        family, mask, cfg.hand.at_point(first=t == cfg.n_bootstrap))
    return params, to_host(err).astype(np.float32)
