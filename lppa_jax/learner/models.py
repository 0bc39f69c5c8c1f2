"""What a learner state knows of its regions (thesis §6.2.1, §6.3): each region's interactions and ridge
forward model, its γ history under the run's clock, and the learning progress of every region and family.

Each function reads a ``learner_state.LearnerState`` (annotated by name: that module imports this one, for
``init``'s fit of the initial regions, and this one needs only its attributes).
"""
from __future__ import annotations

import jax
import jax.numpy as jnp

from lppa_jax import effects
from lppa_jax import forward_model as fm
from lppa_jax import progress
from lppa_jax.labels import Family
from lppa_jax.learner.readings import GAMMA_HELDOUT, GAMMA_RESCORED, INTERACTION_CLOCK
from lppa_jax.regions import assign

__all__ = ["units", "region_data", "region_weights", "region_model", "predict", "gamma_value", "gamma_histories",
           "region_lp", "region_interest", "family_lp"]


def units(state: LearnerState) -> effects.EffectUnits:
    """The scaled-effect units of this run's task (static; the reach: the object's size)."""
    return state.config.task.units()


def region_data(state: LearnerState, region: jax.Array) -> tuple[jax.Array, jax.Array, jax.Array]:
    """(memory rows (C,), mask (C,), learner effects (C, E)) of the interactions ``region`` owns."""
    idx = state.regions.members[region]
    rows = jnp.maximum(idx, 0)
    return rows, idx >= 0, state.config.task.learner_effect(state.memory.effect[rows])


def region_weights(state: LearnerState, rows: jax.Array, mask: jax.Array) -> jax.Array:
    """(C,) float32 weight of each owned interaction in the region's model: 1 for the loop's own (scored)
    interactions, ``params.boot_weight`` for the bootstrap's, 0 outside ``mask``."""
    w = jnp.where(state.memory.scored[rows], 1.0, state.params.boot_weight)
    return jnp.where(mask, w, 0.0).astype(jnp.float32)


def region_model(state: LearnerState, region: jax.Array) -> fm.LinearModel:
    """Ridge model of one region, fitted on the interactions it owns (targets: learner effects), the
    bootstrap's weighted by ``params.boot_weight``."""
    rows, mask, target = region_data(state, region)
    design = fm.design_matrix(state.memory.actions[rows], state.scaler, state.config.task)
    return fm.fit(design, target, region_weights(state, rows, mask), state.params.ridge)


def predict(state: LearnerState, action: jax.Array, region: jax.Array) -> jax.Array:
    """(E,) the region's forward-model prediction of the learner effect of ``action`` (A,)."""
    return fm.predict(region_model(state, region), fm.design_matrix(action, state.scaler, state.config.task))


def gamma_value(state: LearnerState, region: jax.Array, model: fm.LinearModel, correct: jax.Array) -> jax.Array:
    """() float32 the γ value of this step's interaction with ``region`` under ``params.gamma_estimator``
    (docs/design/learner.md, "What γ is"), from ``model``, the region's model that made this step's
    prediction (fitted before the interaction is added), and ``correct``, whether that prediction was right:

    * prediction (0): ``correct`` itself, 1 or 0;
    * re-scored (1): the share of the region's interactions ``model`` predicts within tolerance, over the
      interactions it owns (each weighted as in its fit, ``region_weights``) and this step's, weight 1;
    * held-out (2): the share of the held-out interactions in the region (``assign``: the leaf that holds
      their latent image) that ``model`` predicts within tolerance; a region holding none: ``correct``."""
    task, p = state.config.task, state.params
    right = lambda predicted, target: effects.is_correct(predicted, target, p.pos_tol, p.tilt_tol, units(state).n_rotation)
    rows, mask, target = region_data(state, region)
    weight = region_weights(state, rows, mask)
    owned = right(fm.predict(model, fm.design_matrix(state.memory.actions[rows], state.scaler, task)), target)
    rescored = (jnp.sum(jnp.where(owned, weight, 0.0)) + correct) / (jnp.sum(weight) + 1.0)
    h = state.holdout
    inside = jax.vmap(lambda z: assign(state.regions, z))(h.latent) == region
    inside = inside & h.valid
    held_right = right(fm.predict(model, fm.design_matrix(h.actions, state.scaler, task)), h.target) & inside
    n_inside = jnp.sum(inside)
    held = jnp.where(n_inside > 0, jnp.sum(held_right) / jnp.maximum(n_inside, 1), correct)
    value = jnp.where(p.gamma_estimator == GAMMA_RESCORED, rescored, correct.astype(jnp.float32))
    return jnp.where(p.gamma_estimator == GAMMA_HELDOUT, held, value).astype(jnp.float32)


def gamma_histories(state: LearnerState) -> tuple[jax.Array, jax.Array]:
    """(values (R, G), count (R,)): every slot's γ history, newest last, right-aligned, under the run's
    ``params.gamma_clock``.

    Per visit (the default): the correctness of the interactions scored in the region, in order.  Per
    interaction: one entry per memory row t − G … t − 1 (t = ``state.t``), the correctness of the region's
    latest scored interaction at or before that row (a region not visited at a row repeats its last value;
    rows before its first visit do not count).  Both come from the same index buffer (``Regions.gamma``),
    which holds at least the τ + ω + 1 newest visits either clock needs.  An entry is the interaction's
    correctness, or, where ``gamma_estimator`` is traced, its γ value under the run's estimator
    (``Memory.gamma``, ``gamma_value``)."""
    idx = state.regions.gamma                                                   # (R, G) memory rows, −1 empty
    per_row = state.memory.correct if state.memory.gamma is None else state.memory.gamma
    correct = jnp.where(idx >= 0, per_row[jnp.maximum(idx, 0)], 0).astype(jnp.float32)
    visit_values, visit_count = correct, jnp.sum(idx >= 0, axis=-1)
    if "gamma_clock" not in state.config.readings:     # static: no run of this sweep uses the other clock
        return visit_values, visit_count
    g = idx.shape[-1]
    rows = state.t - g + jnp.arange(g, dtype=jnp.int32)                          # (G,) oldest … newest row
    latest = jax.vmap(lambda buf: jnp.searchsorted(buf, rows, side="right") - 1)(idx)   # (R, G)
    at = jnp.maximum(latest, 0)
    held = (latest >= 0) & (jnp.take_along_axis(idx, at, axis=-1) >= 0)
    clock_values = jnp.where(held, jnp.take_along_axis(correct, at, axis=-1), 0.0)
    clock_count = jnp.sum(held, axis=-1)
    per_interaction = state.params.gamma_clock == INTERACTION_CLOCK
    return (jnp.where(per_interaction, clock_values, visit_values),
            jnp.where(per_interaction, clock_count, visit_count))


def region_lp(state: LearnerState) -> jax.Array:
    """(R,) learning progress of every slot (0 for slots that are not leaves or have short histories)."""
    values, count = gamma_histories(state)
    lp = progress.learning_progress(values, state.params.tau, state.params.omega, count, state.params.lp_partial)
    return jnp.where(state.regions.leaf, lp, 0.0)


def region_interest(state: LearnerState) -> jax.Array:
    """(R,) what the ε-greedy choice maximises: LP (eq. 6.1, signed as the text states it) or, where
    ``params.lp_abs`` is 1, |LP| (IAC's and R-IAC's interest)."""
    lp = region_lp(state)
    return jnp.where(state.params.lp_abs == 1, jnp.abs(lp), lp)


def family_lp(state: LearnerState) -> jax.Array:
    """(2,) mean LP over the leaves of each family, indexed by ``labels.Family``; 0 for a family without
    leaves."""
    lp = region_lp(state)
    fam = state.regions.family
    out = []
    for f in Family:
        m = state.regions.leaf & (fam == f)
        out.append(jnp.sum(jnp.where(m, lp, 0.0)) / jnp.maximum(jnp.sum(m), 1))
    return jnp.stack(out)

