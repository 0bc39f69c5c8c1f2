"""What the learner needs from a world: its ``Task`` (thesis §6.1–§6.4 read for any world; the robot's
reach, §7, is one instance, ``ReachTask``).

The learner core (bootstrap, regions, forward models, γ, splits, evaluation, the peers) touches a world only
through these members, so it is generic over the action dimension A, the feature dimension F, the effect
dimension E (and, at the bootstrap, the latent dimension L); every shape inside follows from the arrays:

* ``sample_actions(key, n)`` → (n, A) float32: the uniform action distribution (bootstrap, test set,
  in-box rejection sampling);
* ``action_features(actions)`` (..., A) → (..., F): the forward model's inputs and the latent map's domain
  (default: the actions themselves); ``bootstrap_features``: the same on the host, float64 numpy;
* ``learner_effect(effect)`` → (..., E): what is predicted and scored, from the world's raw effect
  (default: the raw effect);
* ``units()`` → ``effects.EffectUnits``: the scale of one tolerance unit and the effect's layout (its
  trailing ``n_rotation`` components are scored against ``tilt_tol``, the rest against ``pos_tol``);
* ``categorize(outcome)`` → (N,) ``labels.Category``: which bootstrap interactions are clustered (PUSH or
  GRASP; default: every valid one, as PUSH);
* ``family_score(effects)`` (N, raw) → (N,) and ``family_threshold``: the bootstrap's family rule — of
  the two clusters, the one of higher mean score is family 1 (``Family.GRASP``), the other family 0, and
  a cluster whose mean does not exceed the threshold cannot be family 1 (the robot: Δz, 5 cm, §8.1.1).

and, for the experiment driver's checkpoints and memory estimate (shapes without running the world):

* ``effect_size``: the world's raw effect dimension (``Outcome.effect``'s last axis; the reach: 6).

A task is static: a frozen (hashable) dataclass subclassing ``Task``, the value of ``LearnerConfig.world``.
Nothing here knows a robot: the reach of §7 is ``lppa_jax.worlds.robot.task.ReachTask`` (``REACH``: the reference
world's), a task like any other.
"""
from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from lppa_jax import effects
from lppa_jax.labels import Category

__all__ = ["Task", "Dims", "as_task", "dims"]


class Task:
    """The learner's view of a world (the members above).  Subclass it as a frozen dataclass; only
    ``sample_actions`` and ``family_score`` have no default."""

    family_threshold: float = 0.0
    effect_size: int | None = None

    def sample_actions(self, key: jax.Array, n: int) -> jax.Array:
        raise NotImplementedError(f"{type(self).__name__}.sample_actions(key, n) -> (n, A) float32")

    def action_features(self, actions: jax.Array) -> jax.Array:
        return jnp.asarray(actions, jnp.float32)

    def bootstrap_features(self, actions: np.ndarray) -> np.ndarray:
        return np.asarray(self.action_features(jnp.asarray(actions, jnp.float32)), np.float64)

    def learner_effect(self, effect: jax.Array) -> jax.Array:
        return jnp.asarray(effect, jnp.float32)

    def units(self) -> effects.EffectUnits:
        return effects.EffectUnits(position=1.0, tilt=1.0, n_rotation=0)

    def categorize(self, outcome) -> np.ndarray:
        return np.where(np.asarray(outcome.valid, bool), Category.PUSH, Category.INVALID).astype(np.int32)

    def family_score(self, effects: np.ndarray) -> np.ndarray:
        raise NotImplementedError(f"{type(self).__name__}.family_score(effects) -> (N,): the bootstrap's family rule")


def as_task(world) -> Task:
    """``world`` if it is a ``Task``; TypeError naming what to give otherwise."""
    if isinstance(world, Task):
        return world
    raise TypeError(f"learner world: {type(world).__name__} is not a lppa_jax.task.Task (the robot's reach in a "
                    f"WorldConfig: lppa_jax.worlds.robot.task.ReachTask(config))")


class Dims(NamedTuple):
    action: int     # A
    features: int   # F (the forward model fits F + 1 parameters per effect component)
    effect: int | None = None   # the raw effect's E (``Task.effect_size``; None where the task does not say)


def dims(task: Task) -> Dims:
    """The task's action and feature dimensions, read from the shapes of its functions (nothing computed),
    and its declared raw effect size."""
    actions = jax.eval_shape(lambda: task.sample_actions(jax.random.key(0), 1))
    features = jax.eval_shape(task.action_features, actions)
    return Dims(action=actions.shape[-1], features=features.shape[-1], effect=task.effect_size)
