"""Object forward model: a local linear (ridge) predictor per region (thesis §6.2.1, SPEC §5.2/§5.4).

Inputs are the action features of ``lppa_jax.world.action.action_features`` (x, y, z, cos θ, sin θ, ϑ),
standardised with the run's bootstrap mean/std, plus a bias: 7 parameters per output, 6 outputs
(Δposition in metres, Δorientation as a rotation vector in radians).  The fit is written for one region
and masked fixed-size buffers: rows with weight 0 do not count, whatever they hold.

A prediction is *correct* when its position error is under ``pos_tol`` metres AND its orientation error is
under ``rot_tol`` radians (defaults 2 cm and 0.25 rad; reasons in docs/design/learner.md).  The same two
numbers are the physical units effects are scaled by for clustering and for the generalisation error.
"""
from __future__ import annotations

import jax
import jax.numpy as jnp
from flax import struct

from lppa_jax.linalg import spd_solve
from lppa_jax.world.action import action_features

POS_TOL_M = 0.02     # position tolerance and position unit (m)
ROT_TOL_RAD = 0.25   # orientation tolerance and orientation unit (rad)
RIDGE = 1.0          # ridge penalty on the standardised (non-bias) weights
N_PARAMS = 7         # 6 features + bias


@struct.dataclass
class LinearModel:
    weights: jax.Array  # (7, 6) float32: rows = standardised features then bias; columns = effect


@struct.dataclass
class FeatureScaler:
    mean: jax.Array  # (6,) float32 mean of bootstrap action features
    std: jax.Array   # (6,) float32 std of bootstrap action features (> 0)


def design_matrix(actions: jax.Array, scaler: FeatureScaler) -> jax.Array:
    """(..., 7): standardised action features and a trailing 1."""
    feats = (action_features(actions) - scaler.mean) / scaler.std
    return jnp.concatenate([feats, jnp.ones(feats.shape[:-1] + (1,), feats.dtype)], axis=-1)


def fit(design: jax.Array, effects: jax.Array, weights: jax.Array, ridge: jax.Array | float = RIDGE) -> LinearModel:
    """Weighted ridge least squares for one region.

    design (N, 7), effects (N, 6), weights (N,) (0/1 mask or any non-negative weights).  Rows with weight 0
    are excluded even if they hold NaN.  The bias is (almost) unpenalised; with no data the model predicts 0.
    """
    w = jnp.asarray(weights, jnp.float32)
    keep = w > 0
    x = jnp.where(keep[:, None], design, 0.0)
    y = jnp.where(keep[:, None], effects, 0.0)
    xw = x * w[:, None]
    penalty = jnp.concatenate([jnp.full((N_PARAMS - 1,), 1.0), jnp.full((1,), 1e-4)]) * ridge
    gram = xw.T @ x + jnp.diag(penalty)
    rhs = xw.T @ y
    return LinearModel(weights=spd_solve(gram, rhs))


def predict(model: LinearModel, design: jax.Array) -> jax.Array:
    """(..., 6) predicted effect for design rows (..., 7)."""
    return design @ model.weights


def prediction_errors(predicted: jax.Array, effect: jax.Array) -> tuple[jax.Array, jax.Array]:
    """(position error in m, orientation error in rad), each (...,): Euclidean norms of the difference."""
    diff = predicted - effect
    return jnp.linalg.norm(diff[..., :3], axis=-1), jnp.linalg.norm(diff[..., 3:], axis=-1)


def is_correct(
    predicted: jax.Array,
    effect: jax.Array,
    pos_tol: jax.Array | float = POS_TOL_M,
    rot_tol: jax.Array | float = ROT_TOL_RAD,
) -> jax.Array:
    """(...,) bool: both errors under their tolerance (SPEC §5.2)."""
    pos_err, rot_err = prediction_errors(predicted, effect)
    return (pos_err < pos_tol) & (rot_err < rot_tol)


def scale_effect(
    effect: jax.Array, pos_unit: jax.Array | float = POS_TOL_M, rot_unit: jax.Array | float = ROT_TOL_RAD
) -> jax.Array:
    """(..., 6) effect in tolerance units: Δposition / pos_unit, Δorientation / rot_unit (SPEC §4)."""
    return jnp.concatenate([effect[..., :3] / pos_unit, effect[..., 3:] / rot_unit], axis=-1)
