"""Stacks of hand forward models (thesis §6.2.2): parameters with leading model axes (models per run, runs),
initialised, trained, run and scored in one ``jax.vmap``; and the constant-velocity baseline.
"""
from __future__ import annotations

import functools

import jax
import jax.numpy as jnp
import numpy as np

from lppa_jax.hand.config import N_OBSERVED, N_PREDICTED, HandModelConfig, Params
from lppa_jax.hand.network import _masked_mean, init_single, predict_single, sample_errors_single, train_single


def _batch_shape(params: Params) -> tuple[int, ...]:
    return tuple(params["scale"].shape)


def _over_models(fn, n_dims: int, in_axes):
    for _ in range(n_dims):
        fn = jax.vmap(fn, in_axes=in_axes)
    return fn


def _split_keys(key: jax.Array, batch_shape: tuple[int, ...]) -> jax.Array:
    n = int(np.prod(batch_shape, dtype=int))
    keys = jax.random.split(key, n)
    return keys.reshape(batch_shape + keys.shape[1:])


@functools.partial(jax.jit, static_argnames=("config", "n_models"))
def init_params(key: jax.Array, config: HandModelConfig, n_models: int | tuple[int, ...]) -> Params:
    """Stacked fresh parameters: every leaf gets leading model axes ``n_models`` (int or shape tuple).

    Model ``i`` (in row-major order) is ``init_single(jax.random.split(key, prod)[i], config)``.
    """
    shape = (n_models,) if isinstance(n_models, int) else tuple(n_models)
    keys = _split_keys(key, shape)
    return _over_models(lambda k: init_single(k, config), len(shape), 0)(keys)


@functools.partial(jax.jit, static_argnames=("config",))
def train(params: Params, key: jax.Array, trajectories: jax.Array, mask: jax.Array,
          config: HandModelConfig) -> Params:
    """Train a stack of models in one vmap.

    params: leaves with leading model axes B (e.g. (M,) or (R, M)); mask: (*B, N) bool — which buffer
    entries each model owns; trajectories: (*B, N, 60, 3), or (*B[:-1], N, 60, 3) when the models of
    the last axis share one buffer (e.g. a run's interaction buffer, each region owning a subset via
    its mask row), or (N, 60, 3) shared by all.  Model ``i`` (row-major over B) trains with key
    ``jax.random.split(key, prod(B))[i]``, exactly as ``train_single`` would.
    """
    shape = _batch_shape(params)
    keys = _split_keys(key, shape)
    return _apply_stacked(lambda p, k, x, m: train_single(p, k, x, m, config), shape,
                          params, keys, trajectories, mask, data_rank=3)


def _apply_stacked(fn, shape, params, keys, data, mask, data_rank):
    """Nested vmap over model axes; ``data`` may lack trailing model axes (then it is shared)."""
    n_model_dims = len(shape)
    n_data_dims = data.ndim - data_rank
    if n_data_dims > n_model_dims or tuple(data.shape[:n_data_dims]) != shape[:n_data_dims]:
        raise ValueError(f"trajectories shape {data.shape} does not match the model axes {shape}")
    if tuple(mask.shape[:n_model_dims]) != shape:
        raise ValueError(f"mask shape {mask.shape} does not match the model axes {shape}")
    f = fn
    for level in reversed(range(n_model_dims)):
        f = jax.vmap(f, in_axes=(0, 0, 0 if level < n_data_dims else None, 0))
    return f(params, keys, data, mask)


@jax.jit
def predict(params: Params, first20: jax.Array) -> jax.Array:
    """first20 (*B, ..., 20, 3) -> (*B, ..., 40, 3): each model of the stack B predicts its own inputs.

    For one model (params without model axes) any leading shape works.
    """
    fn = predict_single
    for _ in _batch_shape(params):
        fn = jax.vmap(fn)
    return fn(params, first20)


@jax.jit
def trajectory_error(params: Params, trajectories: jax.Array, mask: jax.Array) -> jax.Array:
    """Mean Euclidean error (m) over the 40 predicted points and the valid trajectories -> (*B,).

    trajectories (*B, N, 60, 3) or shared like in ``train``; mask (*B, N).  NaN for an empty mask.
    """
    shape = _batch_shape(params)
    dummy_keys = jnp.zeros(shape, jnp.uint32)
    return _apply_stacked(lambda p, _k, x, m: _masked_mean(sample_errors_single(p, x), m.astype(bool)),
                          shape, params, dummy_keys, trajectories, mask, data_rank=3)


def constant_velocity_baseline(first20: jax.Array) -> jax.Array:
    """Extrapolate the last observed velocity: p[19] + k (p[19] − p[18]), k = 1..40 -> (..., 40, 3)."""
    last = first20[..., N_OBSERVED - 1:N_OBSERVED, :]
    velocity = last - first20[..., N_OBSERVED - 2:N_OBSERVED - 1, :]
    k = jnp.arange(1, N_PREDICTED + 1, dtype=first20.dtype)[:, None]
    return last + k * velocity


def constant_velocity_error(trajectories: jax.Array, mask: jax.Array) -> jax.Array:
    """The baseline's mean Euclidean error (m), same reduction as ``trajectory_error``: (..., N) -> (...)."""
    pred = constant_velocity_baseline(trajectories[..., :N_OBSERVED, :])
    err = jnp.linalg.norm(pred - trajectories[..., N_OBSERVED:, :], axis=-1).mean(axis=-1)
    return _masked_mean(err, mask.astype(bool))
