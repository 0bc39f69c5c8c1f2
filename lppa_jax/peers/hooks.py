"""R-IAC and ALP-GMM as strategies of the learner (``strategy.Strategy``): their state, and what ``ask`` and
``tell`` do with it (docs/design/peers.md, "Integration").

``learner`` traces these only where its static ``LearnerConfig.strategies`` holds the strategy, so a sweep of
the thesis's three strategies traces none of it.  In a sweep that includes a peer, every run carries the
peer's state (one fixed-shape batch); the run's traced strategy index selects whose choice is used.

* R-IAC (``RiacState``): a history buffer per region slot (``RiacParams.history`` long) of the scored interactions in its box, written to
  the leaf *and its ancestors* (``record``), inherited on a split like ``Regions.gamma`` (``inherit``);
  ``ask_riac`` draws a node ∝ interest over the whole tree (``riac.plan``) and returns the leaf the action
  falls in; by its own split rule (``RiacParams.split_rule``) a leaf splits when its history is full
  (``riac_split_due``), ``riac_cut`` scores the learner's 60 candidate cuts by the interest gap, and a leaf
  with no admissible cut forgets its oldest quarter (``riac_no_cut``).
* ALP-GMM (``AlpGmmState``): the history ring buffer of (action features, competence, ALP) and the mixture;
  ``ask_alpgmm`` resamples uniform candidates by a component's density (``alpgmm.plan``); ``refit`` fits
  the mixture on the last N entries at loop steps start + N·j (``refit_due``: a function of memory time
  alone, so every run of a sweep refits at the same steps and a resumed sweep refits identically).

Competence for both is ``common.competence`` of the memory column ``Memory.error`` (``peers.prediction_error``
of the same prediction LPPA's γ scores, written by ``learner.record``) under the run's cap, which each
peer's state holds (``cap``: ``common.competence_cap`` of the bootstrap, set by ``learner.init``).  R-IAC's
third mode ("near the worst prediction") reads the error itself, where clipping would make ties.  Every hook
takes the peer's own state first and reads the learner state by attribute (memory, regions, latent_map,
scaler, config, params, key, t); none imports ``learner``.
"""
from __future__ import annotations

import jax
import jax.numpy as jnp
from flax import struct

from lppa_jax import forward_model as fm
from lppa_jax.peers import alpgmm, riac
from lppa_jax.peers.common import competence
from lppa_jax.regions import assign, keep_indices, sample_in_box, subtree, to_latent
from lppa_jax.strategy import Strategy
from lppa_jax.task import Task, dims

__all__ = ["RiacState", "AlpGmmState", "init_riac", "init_alpgmm", "features", "ask_riac", "record_riac",
           "riac_split_due", "riac_cut", "riac_no_cut", "inherit", "inherit_riac", "ask_alpgmm", "record_alpgmm", "refit_due", "refit", "RIAC", "ALPGMM"]

ALPGMM_KEY = 0xA19      # folded into the learner's key for the refits (then with the memory time)


@struct.dataclass
class RiacState:
    params: riac.RiacParams   # traced
    history: jax.Array        # (R, H) int32 memory rows of each node's scored interactions, right-aligned, −1 empty
    cap: jax.Array            # () float32 e_cap of the competence map (``common.competence``)


@struct.dataclass
class AlpGmmState:
    params: alpgmm.AlpGmmParams   # random_share, reg_covar traced; fit window, k range, EM iterations static
    history: alpgmm.History       # (H, F) ring buffer of the scored loop interactions (the reach: F = 6)
    mixture: alpgmm.Mixture       # (k_max, F + 1) components
    start: jax.Array              # () int32 memory time at which the loop began (refits at start + N·j)
    fit_t: jax.Array              # () int32 memory time of the last refit, −1 none
    n_fits: jax.Array             # () int32 refits made
    cap: jax.Array                # () float32 e_cap of the competence map (``common.competence``)


def init_riac(params: riac.RiacParams, slots: int, length: int, cap: float = 1.0) -> RiacState:
    return RiacState(params=params.as_arrays(), history=jnp.full((slots, length), -1, jnp.int32),
                     cap=jnp.asarray(cap, jnp.float32))


def init_alpgmm(params: alpgmm.AlpGmmParams, length: int, start: int, cap: float = 1.0,
                n_features: int = 6) -> AlpGmmState:
    """``n_features``: the task's F, ALP-GMM's parameter space (the reach's 6)."""
    return AlpGmmState(params=params.as_arrays(), history=alpgmm.empty_history(length, n_features),
                       mixture=alpgmm.empty_mixture(params.k_max, n_features),
                       start=jnp.asarray(start, jnp.int32), fit_t=jnp.asarray(-1, jnp.int32),
                       n_fits=jnp.zeros((), jnp.int32), cap=jnp.asarray(cap, jnp.float32))


def features(actions: jax.Array, scaler: fm.FeatureScaler, task: Task) -> jax.Array:
    """(..., F) ALP-GMM's parameters of actions (..., A): the forward model's standardised features (no bias)."""
    return fm.design_matrix(actions, scaler, task)[..., :-1]


# ---------------------------------------------------------------------------------------------------
# R-IAC

def ask_riac(g: RiacState, key: jax.Array, key_action: jax.Array, state) -> tuple[jax.Array, jax.Array]:
    """(action (A,), leaf ()): R-IAC's choice.  Mode, node (∝ interest among all used nodes) and sampling
    box from ``riac.plan`` (``key``); the action is sampled in that box (unbounded in random mode) from the
    candidates of ``key_action`` and credited to the leaf that holds it, within the drawn node's subtree
    (the whole tree in random mode).

    ``learner.ask`` passes the candidate key of LPPA's own ``sample_in_box``: one run uses one strategy,
    the candidates are independent of the plan, and in a batch that mixes strategies XLA then draws and
    maps the candidates once for all of them (common subexpressions)."""
    reg, mem, p = state.regions, state.memory, g.params
    hist = g.history
    mask = (hist >= 0) & reg.used[:, None]
    rows = jnp.maximum(hist, 0)
    error, latent = mem.error[rows], mem.latent[rows]                       # (R, H), (R, H, L)
    interests = jnp.where(reg.used, riac.interest(competence(error, g.cap), mask, p.window), 0.0)
    plan = riac.plan(key, p, interests, reg.used, reg.lo, reg.hi, latent, error, mask)
    action, _ = sample_in_box(key_action, plan.lo, plan.hi, state.latent_map, state.config.task,
                              state.config.sample_attempts)
    among = jnp.where(plan.mode == riac.RANDOM, reg.used, subtree(reg, jnp.maximum(plan.region, 0)))
    return action, assign(reg, to_latent(state.latent_map, action, state.config.task), among)


def record_riac(g: RiacState, state, action, region, row, error, valid) -> RiacState:
    """The row appended to the leaf's history and all its ancestors' (only when ``valid``: scored)."""
    return g.replace(history=riac.record(g.history, state.regions.parent, region, row, valid))


def riac_split_due(g: RiacState, state, region: jax.Array) -> jax.Array:
    """() bool: whether leaf ``region`` splits now.  Rule "riac": its history (inherited entries counted,
    the interaction just told included) holds more than ``max_region_size``; "lppa": LPPA's trigger, more
    than ``split_threshold`` interactions sampled from it since it was made."""
    if g.params.split_rule == riac.LPPA_RULE:
        return state.regions.n_sampled[region] > state.params.split_threshold
    return jnp.sum(g.history[region] >= 0) > g.params.max_region_size


def riac_cut(g: RiacState, state, region: jax.Array, dims: jax.Array, values: jax.Array,
             fits=None) -> tuple[jax.Array, jax.Array]:
    """(index of the candidate cut with the largest interest gap between the children, any admissible):
    ``riac.split_scores`` on the region's R-IAC history (the learner's linear-fit scores ``fits`` are not
    R-IAC's criterion).  Rule "riac": children of at least ``min_region_size`` history entries, each at least
    ``min_range_ratio`` of the initial regions' range wide in every dimension (``riac.wide_enough``); "lppa":
    children of at least the learner's ``min_child`` entries."""
    hist = g.history[region]
    rows = jnp.maximum(hist, 0)
    scores = riac.split_scores(dims, values, state.memory.latent[rows],
                               competence(state.memory.error[rows], g.cap), hist >= 0, g.params.window)
    if g.params.split_rule == riac.LPPA_RULE:
        return riac.choose_split(scores, state.params.min_child)
    reg = state.regions
    span = riac.initial_span(reg.lo, reg.hi, reg.used, reg.parent)
    wide = riac.wide_enough(dims, values, reg.lo[region], reg.hi[region], span, g.params.min_range_ratio)
    return riac.choose_split(scores, g.params.min_region_size, wide)


def riac_no_cut(g: RiacState, state, region: jax.Array) -> RiacState:
    """Rule "riac": leaf ``region``'s history without its oldest ⌊``max_region_size`` · ``discard_ratio``⌋
    entries (no cut was admissible); "lppa": unchanged."""
    if g.params.split_rule == riac.LPPA_RULE:
        return g
    n = jnp.floor(g.params.max_region_size * g.params.discard_ratio).astype(jnp.int32)
    return g.replace(history=g.history.at[region].set(riac.forget_oldest(g.history[region], n)))


def inherit(history: jax.Array, region: jax.Array, children: jax.Array, dim: jax.Array, value: jax.Array,
            memory_latent: jax.Array) -> jax.Array:
    """(R, H) R-IAC histories after ``region`` was cut at latent[dim] = value into slots ``children`` (2,):
    each child gets the parent's entries on its side, in time order; the parent keeps its own."""
    parent = history[region]
    z = memory_latent[jnp.maximum(parent, 0), dim]
    return history.at[children[0]].set(keep_indices(parent, z < value)).at[children[1]].set(
        keep_indices(parent, z >= value))


def inherit_riac(g: RiacState, state, region, children, dim, value) -> RiacState:
    return g.replace(history=inherit(g.history, region, children, dim, value, state.memory.latent))


# ---------------------------------------------------------------------------------------------------
# ALP-GMM

def ask_alpgmm(g: AlpGmmState, key: jax.Array, key_candidates: jax.Array, state) -> tuple[jax.Array, jax.Array]:
    """(action (A,), leaf ()): ALP-GMM's choice (``alpgmm.plan`` with ``key``) among the
    ``sample_attempts`` uniform candidates of ``key_candidates`` (the first one before the first fit and for
    the random share), credited to the leaf its latent image falls in.  ``learner.ask`` passes LPPA's
    candidate key, as for ``ask_riac``."""
    task = state.config.task
    candidates = task.sample_actions(key_candidates, state.config.sample_attempts)
    plan = alpgmm.plan(key, g.params, g.mixture, features(candidates, state.scaler, task))
    action = candidates[plan.index]
    return action, assign(state.regions, to_latent(state.latent_map, action, task))


def record_alpgmm(g: AlpGmmState, state, action, region, row, error, valid) -> AlpGmmState:
    """(features, competence of ``error``) appended with its ALP against the nearest earlier entry, when
    ``valid`` (scored)."""
    return g.replace(history=alpgmm.append(g.history, features(action, state.scaler, state.config.task),
                                           competence(error, g.cap), valid))


def refit_due(g: AlpGmmState, state) -> jax.Array:
    """() bool: the interaction just told completes ALP-GMM's j-th fit window (memory time start + N·j,
    j ≥ 1) and no refit was made at this time yet."""
    done = state.t - g.start
    return (done > 0) & (done % g.params.fit_window == 0) & (g.fit_t != state.t)


def refit(g: AlpGmmState, state) -> AlpGmmState:
    """The ALP-GMM state refitted on the last N history entries (``alpgmm.fit_best``, key folded with the
    memory time); unchanged mixture when the window holds fewer than k_max entries."""
    key = jax.random.fold_in(jax.random.fold_in(state.key, ALPGMM_KEY), state.t)
    data, mask = alpgmm.fit_data(g.history, g.params.fit_window)
    mixture, _ = alpgmm.fit_best(key, data, mask, g.params)
    enough = jnp.sum(mask) >= g.params.k_max
    mixture = jax.tree.map(lambda a, b: jnp.where(enough, a, b), mixture, g.mixture)
    return g.replace(mixture=mixture, fit_t=state.t.astype(jnp.int32), n_fits=g.n_fits + 1)


# ---------------------------------------------------------------------------------------------------
# the two as strategies

RIAC = Strategy(
    name="riac", propose=ask_riac, record=record_riac, split_due=riac_split_due, cut=riac_cut, no_cut=riac_no_cut,
    inherit=inherit_riac, reads_error=True,
    params=riac.RiacParams(), init=lambda params, config, n, cap: init_riac(params, config.max_regions,
                                                                            params.history, cap),
    validate=lambda params, config, n_loop: params.validate())
ALPGMM = Strategy(
    name="alpgmm", propose=ask_alpgmm, record=record_alpgmm, refit_due=refit_due, refit=refit, reads_error=True,
    params=alpgmm.AlpGmmParams(),
    init=lambda params, config, n, cap: init_alpgmm(params, config.memory_size - n, n, cap,
                                                    dims(config.task).features),
    validate=lambda params, config, n_loop: params.validate(n_loop))
