"""The LPPA learner in ask/tell form (thesis §6.2–§6.4).

    state = init(key, config, bootstrap_result, params)
    action, region = ask(key, state)               # ε-greedy region by LP, an action sampled in its box
    outcome = world(action)                        # any world: toy, MJX, C engine, a real robot, a task's own
    state = tell(state, action, region, outcome)   # predict-before-execute γ, learn, maybe split

Key first, as evosax and optax order them.
``ask`` / ``tell`` are written for one run; ``ask_runs`` / ``tell_runs`` are the same over a leading run
axis (``vmap``), ``tell_runs`` with one batch-level ``lax.cond``: the split is computed only when some run
needs one.  The state is one pytree of fixed shapes.  Structural sizes are static (``LearnerConfig``,
carried in the state's tree structure); numeric hyper-parameters are traced (``LearnerParams``) so that
they, and the strategy, can differ between the rows of one vmapped batch.

The world is ``LearnerConfig.world``'s ``task.Task`` (what is sampled, featurised, predicted and scored;
a ``WorldConfig`` is the robot's reach), so every shape follows from the task's arrays.

Interactions live in a global per-run memory (row = time: bootstrap rows 0..N−1, then one row per
``tell``); regions own interactions through index buffers (see ``regions``).

This module holds ``ask`` and ``tell`` (record, split, peers' refits); the rest is one module each, and
re-exported here: ``learner_config`` (``LearnerConfig``, ``LearnerParams``, the readings' values),
``learner_state`` (``Memory``, ``LearnerState``, ``init``), ``learner_models`` (each region's forward model,
γ history and learning progress).
"""
from __future__ import annotations

import jax
import jax.numpy as jnp

from lppa_jax import effects
from lppa_jax import forward_model as fm
from lppa_jax import strategies
from lppa_jax.learner_config import LATENT_UNIFORM
from lppa_jax.learner_models import (gamma_value, predict, region_data, region_interest, region_lp, region_model,
                                     region_weights, units)
from lppa_jax.learner_state import LearnerState
from lppa_jax.names import STRATEGY_IDS
from lppa_jax.outcome import Outcome
from lppa_jax.peers.common import prediction_error
from lppa_jax.peers.registry import PEERS
from lppa_jax.regions import append_index, assign, sample_in_box, subtree, to_latent
from lppa_jax.splitting import apply_split, choose_cut, score_candidates, split_candidates

# The learner's other parts, one module each, re-exported here so that ``lppa_jax.learner`` is the whole API.
from lppa_jax.learner_config import (ACTION_UNIFORM, GAMMA_ESTIMATORS, GAMMA_HELDOUT, GAMMA_PREDICTION,
                                     GAMMA_RESCORED, INTERACTION_CLOCK, MIN_CHILD, SPLIT_THRESHOLD, TRACED_READINGS,
                                     VISIT_CLOCK, LearnerConfig, LearnerParams)
from lppa_jax.learner_models import family_lp, gamma_histories
from lppa_jax.learner_state import Holdout, Memory, init
from lppa_jax.regions import LatentMap

__all__ = [
    # learner_config
    "ACTION_UNIFORM", "GAMMA_ESTIMATORS", "GAMMA_HELDOUT", "GAMMA_PREDICTION", "GAMMA_RESCORED", "INTERACTION_CLOCK",
    "LATENT_UNIFORM", "MIN_CHILD", "SPLIT_THRESHOLD", "TRACED_READINGS", "VISIT_CLOCK", "LearnerConfig",
    "LearnerParams",
    # learner_state
    "Holdout", "LatentMap", "LearnerState", "Memory", "init",
    # learner_models
    "family_lp", "gamma_histories", "gamma_value", "predict", "region_data", "region_interest", "region_lp",
    "region_model", "region_weights", "units",
    # this module: ask and tell
    "choose_region", "ask", "ask_runs", "record", "best_split", "split", "maybe_split", "refitting", "refit_due",
    "refit", "maybe_refit", "tell", "tell_runs", "current_leaf",
]


# ---------------------------------------------------------------------------------------------------
# ask

def choose_region(state: LearnerState, key: jax.Array) -> jax.Array:
    """ε-greedy (§6.3): a uniformly random leaf with probability ε (always for ``random``), else the leaf of
    highest LP (|LP| where ``params.lp_abs`` is 1: ``region_interest``); ties broken uniformly at random."""
    key_eps, key_any, key_tie = jax.random.split(key, 3)
    leaf = state.regions.leaf
    lp = jnp.where(leaf, region_interest(state), -jnp.inf)
    any_leaf = jnp.argmax(jnp.where(leaf, jax.random.uniform(key_any, leaf.shape), -1.0))
    best = leaf & (lp >= jnp.max(lp))
    greedy = jnp.argmax(jnp.where(best, jax.random.uniform(key_tie, leaf.shape), -1.0))
    explore = strategies.chooses_randomly(state.params.strategy) | (jax.random.uniform(key_eps) < state.params.epsilon)
    return jnp.where(explore, any_leaf, greedy).astype(jnp.int32)


def ask(key: jax.Array, state: LearnerState) -> tuple[jax.Array, jax.Array]:
    """(action (A,), region ()): the next interaction of this run (§6.3); for R-IAC and ALP-GMM runs their
    own choice (``Peer.ask`` of ``peers.registry.PEERS``: their plan keys folded from ``key``, their uniform
    candidates those of ``key_action``), selected by the traced strategy.  The region is always a leaf:
    the one that predicts and owns the action."""
    key_region, key_action = jax.random.split(key)
    region = choose_region(state, key_region)
    action, _ = sample_in_box(key_action, state.regions.lo[region], state.regions.hi[region], state.latent_map,
                              state.config.task, state.config.sample_attempts,
                              latent_uniform=("sampling" in state.config.readings
                                              and state.params.sampling == LATENT_UNIFORM))
    for name, g in state.peers.items():     # static: only the peers this sweep includes
        strategy = STRATEGY_IDS[name]
        a, r = PEERS[name].ask(g, jax.random.fold_in(key, strategy), key_action, state)
        chosen = state.params.strategy == strategy
        action, region = jnp.where(chosen, a, action), jnp.where(chosen, r, region)
    return action, region


def ask_runs(keys: jax.Array, states: LearnerState) -> tuple[jax.Array, jax.Array]:
    """``ask`` over a leading run axis: keys (R,), states (R, …) -> (actions (R, A), regions (R,))."""
    return jax.vmap(ask)(keys, states)


# ---------------------------------------------------------------------------------------------------
# tell

def record(state: LearnerState, action: jax.Array, region: jax.Array, outcome: Outcome) -> tuple[LearnerState, jax.Array]:
    """Score the region's prediction (made from the state before this outcome), store the interaction,
    and add it to the region when valid.  Returns the state and whether the region should now split."""
    i = state.t
    task = state.config.task
    room = i < state.config.memory_size
    valid = jnp.asarray(outcome.valid, bool) & room & state.regions.leaf[region]
    effect = jnp.where(valid, jnp.asarray(outcome.effect, jnp.float32), 0.0)
    model = region_model(state, region)
    predicted = fm.predict(model, fm.design_matrix(action, state.scaler, task))
    observed = task.learner_effect(effect)
    correct = effects.is_correct(predicted, observed, state.params.pos_tol, state.params.tilt_tol,
                                 units(state).n_rotation) & valid
    z = to_latent(state.latent_map, action, task)
    fam = state.regions.family[region]
    mem = state.memory
    w = lambda arr, v: arr.at[i].set(v, mode="drop")
    memory = mem.replace(
        actions=w(mem.actions, action), latent=w(mem.latent, z), effect=w(mem.effect, effect),
        valid=w(mem.valid, valid), scored=w(mem.scored, valid), correct=w(mem.correct, correct),
        region=w(mem.region, region), family=w(mem.family, fam),
    )
    if mem.gamma is not None:           # static: a sweep that traces the γ estimator
        memory = memory.replace(gamma=w(mem.gamma, jnp.where(valid, gamma_value(state, region, model, correct), 0.0)))
    peer_states = state.peers
    if mem.error is not None:           # static: a sweep with peers (their competence, and their records)
        error = jnp.where(valid, prediction_error(predicted, observed, units(state)), 0.0)
        memory = memory.replace(error=w(mem.error, error))
        peer_states = {name: g if PEERS[name].record is None else PEERS[name].record(g, state, action, region, i,
                                                                                     error, valid)
                       for name, g in state.peers.items()}
    reg = state.regions
    add = lambda buf: jnp.where(valid, buf.at[region].set(append_index(buf[region], i)), buf)
    count = valid.astype(jnp.int32)
    regions = reg.replace(members=add(reg.members), gamma=add(reg.gamma),
                          n_owned=reg.n_owned.at[region].add(count), n_sampled=reg.n_sampled.at[region].add(count))
    inside = jnp.all((z >= reg.lo[region]) & (z <= reg.hi[region]))
    state = state.replace(
        memory=memory, regions=regions, t=jnp.where(room, i + 1, i), peers=peer_states,
        n_invalid=state.n_invalid + (room & ~jnp.asarray(outcome.valid, bool)).astype(jnp.int32),
        n_fallback=state.n_fallback + (room & ~inside).astype(jnp.int32),
        n_dropped=state.n_dropped + (~room).astype(jnp.int32),
    )
    need = valid & (regions.n_sampled[region] > state.params.split_threshold) & (
        regions.n_nodes + 2 <= state.config.max_regions)
    return state, need


def best_split(state: LearnerState, region: jax.Array) -> tuple[jax.Array, jax.Array, jax.Array]:
    """(dim, value, admissible) of the best of the L · n_cuts candidate cuts of ``region`` (the thesis's
    2-D latent: 60; one batched call)."""
    rows, mask, target = region_data(state, region)
    key = jax.random.fold_in(state.key, state.t)
    dims, values = split_candidates(key, state.regions.lo[region], state.regions.hi[region], state.config.n_cuts)
    scores = score_candidates(dims, values, state.memory.latent[rows],
                              fm.design_matrix(state.memory.actions[rows], state.scaler, state.config.task),
                              target, region_weights(state, rows, mask), state.params.pos_tol, state.params.tilt_tol,
                              state.params.ridge, units(state))
    best, ok = choose_cut(scores, state.params.min_child, strategies.splits_by_variance(state.params.strategy))
    for name, g in state.peers.items():     # static: a peer that cuts by its own rule (R-IAC: the interest gap)
        if PEERS[name].cut is not None:
            best_peer, ok_peer = PEERS[name].cut(g, state, region, dims, values)
            chosen = state.params.strategy == STRATEGY_IDS[name]
            best, ok = jnp.where(chosen, best_peer, best), jnp.where(chosen, ok_peer, ok)
    return dims[best], values[best], ok


def split(state: LearnerState, region: jax.Array) -> LearnerState:
    """Split ``region`` by its best admissible cut (unchanged state if there is none)."""
    dim, value, ok = best_split(state, region)
    regions, log = apply_split(state.regions, state.splits, region, dim, value, state.memory.latent, state.t - 1)
    pick = lambda a, b: jnp.where(ok, a, b)
    out = state.replace(regions=jax.tree.map(pick, regions, state.regions),
                        splits=jax.tree.map(pick, log, state.splits))
    inheriting = [name for name in state.peers if PEERS[name].inherit is not None]
    if inheriting:                      # static: what a peer's state gives the children (R-IAC: its histories)
        children = state.regions.n_nodes + jnp.arange(2, dtype=jnp.int32)
        new = dict(state.peers)
        for name in inheriting:
            g = state.peers[name]
            new[name] = jax.tree.map(pick, PEERS[name].inherit(g, state, region, children, dim, value), g)
        out = out.replace(peers=new)
    return out


def maybe_split(state: LearnerState, region: jax.Array, need: jax.Array) -> LearnerState:
    return jax.lax.cond(need, split, lambda s, r: s, state, region)


def refitting(state: LearnerState) -> tuple[str, ...]:
    """The peers of this state with work done only at some steps (``Peer.refit``; static)."""
    return tuple(name for name in state.peers if PEERS[name].refit is not None)


def refit_due(state: LearnerState, name: str) -> jax.Array:
    """() bool: a run of peer ``name`` whose last told interaction makes it refit (ALP-GMM: it completes a fit
    window, ``hooks.refit_due``)."""
    return (state.params.strategy == STRATEGY_IDS[name]) & PEERS[name].refit_due(state.peers[name], state)


def refit(state: LearnerState, name: str) -> LearnerState:
    """The state with peer ``name`` refitted (ALP-GMM: its mixture on its last N history entries)."""
    return state.replace(peers={**state.peers, name: PEERS[name].refit(state.peers[name], state)})


def maybe_refit(state: LearnerState, due: jax.Array, name: str) -> LearnerState:
    return jax.lax.cond(due, lambda s: refit(s, name), lambda s: s, state)


def tell(state: LearnerState, action: jax.Array, region: jax.Array, outcome: Outcome) -> LearnerState:
    """Tell the learner the outcome of ``ask``'s action: γ, memory, model data, maybe a split, and for
    ALP-GMM the mixture's refit when the interaction completes a fit window."""
    state, need = record(state, action, region, outcome)
    state = maybe_split(state, region, need)
    for name in refitting(state):
        state = maybe_refit(state, refit_due(state, name), name)
    return state


def tell_runs(states: LearnerState, actions: jax.Array, regions: jax.Array, outcomes: Outcome) -> LearnerState:
    """``tell`` over a leading run axis.  Under ``vmap`` a per-run ``lax.cond`` is a select that computes
    the split every step; here the records are vmapped and the split runs inside one ``cond`` on whether
    any run needs one (then vmapped over all runs, each applying it only where it needs it).  ALP-GMM's
    refit likewise runs inside one ``cond`` on whether any run is due (memory time start + N·j, the same
    step for every run), and there as a ``lax.map`` over the runs with a real per-run ``cond``, so EM runs
    for the ALP-GMM runs only."""
    states, need = jax.vmap(record)(states, actions, regions, outcomes)
    states = jax.lax.cond(jnp.any(need), lambda s: jax.vmap(maybe_split)(s, regions, need), lambda s: s, states)
    for name in refitting(states):
        due = jax.vmap(lambda s: refit_due(s, name))(states)
        states = jax.lax.cond(jnp.any(due), lambda s: jax.lax.map(lambda a: maybe_refit(*a, name), (s, due)),
                              lambda s: s, states)
    return states


def current_leaf(state: LearnerState, action: jax.Array, region: jax.Array) -> jax.Array:
    """``region``, or where a split since the action was asked made it an inner node, the leaf of its
    subtree that now holds the action (how K actions asked from one state are told in order)."""
    z = to_latent(state.latent_map, action[None], state.config.task)[0]
    now = assign(state.regions, z, subtree(state.regions, region))
    return jnp.where(state.regions.leaf[region], region, now)
