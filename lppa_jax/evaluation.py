"""Generalisation error (thesis §8.2.2, Fig. 8.8): one fixed held-out set, shared by all runs and strategies.

Each test interaction is predicted by the leaf whose box contains its latent image (the nearest leaf box
where none does, ``regions.assign``), with that leaf's ridge model.  The error of one test point is the
Euclidean norm of the prediction error of the learner effect (the task's ``learner_effect``; the reach:
Δposition, tilt) in the task's units (the reach: the object size, ``lppa_jax.worlds.robot.effect.object_units``; as in
bootstrapping and γ): 1.0 = the default tolerance
(a sweep with other ``--pos-tol`` / ``--tilt-tol`` keeps these units, so its errors compare with the others).
The run's error is the mean over the valid test points.
"""
from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
from flax import struct

from lppa_jax import effects
from lppa_jax import forward_model as fm
from lppa_jax.learner import LearnerState, region_data, region_model, units
from lppa_jax.regions import assign, to_latent
from lppa_jax.task import Task, as_task

__all__ = ["TestSet", "make_test_set", "test_error", "in_sample_errors", "in_sample_accuracy"]


@struct.dataclass
class TestSet:
    actions: jax.Array  # (T, A) float32
    effect: jax.Array   # (T, E) float32 the world's raw effect, 0 where invalid
    valid: jax.Array    # (T,) bool


def make_test_set(key: jax.Array, n: int, execute, world: Task) -> TestSet:
    """n actions of task ``world``'s action distribution (the reach: §7.2, the same the bootstrap draws) and
    their outcomes; ``execute(actions) -> Outcome`` is any world (host or JAX)."""
    actions = as_task(world).sample_actions(key, n)
    out = execute(actions)
    valid = jnp.asarray(np.asarray(out.valid), bool)
    effect = jnp.where(valid[:, None], jnp.nan_to_num(jnp.asarray(np.asarray(out.effect), jnp.float32)), 0.0)
    return TestSet(actions=jnp.asarray(actions, jnp.float32), effect=effect, valid=valid)


def test_error(state: LearnerState, test: TestSet) -> jax.Array:
    """() mean scaled prediction error of one run on the test set."""
    slots = jnp.arange(state.regions.max_regions)
    task = state.config.task
    models = jax.vmap(lambda r: region_model(state, r))(slots)                 # (R, F + 1, E)
    leaf = jax.vmap(lambda z: assign(state.regions, z))(to_latent(state.latent_map, test.actions, task))
    design = fm.design_matrix(test.actions, state.scaler, task)                # (T, F + 1)
    pred = jnp.einsum("tf,tfe->te", design, models.weights[leaf])
    err = jnp.linalg.norm(effects.scale(pred - task.learner_effect(test.effect), units(state)), axis=-1)
    return jnp.sum(jnp.where(test.valid, err, 0.0)) / jnp.maximum(jnp.sum(test.valid), 1)


def in_sample_errors(state: LearnerState, region: jax.Array) -> tuple[jax.Array, jax.Array, jax.Array]:
    """(position error (C,) m, tilt error (C,) rad, mask (C,)) of ``region``'s model on the interactions it
    owns — the data it was fitted to (how §6.4 scores candidate regions; γ's informativeness check)."""
    rows, mask, target = region_data(state, region)
    design = fm.design_matrix(state.memory.actions[rows], state.scaler, state.config.task)
    pos_err, tilt_err = effects.prediction_errors(fm.predict(region_model(state, region), design), target,
                                                  units(state).n_rotation)
    return pos_err, tilt_err, mask


def in_sample_accuracy(state: LearnerState) -> jax.Array:
    """(R,) share of each slot's owned interactions its own model predicts correctly (NaN: owns none)."""
    def one(region):
        pos_err, tilt_err, mask = in_sample_errors(state, region)
        ok = effects.within_tolerance(pos_err, tilt_err, state.params.pos_tol, state.params.tilt_tol) & mask
        return jnp.sum(ok) / jnp.where(jnp.any(mask), jnp.sum(mask), jnp.nan)
    return jax.vmap(one)(jnp.arange(state.regions.max_regions))
