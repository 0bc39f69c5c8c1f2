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
the robot's reach is ``lppa_jax.worlds.robot.task.ReachTask``), so every shape follows from the task's arrays.

Interactions live in a global per-run memory (row = time: bootstrap rows 0..N−1, then one row per
``tell``); regions own interactions through index buffers (see ``regions``).

A strategy is a value (``strategy.Strategy``): the config's static tuple ``LearnerConfig.strategies`` holds
the strategies a batch may run, a run's traced ``params.strategy`` indexes it, and ``ask`` / ``tell``
dispatch on it with ``lax.switch`` (``_switch``), so only the strategies in the tuple are traced.  The
package's other modules: ``config``, ``state``, ``models`` (``lppa_jax.learner``'s doc).
"""
from __future__ import annotations

import jax
import jax.numpy as jnp

from lppa_jax import effects
from lppa_jax import forward_model as fm
from lppa_jax.learner.config import LearnerConfig
from lppa_jax.learner.models import gamma_value, region_data, region_model, region_weights, units
from lppa_jax.learner.state import LearnerState
from lppa_jax.outcome import Outcome
from lppa_jax.peers.common import prediction_error
from lppa_jax.learner.readings import LATENT_UNIFORM
from lppa_jax.regions import append_index, assign, sample_in_box, subtree, to_latent
from lppa_jax.splitting import apply_split, choose_cut, score_candidates, split_candidates
from lppa_jax.strategy import Strategy

__all__ = ["ask", "ask_runs", "record", "split_due", "best_split", "tell", "tell_runs", "current_leaf"]


def _switch(state: LearnerState, branches: list):
    """``lax.switch`` on the run's strategy index over one branch per strategy of the config (a plain call
    where the tuple holds one)."""
    if len(branches) == 1:
        return branches[0]()
    return jax.lax.switch(jnp.clip(state.params.strategy, 0, len(branches) - 1), branches)


def _own(state: LearnerState, strategy: Strategy):
    return state.strategy_state.get(strategy.name)


# ---------------------------------------------------------------------------------------------------
# ask

def ask(key: jax.Array, state: LearnerState) -> tuple[jax.Array, jax.Array]:
    """(action (A,), region ()): the next interaction of this run (§6.3).  A strategy that chooses a region
    (``Strategy.choose``: LPPA's ε-greedy LP, random's uniform leaf) has its action sampled in the region's
    box; one that proposes the action itself (``Strategy.propose``: R-IAC, ALP-GMM) gets the run's key folded
    with its index and the in-box sampling's candidate key.  The region is always a leaf: the one that
    predicts and owns the action."""
    key_region, key_action = jax.random.split(key)
    strategies = state.config.strategies
    proposers = [i for i, s in enumerate(strategies) if s.propose is not None]
    action = region = None
    if len(proposers) < len(strategies):    # static: some strategy chooses a region, its action sampled there
        unused = lambda: jnp.zeros((), jnp.int32)     # a proposer's branch: its own action replaces this one
        region = _switch(state, [unused if s.choose is None else (lambda s=s: s.choose(_own(state, s), key_region, state))
                                 for s in strategies])
        action, _ = sample_in_box(key_action, state.regions.lo[region], state.regions.hi[region], state.latent_map,
                                  state.config.task, state.config.sample_attempts,
                                  latent_uniform=("sampling" in state.config.readings
                                                  and state.params.sampling == LATENT_UNIFORM))
    if not proposers:
        return action, region
    chosen = lambda: (action, region)
    return _switch(state, [chosen if s.propose is None else
                           (lambda i=i, s=s: s.propose(_own(state, s), jax.random.fold_in(key, i), key_action, state))
                           for i, s in enumerate(strategies)])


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
    error = None
    if mem.error is not None:           # static: a strategy reads the competence (the peers)
        error = jnp.where(valid, prediction_error(predicted, observed, units(state)), 0.0)
        memory = memory.replace(error=w(mem.error, error))
    # Each stateful strategy records into its own state on every run (only its own runs read that state).
    own = {s.name: state.strategy_state[s.name] if s.record is None else
           s.record(state.strategy_state[s.name], state, action, region, i, error, valid)
           for s in state.config.stateful}
    reg = state.regions
    add = lambda buf: jnp.where(valid, buf.at[region].set(append_index(buf[region], i)), buf)
    count = valid.astype(jnp.int32)
    regions = reg.replace(members=add(reg.members), gamma=add(reg.gamma),
                          n_owned=reg.n_owned.at[region].add(count), n_sampled=reg.n_sampled.at[region].add(count))
    inside = jnp.all((z >= reg.lo[region]) & (z <= reg.hi[region]))
    state = state.replace(
        memory=memory, regions=regions, t=jnp.where(room, i + 1, i), strategy_state=own,
        n_invalid=state.n_invalid + (room & ~jnp.asarray(outcome.valid, bool)).astype(jnp.int32),
        n_fallback=state.n_fallback + (room & ~inside).astype(jnp.int32),
        n_dropped=state.n_dropped + (~room).astype(jnp.int32),
    )
    need = valid & split_due(state, region) & (regions.n_nodes + 2 <= state.config.max_regions)
    return state, need


def split_due(state: LearnerState, region: jax.Array) -> jax.Array:
    """() bool: whether leaf ``region``, just told a valid interaction, is to split by the run's strategy's
    trigger (``Strategy.split_due``; LPPA's: more than ``split_threshold`` interactions sampled from it since
    it was made, §6.4)."""
    lppa = lambda: state.regions.n_sampled[region] > state.params.split_threshold
    strategies = state.config.strategies
    if all(s.split_due is None for s in strategies):     # static: every strategy splits at LPPA's trigger
        return lppa()
    return _switch(state, [lppa if s.split_due is None else (lambda s=s: s.split_due(_own(state, s), state, region))
                           for s in strategies])


def best_split(state: LearnerState, region: jax.Array) -> tuple[jax.Array, jax.Array, jax.Array]:
    """(dim, value, admissible) of the best of the L · n_cuts candidate cuts of ``region`` (the thesis's
    2-D latent: 60, scored in one batched call) by the run's strategy's rule (``Strategy.cut``; LPPA's: the
    children's prediction accuracy)."""
    rows, mask, target = region_data(state, region)
    key = jax.random.fold_in(state.key, state.t)
    dims, values = split_candidates(key, state.regions.lo[region], state.regions.hi[region], state.config.n_cuts)
    scores = score_candidates(dims, values, state.memory.latent[rows],
                              fm.design_matrix(state.memory.actions[rows], state.scaler, state.config.task),
                              target, region_weights(state, rows, mask), state.params.pos_tol, state.params.tilt_tol,
                              state.params.ridge, units(state))
    by_accuracy = lambda: choose_cut(scores, state.params.min_child, False)
    best, ok = _switch(state, [by_accuracy if s.cut is None else
                               (lambda s=s: s.cut(_own(state, s), state, region, dims, values, scores))
                               for s in state.config.strategies])
    return dims[best], values[best], ok


def split(state: LearnerState, region: jax.Array) -> LearnerState:
    """Split ``region`` by its best admissible cut (unchanged tree if there is none); each stateful
    strategy's state gives the children their part (``Strategy.inherit``; R-IAC: its histories).  Where no
    cut is admissible, the run's own strategy's state takes its ``Strategy.no_cut``."""
    dim, value, ok = best_split(state, region)
    regions, log = apply_split(state.regions, state.splits, region, dim, value, state.memory.latent, state.t - 1)
    pick = lambda a, b: jnp.where(ok, a, b)
    out = state.replace(regions=jax.tree.map(pick, regions, state.regions),
                        splits=jax.tree.map(pick, log, state.splits))
    inheriting = [s for s in state.config.stateful if s.inherit is not None]
    uncut = [(i, s) for i, s in enumerate(state.config.strategies) if s.no_cut is not None]
    if inheriting or uncut:
        children = state.regions.n_nodes + jnp.arange(2, dtype=jnp.int32)
        own = dict(state.strategy_state)
        for s in inheriting:
            g = own[s.name]
            own[s.name] = jax.tree.map(pick, s.inherit(g, state, region, children, dim, value), g)
        for i, s in uncut:
            g = own[s.name]
            mine = ~ok & (state.params.strategy == i)
            own[s.name] = jax.tree.map(lambda a, b: jnp.where(mine, a, b), s.no_cut(g, state, region), g)
        out = out.replace(strategy_state=own)
    return out


def maybe_split(state: LearnerState, region: jax.Array, need: jax.Array) -> LearnerState:
    return jax.lax.cond(need, split, lambda s, r: s, state, region)


def _refitting(config: LearnerConfig) -> list[tuple[int, Strategy]]:
    """(index, strategy) of the strategies with work done only at some steps (``Strategy.refit``)."""
    return [(i, s) for i, s in enumerate(config.strategies) if s.refit is not None]


def _refit_due(state: LearnerState, i: int, s: Strategy) -> jax.Array:
    """() bool: a run of strategy ``i`` whose last told interaction makes it refit (ALP-GMM: it completes a
    fit window)."""
    return (state.params.strategy == i) & s.refit_due(state.strategy_state[s.name], state)


def _maybe_refit(state: LearnerState, due: jax.Array, s: Strategy) -> LearnerState:
    refit = lambda st: st.with_strategy_state(s.name, s.refit(st.strategy_state[s.name], st))
    return jax.lax.cond(due, refit, lambda st: st, state)


def tell(state: LearnerState, action: jax.Array, region: jax.Array, outcome: Outcome) -> LearnerState:
    """Tell the learner the outcome of ``ask``'s action: γ, memory, model data, maybe a split, and for
    ALP-GMM the mixture's refit when the interaction completes a fit window."""
    state, need = record(state, action, region, outcome)
    state = maybe_split(state, region, need)
    for i, s in _refitting(state.config):
        state = _maybe_refit(state, _refit_due(state, i, s), s)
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
    for i, s in _refitting(states.config):
        due = jax.vmap(lambda st: _refit_due(st, i, s))(states)
        states = jax.lax.cond(jnp.any(due), lambda st: jax.lax.map(lambda a: _maybe_refit(*a, s), (st, due)),
                              lambda st: st, states)
    return states


def current_leaf(state: LearnerState, action: jax.Array, region: jax.Array) -> jax.Array:
    """``region``, or where a split since the action was asked made it an inner node, the leaf of its
    subtree that now holds the action (how K actions asked from one state are told in order)."""
    z = to_latent(state.latent_map, action[None], state.config.task)[0]
    now = assign(state.regions, z, subtree(state.regions, region))
    return jnp.where(state.regions.leaf[region], region, now)
