"""The hand models' part of the sweep (thesis §8.3, Fig. 9.1): the retraining schedule, which memory rows
each region slot owns, one retraining point's train-and-evaluate for all runs, and the summary.json entry.
"""
from __future__ import annotations

import functools
import warnings

import jax
import jax.numpy as jnp
import numpy as np

from lppa_jax.hand.config import HandModelConfig, Params
from lppa_jax.hand.network import _masked_mean, sample_errors_single
from lppa_jax.hand.stacked import _batch_shape, init_params, train


def retrain_times(n_bootstrap: int, n_interactions: int, interval: int) -> np.ndarray:
    """Interaction counts t at which the models are (re)trained and evaluated (host-side schedule).

    t = n_bootstrap (on the bootstrap data alone), then every ``interval`` interactions, and always the
    last one: 500, 750, …, 3000 for the thesis's timeline.  ``t`` counts interactions done, bootstrap
    included.
    """
    if not 0 <= n_bootstrap <= n_interactions:
        raise ValueError(f"need 0 <= n_bootstrap ({n_bootstrap}) <= n_interactions ({n_interactions})")
    if interval < 1:
        raise ValueError(f"retrain interval must be >= 1, got {interval}")
    t = list(range(n_bootstrap, n_interactions + 1, interval))
    if t[-1] != n_interactions:
        t.append(n_interactions)
    return np.asarray(t, dtype=np.int64)


def owned_mask(members: jax.Array, valid: jax.Array, slot_active: jax.Array | None = None) -> jax.Array:
    """Which memory rows each region slot owns: members (M, C) int memory indices (−1 empty, as in
    ``regions.Regions.members``), valid (N,) bool (``learner.Memory.valid``) -> (M, N) bool.

    ``slot_active`` (M,) bool (e.g. ``regions.leaf``) clears the rows of other slots.  One run; vmap
    over runs.
    """
    n_slots, n_rows = members.shape[0], valid.shape[0]
    rows = jnp.where(members >= 0, members, n_rows)            # empty -> out of range, dropped
    mask = jnp.zeros((n_slots, n_rows), bool).at[jnp.arange(n_slots)[:, None], rows].set(True, mode="drop")
    mask = mask & valid[None, :].astype(bool)
    if slot_active is not None:
        mask = mask & slot_active[:, None].astype(bool)
    return mask


def family_errors(errors: jax.Array, family: jax.Array, mask: jax.Array,
                  n_families: int = 2) -> jax.Array:
    """Mean of per-sample errors (..., T) per family label (..., T) int -> (..., n_families); NaN if none."""
    onehot = (family[..., None] == jnp.arange(n_families)) & mask.astype(bool)[..., None]  # (..., T, F)
    return _masked_mean(jnp.moveaxis(jnp.broadcast_to(errors[..., None], onehot.shape), -2, -1),
                        jnp.moveaxis(onehot, -2, -1))


def assigned_errors(params: Params, trajectories: jax.Array, slot: jax.Array) -> jax.Array:
    """One run's stack of M models (leaves (M, ...)); each test trajectory (T, 60, 3) is predicted by
    the model ``slot`` (T,) int it is assigned to (e.g. the leaf containing its latent image) -> (T,)."""
    all_errors = jax.vmap(sample_errors_single, in_axes=(0, None))(params, trajectories)  # (M, T)
    return jnp.take_along_axis(all_errors, slot[None, :].astype(jnp.int32), axis=0)[0]


@functools.partial(jax.jit, static_argnames=("config", "n_families"))
def retrain_and_evaluate(params: Params, key: jax.Array, owned_trajectories: jax.Array,
                         owned_mask: jax.Array, test_trajectories: jax.Array, test_slot: jax.Array,
                         test_family: jax.Array, test_mask: jax.Array, config: HandModelConfig,
                         n_families: int = 2) -> tuple[Params, jax.Array]:
    """One retraining point of the sweep, for R runs × M model slots in one jit/vmap.

    params: leaves (R, M, ...) (the previous models; used as the start only if ``config.warm_start``).
    owned_trajectories: (R, N, 60, 3) each run's interaction buffer (or (R, M, N, 60, 3)).
    owned_mask: (R, M, N) bool — entry n is owned by slot m of run r and is valid and already seen.
    test_trajectories: (T, 60, 3) held-out set shared by all runs, or (R, T, 60, 3).
    test_slot: (T,) or (R, T) int — model slot that predicts each test trajectory in each run.
    test_family: (T,) or (R, T) int — labels.Family label (PUSH 0, GRASP 1) of each test point
        (best: ``regions.family[test_slot]``, the family of the leaf that predicts it).
    test_mask: (T,) or (R, T) bool — which test points count.
    Returns (new params (R, M, ...), held-out error (R, n_families) in metres — ``[:, Family.PUSH]``,
    ``[:, Family.GRASP]`` — NaN for a family with no test points).
    """
    shape = _batch_shape(params)
    if len(shape) != 2:
        raise ValueError(f"params must have model axes (R, M), got {shape}")
    n_runs = shape[0]
    key_init, key_train = jax.random.split(key)
    start = params if config.warm_start else init_params(key_init, config, shape)
    new_params = train(start, key_train, owned_trajectories, owned_mask, config)
    if test_trajectories.ndim == 3:
        test_trajectories = jnp.broadcast_to(test_trajectories, (n_runs,) + test_trajectories.shape)
    test_slot = jnp.broadcast_to(test_slot, (n_runs,) + test_slot.shape[-1:])
    test_family = jnp.broadcast_to(test_family, (n_runs,) + test_family.shape[-1:])
    test_mask = jnp.broadcast_to(test_mask, (n_runs,) + test_mask.shape[-1:])
    errors = jax.vmap(assigned_errors)(new_params, test_trajectories, test_slot)  # (R, T)
    return new_params, family_errors(errors, test_family, test_mask, n_families)


def _to_list(x) -> list:
    """Nested list of floats with NaN -> None (strict JSON)."""
    arr = np.asarray(x, dtype=np.float64)
    return [None if not np.isfinite(v) else float(v) for v in arr] if arr.ndim == 1 \
        else [_to_list(row) for row in arr]


def hand_error_summary(t, grasp, push) -> dict:
    """The ``hand_error`` entry of summary.json for one strategy.

    t: (P,) retraining points; grasp, push: (S, P) held-out error (m) per seed and point (e.g.
    ``errors[..., Family.GRASP]`` and ``errors[..., Family.PUSH]`` of ``retrain_and_evaluate``, stacked over points).
    Means and standard deviations are over seeds, ignoring NaN; NaN becomes null.
    """
    t = np.asarray(t)
    grasp = np.atleast_2d(np.asarray(grasp, dtype=np.float64))
    push = np.atleast_2d(np.asarray(push, dtype=np.float64))
    if grasp.shape != push.shape or grasp.shape[-1] != t.shape[0]:
        raise ValueError(f"grasp {grasp.shape} and push {push.shape} must both be (seeds, {t.shape[0]})")

    def stats(a):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # all-NaN column -> NaN, said above
            return np.nanmean(a, axis=0), np.nanstd(a, axis=0)

    g_mean, g_std = stats(grasp)
    p_mean, p_std = stats(push)
    return {"t": [int(v) for v in t], "grasp": _to_list(g_mean), "push": _to_list(p_mean),
            "grasp_std": _to_list(g_std), "push_std": _to_list(p_std),
            "per_seed_grasp": _to_list(grasp), "per_seed_push": _to_list(push)}
