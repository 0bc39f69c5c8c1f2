"""Pieces both peer strategies use: competence at an interaction, and drawing an index in proportion to
non-negative weights.

Competence comes from the object forward model's prediction error e at the interaction, the same prediction
that LPPA's γ scores (``learner.record``: made before execution, by the region the action was drawn for),
measured in scaled effect units (``effects.scale``: one unit = one tolerance), so one number mixes metres
and radians the way the generalisation error does.  Both peers' papers bound their signal (ALP-GMM's
reference code interpolates an episode's reward into [0, 1] between stated bounds and clips outside), so the
error is mapped into [0, 1] the same way (``competence``): c = 1 − min(e / e_cap, 1), with e_cap the 95th
percentile of the run's in-sample bootstrap errors (``competence_cap``, once at ``learner.init``; the rule
and its date: docs/design/peers.md, "Like for like").  An error above the cap (a push that misses by most of
a metre) is then as incompetent as one at the cap, and the progress between two such neighbours is 0.
"""
from __future__ import annotations

import jax
import jax.numpy as jnp

from lppa_jax import effects


def prediction_error(predicted: jax.Array, observed: jax.Array,
                     units: effects.EffectUnits) -> jax.Array:
    """(...,) ‖scale(predicted − observed)‖ of learner effects (..., 6): the competence signal."""
    return jnp.linalg.norm(effects.scale(predicted - observed, units), axis=-1)


CAP_PERCENTILE = 95.0     # e_cap: this percentile of the run's in-sample bootstrap prediction errors


def competence(error: jax.Array, cap: jax.Array) -> jax.Array:
    """(...,) competence in [0, 1] of prediction errors ``error`` (...,): 1 − min(error / cap, 1)."""
    return 1.0 - jnp.minimum(jnp.asarray(error, jnp.float32) / cap, 1.0)


def competence_cap(errors: jax.Array, valid: jax.Array) -> jax.Array:
    """() float32 e_cap: the ``CAP_PERCENTILE``-th percentile (linear interpolation, numpy's default) of the
    in-sample prediction errors ``errors`` (...) where ``valid``; 1 (one tolerance) if there are none or
    they are all 0."""
    e = jnp.where(jnp.asarray(valid, bool), jnp.asarray(errors, jnp.float32), jnp.nan).ravel()
    cap = jnp.nanpercentile(e, CAP_PERCENTILE)
    return jnp.where(jnp.isfinite(cap) & (cap > 0), cap, 1.0).astype(jnp.float32)


def proportional_choice(key: jax.Array, weights: jax.Array, allowed: jax.Array) -> jax.Array:
    """Index drawn with probability ∝ max(weights, 0) among ``allowed`` (..., n) bool; uniformly among the
    allowed when their weights sum to 0 (nothing to prefer yet).  int32 scalar for one (n,) vector.
    At least one entry must be allowed (the learner always has a used region / a fitted component)."""
    w = jnp.where(allowed, jnp.maximum(weights, 0.0), 0.0)
    total = jnp.sum(w, axis=-1, keepdims=True)
    w = jnp.where(total > 0, w, allowed.astype(w.dtype))
    logits = jnp.where(w > 0, jnp.log(jnp.where(w > 0, w, 1.0)), -jnp.inf)
    return jax.random.categorical(key, logits, axis=-1).astype(jnp.int32)
