"""How the learner compares two effects (thesis §6.2.1, §6.3): a prediction is *correct* when, in each part
of the effect, the error is under that part's tolerance.

An effect (what a task's ``learner_effect`` returns, (..., E)) has a *position* part, its leading
components, and a *rotation* part, its trailing ``EffectUnits.n_rotation`` components (0: none); each part's
error is the Euclidean norm of the difference, compared with ``pos_tol`` and ``tilt_tol``, and the split
scoring and the peers' competence measure effects in ``EffectUnits`` (one tolerance unit per part).  A task
gives its units (``Task.units``); the robot's reach measures position in object radii and its rotation part,
the object's tilt, in the tilt that moves no point of the object by more than a radius
(``lppa_jax.worlds.robot.effect``).

Everything is pure ``jax.numpy`` with batch axes in front.
"""
from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp

__all__ = ["EffectUnits", "scale", "prediction_errors", "is_correct", "within_tolerance"]


class EffectUnits(NamedTuple):
    """Size of one scaled effect unit (static Python numbers), and the effect's layout: its trailing
    ``n_rotation`` components are the rotation part (``tilt`` units, ``tilt_tol``), the rest the position part
    (``position`` units, ``pos_tol``).  A task's effect without a rotation part: ``n_rotation`` 0."""

    position: float      # the position part's unit (the reach: m)
    tilt: float          # the rotation part's unit (the reach: rad)
    n_rotation: int = 3  # trailing components in the rotation part (the reach's tilt vector: 3)


def _position_part(effect: jax.Array, n_rotation: int) -> int:
    """How many leading components of ``effect`` (..., E) are its position part."""
    return effect.shape[-1] - n_rotation


def scale(effect: jax.Array, units: EffectUnits) -> jax.Array:
    """(..., E) a learner effect (or a difference of two) in units: Δposition / position, tilt / tilt."""
    k = _position_part(effect, units.n_rotation)
    return jnp.concatenate([effect[..., :k] / units.position, effect[..., k:] / units.tilt], axis=-1)


def prediction_errors(predicted: jax.Array, effect: jax.Array, n_rotation: int) -> tuple[jax.Array, jax.Array]:
    """(position error (m), tilt error (rad)), each (...,): Euclidean norms of the difference of two
    learner effects (predicted and observed, both in ``learner_effect``'s representation), split by the
    layout ``n_rotation`` (``EffectUnits``; 0: no rotation part, whose error is then 0)."""
    diff = predicted - effect
    k = _position_part(diff, n_rotation)
    return jnp.linalg.norm(diff[..., :k], axis=-1), jnp.linalg.norm(diff[..., k:], axis=-1)


def is_correct(predicted: jax.Array, effect: jax.Array, pos_tol: jax.Array | float, tilt_tol: jax.Array | float,
               n_rotation: int) -> jax.Array:
    """(...,) bool: position error < ``pos_tol`` and rotation error < ``tilt_tol``
    (docs/design/learner.md, "Prediction tolerance")."""
    return within_tolerance(*prediction_errors(predicted, effect, n_rotation), pos_tol, tilt_tol)


def within_tolerance(pos_err: jax.Array, tilt_err: jax.Array, pos_tol: jax.Array | float,
                     tilt_tol: jax.Array | float) -> jax.Array:
    """(...,) bool: the correctness rule on errors already computed (``prediction_errors``)."""
    return (pos_err < pos_tol) & (tilt_err < tilt_tol)
