"""Object forward model: a local linear (ridge) predictor per region (thesis §6.2.1).

Inputs are the task's action features (``task.Task.action_features``; the robot's reach: x, y, z, cos θ,
sin θ, ϑ), standardised with the run's bootstrap mean/std, plus a bias: F + 1 parameters per output (the
reach: 7), one output per component of the learner's effect (the reach: 6, Δposition in metres and the
object's tilt as a rotation vector in radians, the reach's ``learner_effect``); both counts are read from the
arrays.  The fit is written for one region and masked fixed-size buffers: rows with weight 0 do not count,
whatever they hold.

Whether a prediction is correct, and the units errors are measured in, are ``lppa_jax.effects``'s.
"""
from __future__ import annotations

import jax
import jax.numpy as jnp
from flax import struct

from lppa_jax.linalg import spd_solve
from lppa_jax.task import Task

__all__ = ["RIDGE", "LinearModel", "FeatureScaler", "design_matrix", "fit", "predict"]

RIDGE = 1.0          # ridge penalty on the standardised (non-bias) weights


@struct.dataclass
class LinearModel:
    weights: jax.Array  # (F + 1, E) float32: rows = standardised features then bias; columns = effect


@struct.dataclass
class FeatureScaler:
    mean: jax.Array  # (F,) float32 mean of bootstrap action features
    std: jax.Array   # (F,) float32 std of bootstrap action features (> 0)


def design_matrix(actions: jax.Array, scaler: FeatureScaler, task: Task) -> jax.Array:
    """(..., F + 1): standardised action features of ``task`` (actions (..., A)) and a trailing 1."""
    feats = (task.action_features(actions) - scaler.mean) / scaler.std
    return jnp.concatenate([feats, jnp.ones(feats.shape[:-1] + (1,), feats.dtype)], axis=-1)


def fit(design: jax.Array, effects: jax.Array, weights: jax.Array, ridge: jax.Array | float = RIDGE) -> LinearModel:
    """Weighted ridge least squares for one region.

    design (N, F + 1), effects (N, E), weights (N,) (0/1 mask or any non-negative weights).  Rows with weight 0
    are excluded even if they hold NaN.  The bias is (almost) unpenalised; with no data the model predicts 0.
    """
    w = jnp.asarray(weights, jnp.float32)
    keep = w > 0
    x = jnp.where(keep[:, None], design, 0.0)
    y = jnp.where(keep[:, None], effects, 0.0)
    xw = x * w[:, None]
    penalty = jnp.concatenate([jnp.full((design.shape[-1] - 1,), 1.0), jnp.full((1,), 1e-4)]) * ridge
    gram = xw.T @ x + jnp.diag(penalty)
    rhs = xw.T @ y
    return LinearModel(weights=spd_solve(gram, rhs))


def predict(model: LinearModel, design: jax.Array) -> jax.Array:
    """(..., E) predicted effect for design rows (..., F + 1)."""
    return design @ model.weights
