"""What a learner state knows of its regions (thesis §6.2.1, §6.3): each region's interactions and ridge
forward model, its γ history under the run's clock, and the learning progress of every region and family.
"""
from __future__ import annotations

from typing import TYPE_CHECKING

import jax
import jax.numpy as jnp

from lppa_jax import effects
from lppa_jax import forward_model as fm
from lppa_jax import progress
from lppa_jax.labels import Family
from lppa_jax.learner_config import INTERACTION_CLOCK

if TYPE_CHECKING:                    # the state's module imports this one (init fits the initial regions)
    from lppa_jax.learner_state import LearnerState

__all__ = ["units", "region_data", "region_weights", "region_model", "predict", "gamma_histories", "region_lp",
           "family_lp"]


def units(state: LearnerState) -> effects.EffectUnits:
    """The scaled-effect units of this run's task (static; the reach: ``effects.object_units``)."""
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


def gamma_histories(state: LearnerState) -> tuple[jax.Array, jax.Array]:
    """(values (R, G), count (R,)): every slot's γ history, newest last, right-aligned, under the run's
    ``params.gamma_clock``.

    Per visit (the default): the correctness of the interactions scored in the region, in order.  Per
    interaction: one entry per memory row t − G … t − 1 (t = ``state.t``), the correctness of the region's
    latest scored interaction at or before that row (a region not visited at a row repeats its last value;
    rows before its first visit do not count).  Both come from the same index buffer (``Regions.gamma``),
    which holds at least the τ + ω + 1 newest visits either clock needs."""
    idx = state.regions.gamma                                                   # (R, G) memory rows, −1 empty
    correct = jnp.where(idx >= 0, state.memory.correct[jnp.maximum(idx, 0)], False)
    visit_values, visit_count = correct.astype(jnp.float32), jnp.sum(idx >= 0, axis=-1)
    if "gamma_clock" not in state.config.readings:     # static: no run of this sweep uses the other clock
        return visit_values, visit_count
    g = idx.shape[-1]
    rows = state.t - g + jnp.arange(g, dtype=jnp.int32)                          # (G,) oldest … newest row
    latest = jax.vmap(lambda buf: jnp.searchsorted(buf, rows, side="right") - 1)(idx)   # (R, G)
    at = jnp.maximum(latest, 0)
    held = (latest >= 0) & (jnp.take_along_axis(idx, at, axis=-1) >= 0)
    clock_values = jnp.where(held, jnp.take_along_axis(correct, at, axis=-1), False).astype(jnp.float32)
    clock_count = jnp.sum(held, axis=-1)
    per_interaction = state.params.gamma_clock == INTERACTION_CLOCK
    return (jnp.where(per_interaction, clock_values, visit_values),
            jnp.where(per_interaction, clock_count, visit_count))


def region_lp(state: LearnerState) -> jax.Array:
    """(R,) learning progress of every slot (0 for slots that are not leaves or have short histories)."""
    values, count = gamma_histories(state)
    lp = progress.learning_progress(values, state.params.tau, state.params.omega, count, state.params.lp_partial)
    return jnp.where(state.regions.leaf, lp, 0.0)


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

