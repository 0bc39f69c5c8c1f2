"""Learning progress, eq. 6.1 of the thesis (§6.3).

    γ̄_i(t+1)  = (1 / (ω+1)) Σ_{j=0..ω} γ_i(t+1−j)
    LP_i(t+1) = γ̄_i(t+1) − γ̄_i(t+1−τ)

γ_i is indexed by the region's own visits: the history of region i is the sequence of correctness values
(1 correct, 0 wrong) of the interactions it owns, newest last.  Histories are kept in fixed-length buffers
(static length L) with the valid values right-aligned, so τ and ω are ordinary (traced) numbers and can be
vmapped in sweeps.

The thesis does not say what LP is while a history is shorter than τ + ω + 1 values (docs/design/learner.md,
"Open readings"); ``available`` (traced) chooses between its two readings:

* ``available = 0`` (the default): LP is 0 until τ + ω + 1 values exist;
* ``available = 1``: both means are taken over the values that exist (the newest min(n, ω + 1), and those
  aged τ … τ + ω), and LP is their difference as soon as one value is τ or more steps old (n ≥ τ + 1).
"""
from __future__ import annotations

import jax
import jax.numpy as jnp

TAU = 5     # §6.3: time window
OMEGA = 25  # §6.3: smoothing window (ω + 1 = 26 values per mean)


def learning_progress(
    gamma: jax.Array,
    tau: jax.Array | int = TAU,
    omega: jax.Array | int = OMEGA,
    count: jax.Array | int | None = None,
    available: jax.Array | int = 0,
) -> jax.Array:
    """LP at the newest step of each history (eq. 6.1).

    gamma: (..., L) γ values, newest last (batch axes in front).  Only the last ``count`` entries are
        valid (a right-aligned buffer); ``count=None`` means all L are valid.  Invalid entries may hold
        anything, NaN included: they are masked with ``where``, never multiplied.
    tau, omega: scalars or arrays broadcastable to the batch shape; may be traced.
    count: (...,) number of valid trailing entries.
    available: 0: LP is 0 where fewer than τ + ω + 1 values exist (or L is too short); 1: means over the
        values that exist, LP 0 only where fewer than τ + 1 exist.  Scalar or batch-shaped; may be traced.
    Returns (...,) float32.
    """
    gamma = jnp.asarray(gamma, jnp.float32)
    length = gamma.shape[-1]
    tau = jnp.asarray(tau, jnp.int32)[..., None]
    omega = jnp.asarray(omega, jnp.int32)[..., None]
    if count is None:
        count = jnp.full(gamma.shape[:-1], length, jnp.int32)
    count = jnp.asarray(count, jnp.int32)
    age = (length - 1) - jnp.arange(length, dtype=jnp.int32)  # 0 for the newest entry
    current = age <= omega
    previous = (age >= tau) & (age <= tau + omega)
    mean_now = jnp.sum(jnp.where(current, gamma, 0.0), axis=-1)
    mean_before = jnp.sum(jnp.where(previous, gamma, 0.0), axis=-1)
    lp = (mean_now - mean_before) / (omega[..., 0] + 1).astype(jnp.float32)
    enough = count >= tau[..., 0] + omega[..., 0] + 1
    full = jnp.where(enough, lp, 0.0)
    # the 'available' reading: the same windows restricted to the entries that exist
    exists = age < count[..., None]
    n_now = jnp.sum(current & exists, axis=-1)
    n_before = jnp.sum(previous & exists, axis=-1)
    avg_now = jnp.sum(jnp.where(current & exists, gamma, 0.0), axis=-1) / jnp.maximum(n_now, 1).astype(jnp.float32)
    avg_before = jnp.sum(jnp.where(previous & exists, gamma, 0.0), axis=-1) / jnp.maximum(n_before, 1).astype(jnp.float32)
    partial = jnp.where(n_before >= 1, avg_now - avg_before, 0.0)
    return jnp.where(jnp.asarray(available, jnp.int32) == 1, partial, full)
