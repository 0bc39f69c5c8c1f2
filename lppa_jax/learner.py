"""The LPPA learner in ask/tell form (thesis §6.2–§6.4).

    state = init(key, config, bootstrap_result, params)
    action, region = ask(key, state)               # ε-greedy region by LP, an action sampled in its box
    outcome = world(action)                        # any world: toy, MJX, C engine, a real robot
    state = tell(state, action, region, outcome)   # predict-before-execute γ, learn, maybe split

Key first, as evosax and optax order them (formerly named ``propose(state, key)`` / ``observe``).
``ask`` / ``tell`` are written for one run; ``ask_runs`` / ``tell_runs`` are the same over a leading run
axis (``vmap``), ``tell_runs`` with one batch-level ``lax.cond``: the split is computed only when some run
needs one.  The state is one pytree of fixed shapes.  Structural sizes are static (``LearnerConfig``,
carried in the state's tree structure); numeric hyper-parameters are traced (``LearnerParams``) so that
they, and the strategy, can differ between the rows of one vmapped batch.

Interactions live in a global per-run memory (row = time: bootstrap rows 0..N−1, then one row per
``tell``); regions own interactions through index buffers (see ``regions``).
"""
from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np
from flax import struct

from lppa_jax import effects
from lppa_jax import forward_model as fm
from lppa_jax import progress, strategies
from lppa_jax.labels import Family
from lppa_jax.names import PEER_STRATEGIES, STRATEGY_IDS, THESIS_STRATEGIES
from lppa_jax.outcome import Outcome
from lppa_jax.peers.registry import PEERS
from lppa_jax.peers.alpgmm import AlpGmmParams
from lppa_jax.peers.common import competence_cap, prediction_error
from lppa_jax.peers.riac import RiacParams
from lppa_jax.regions import LatentMap, Regions, append_index, assign, make_regions, sample_in_box, subtree, to_latent
from lppa_jax.splitting import (N_CUTS, SplitLog, apply_split, choose_cut, empty_log, score_candidates,
                                split_candidates)
from lppa_jax.world.config import DEFAULT, WorldConfig

# The γ clock (LearnerParams.gamma_clock) and the in-box sampling (LearnerParams.sampling): see
# docs/design/learner.md, "Open readings".
VISIT_CLOCK, INTERACTION_CLOCK = 0, 1
ACTION_UNIFORM, LATENT_UNIFORM = 0, 1
TRACED_READINGS = {"gamma_clock": VISIT_CLOCK, "sampling": ACTION_UNIFORM}   # field: its default

# Samples a child must own for its 7-parameter local linear fit to count (10 per parameter; see design).
MIN_CHILD = 10 * fm.N_PARAMS
# Split when more than this many interactions were sampled from a region (§6.4; see docs/design/learner.md).
SPLIT_THRESHOLD = 4 * MIN_CHILD


@dataclasses.dataclass(frozen=True)
class LearnerConfig:
    """Static structure (hashable; changing it recompiles)."""

    memory_size: int = 3000      # rows of the interaction memory: bootstrap + loop interactions
    max_regions: int = 64        # region slots (initial regions + 2 per split)
    capacity: int = 1024         # members per region (≥ bootstrap + split threshold + 1: see design)
    gamma_len: int = 64          # γ history per region (≥ τ + ω + 1)
    sample_attempts: int = 512   # rejection-sampling candidates per proposal
    n_cuts: int = N_CUTS         # cut values per latent dimension
    world: WorldConfig = DEFAULT  # the action space
    # Peer strategies whose state every run carries (PEER_STRATEGIES): () for a sweep of
    # the thesis's three, which then traces none of the peers' work.  ExperimentConfig sets it from its
    # strategies.
    peers: tuple[str, ...] = ()
    riac_history: int = 256      # R-IAC: scored interactions kept per node (≥ its window ζ)
    # The costly open readings (LearnerParams fields in TRACED_READINGS) whose other value some run takes:
    # only those trace their alternative, so a sweep of the default reading runs the default program.
    # ExperimentConfig sets it from its params and grid.
    readings: tuple[str, ...] = ()

    @property
    def max_splits(self) -> int:
        return self.max_regions // 2

    def validate(self) -> "LearnerConfig":
        for name in ("memory_size", "max_regions", "capacity", "gamma_len", "sample_attempts", "n_cuts"):
            if getattr(self, name) < 1:
                raise ValueError(f"learner config: {name}={getattr(self, name)} must be ≥ 1")
        if self.max_regions < 2:
            raise ValueError(f"learner config: max_regions={self.max_regions} must be ≥ 2")
        if not isinstance(self.peers, tuple) or any(p not in PEER_STRATEGIES for p in self.peers):
            raise ValueError(f"learner config: peers={self.peers!r} must be a tuple of "
                             f"{', '.join(PEER_STRATEGIES)}")
        if self.riac_history < 2:
            raise ValueError(f"learner config: riac_history={self.riac_history} must be ≥ 2")
        if not isinstance(self.readings, tuple) or any(r not in TRACED_READINGS for r in self.readings):
            raise ValueError(f"learner config: readings={self.readings!r} must be a tuple of "
                             f"{', '.join(TRACED_READINGS)}")
        return self


@struct.dataclass
class LearnerParams:
    """Traced hyper-parameters (thesis defaults); may differ between vmapped runs."""

    epsilon: jax.Array = 0.10                      # §6.3 ε-greedy
    tau: jax.Array = progress.TAU                  # §6.3
    omega: jax.Array = progress.OMEGA              # §6.3
    pos_tol: jax.Array | None = None               # m; None: the object radius (effects.object_units)
    rot_tol: jax.Array | None = None               # rad, tilt; None: effects.object_units(world).tilt
    ridge: jax.Array = fm.RIDGE
    split_threshold: jax.Array = SPLIT_THRESHOLD   # split when interactions sampled from a region exceed this
    min_child: jax.Array = MIN_CHILD               # degenerate-child guard
    strategy: jax.Array = strategies.LPPA          # strategies.LPPA / RANDOM / VARIANCE / RIAC / ALPGMM
    # The readings of what §6.2–§6.4 leave open (docs/design/learner.md, "Open readings"); the defaults are
    # the pre-registered reading.  Each is traced, so a --grid over them is one vmapped sweep.
    boot_weight: jax.Array = 1.0   # weight of the bootstrap interactions in a region's forward model and its
                                   # split scoring: 1 fitted on them, 0 on the loop's own interactions only,
                                   # between: a weak prior that the loop's interactions outweigh
    gamma_clock: jax.Array = VISIT_CLOCK   # γ_i indexed by the region's own visits, or by every interaction
                                           # (INTERACTION_CLOCK: an unvisited region repeats its last value)
    lp_partial: jax.Array = 0      # LP of a history shorter than τ + ω + 1: 0 (0), or over what exists (1)
    sampling: jax.Array = ACTION_UNIFORM   # an action in a box: uniform actions whose latent image falls in it,
                                           # or LATENT_UNIFORM: the candidate nearest a uniform point of the box

    def resolve(self, config: LearnerConfig) -> "LearnerParams":
        """The tolerances left None set by the object-size rule of ``config.world`` (effects.object_units)."""
        units = effects.object_units(config.world)
        return dataclasses.replace(self, pos_tol=units.position if self.pos_tol is None else self.pos_tol,
                                   rot_tol=units.tilt if self.rot_tol is None else self.rot_tol)

    def as_arrays(self) -> "LearnerParams":
        ints = {"tau", "omega", "split_threshold", "min_child", "strategy", "gamma_clock", "lp_partial", "sampling"}
        return LearnerParams(**{f.name: jnp.asarray(getattr(self, f.name), jnp.int32 if f.name in ints else jnp.float32)
                                for f in dataclasses.fields(self)})

    def validate(self, config: LearnerConfig) -> "LearnerParams":
        """ValueError naming the first out-of-range field (host-side, concrete values)."""
        resolved = self.resolve(config)
        v = {f.name: np.asarray(getattr(resolved, f.name)) for f in dataclasses.fields(self)}
        allowed_names = list(THESIS_STRATEGIES) + list(config.peers)
        allowed = [strategies.strategy_id(p) for p in allowed_names]
        named = ", ".join(f"{i} ({p})" for i, p in zip(allowed, allowed_names))
        peers_note = "" if len(config.peers) == len(PEER_STRATEGIES) else (
            "; a peer strategy needs LearnerConfig.peers to name it")
        checks = [
            ("epsilon", np.all((v["epsilon"] >= 0) & (v["epsilon"] <= 1)), "in [0, 1]"),
            ("tau", np.all(v["tau"] >= 1), "≥ 1"),
            ("omega", np.all(v["omega"] >= 0), "≥ 0"),
            ("tau", np.all(v["tau"] + v["omega"] + 1 <= config.gamma_len), f"with ω: τ + ω + 1 ≤ gamma_len={config.gamma_len}"),
            ("pos_tol", np.all(np.isfinite(v["pos_tol"]) & (v["pos_tol"] > 0)), "finite and > 0 m"),
            ("rot_tol", np.all(np.isfinite(v["rot_tol"]) & (v["rot_tol"] > 0)), "finite and > 0 rad"),
            ("ridge", np.all(np.isfinite(v["ridge"]) & (v["ridge"] > 0)), "finite and > 0"),
            ("min_child", np.all(v["min_child"] >= 1), "≥ 1"),
            ("split_threshold", np.all(v["split_threshold"] >= 2 * v["min_child"]), "≥ 2 · min_child"),
            ("split_threshold", np.all(v["split_threshold"] < config.capacity), f"< capacity={config.capacity}"),
            ("strategy", np.all(np.isin(v["strategy"], allowed)), f"one of {named}{peers_note}"),
            ("boot_weight", np.all((v["boot_weight"] >= 0) & (v["boot_weight"] <= 1)), "in [0, 1]"),
            ("gamma_clock", np.all(np.isin(v["gamma_clock"], [VISIT_CLOCK, INTERACTION_CLOCK])),
             "0 (per visit) or 1 (per interaction)"),
            ("lp_partial", np.all(np.isin(v["lp_partial"], [0, 1])), "0 or 1"),
            ("sampling", np.all(np.isin(v["sampling"], [ACTION_UNIFORM, LATENT_UNIFORM])),
             "0 (action-uniform) or 1 (latent-uniform)"),
        ]
        for name, ok, allowed in checks:
            if not ok:
                raise ValueError(f"learner params: {name}={v[name].tolist()!r} out of range; must be {allowed}")
        for name in TRACED_READINGS:
            if name not in config.readings and np.any(v[name] != TRACED_READINGS[name]):
                raise ValueError(f"learner params: {name}={v[name].tolist()!r} needs {name!r} in "
                                 f"LearnerConfig.readings (the learner traces that reading only where asked)")
        return self


@struct.dataclass
class Memory:
    """A run's interactions, row = time (bootstrap first)."""

    actions: jax.Array   # (M, 5) float32
    latent: jax.Array    # (M, 2) float32 latent image of the action
    effect: jax.Array    # (M, 6) float32 the world's raw effect (Δpos m, rotation vector rad); 0 where invalid
    valid: jax.Array     # (M,) bool (False also for rows not written yet)
    scored: jax.Array    # (M,) bool: predicted before execution (loop interactions, not bootstrap)
    correct: jax.Array   # (M,) bool: that prediction was within tolerance
    region: jax.Array    # (M,) int32 region drawn for / initial cluster region; −1 none
    family: jax.Array    # (M,) int32 family of that region; −1 none
    # (M,) float32 the peers' competence: ‖scaled (prediction − effect)‖ of the scored prediction
    # (peers.prediction_error), 0 where not scored; None unless LearnerConfig.peers is non-empty
    error: jax.Array | None = None


@struct.dataclass
class LearnerState:
    memory: Memory
    regions: Regions
    splits: SplitLog
    latent_map: LatentMap
    scaler: fm.FeatureScaler
    params: LearnerParams
    key: jax.Array           # () key for split candidates (folded with time)
    t: jax.Array             # () int32 rows written (next row index)
    n_invalid: jax.Array     # () int32 invalid interactions observed after bootstrap
    n_fallback: jax.Array    # () int32 proposals whose action fell outside its region box
    n_dropped: jax.Array     # () int32 observations beyond memory_size (not recorded)
    # one state per peer strategy that config.peers names (``peers.registry.PEERS``), by name; empty for a sweep
    # of the thesis's three
    peers: dict = struct.field(default_factory=dict)
    config: LearnerConfig = struct.field(pytree_node=False, default=LearnerConfig())

    @property
    def riac(self):
        """R-IAC's state (params, node histories, cap), or None."""
        return self.peers.get("riac")

    @property
    def alpgmm(self):
        """ALP-GMM's state (params, history, mixture, cap), or None."""
        return self.peers.get("alpgmm")

    def with_peer(self, name: str, peer_state) -> "LearnerState":
        """The state with peer ``name``'s state replaced."""
        return self.replace(peers={**self.peers, name: peer_state})


# ---------------------------------------------------------------------------------------------------
# init (host)

def init(key: jax.Array, config: LearnerConfig, boot, params: LearnerParams = LearnerParams(),
         riac: RiacParams = RiacParams(), alpgmm: AlpGmmParams = AlpGmmParams(),
         peer_params: dict | None = None) -> LearnerState:
    """Learner state from a ``bootstrap.BootstrapResult`` (host-side; values validated here).  ``key``: the
    run's own PRNG key (its splits' candidates, its peers' refits), first as everywhere; no default, so that
    two runs never share a stream by accident.  ``riac`` / ``alpgmm``: the peers' parameters, used only where
    ``config.peers`` names them; ``peer_params``: any peer's parameters by name (a plug-in's; default its
    ``Peer.params()``)."""
    config.validate()
    params.validate(config)
    n = len(boot.actions)
    m = config.memory_size
    if n > m:
        raise ValueError(f"learner config: memory_size={m} smaller than the {n} bootstrap interactions")
    peer_params = {"riac": riac, "alpgmm": alpgmm, **(peer_params or {})}
    peer_params = {name: peer_params[name] if name in peer_params else PEERS[name].params() for name in config.peers}
    for name in config.peers:
        if PEERS[name].validate is not None:
            PEERS[name].validate(peer_params[name], config, m - n)
    if len(boot.region_family) > config.max_regions:
        raise ValueError(f"learner config: max_regions={config.max_regions} < {len(boot.region_family)} initial regions")
    latent_map = LatentMap(matrix=jnp.asarray(boot.matrix), offset=jnp.asarray(boot.offset))
    pad = lambda x, fill, dtype: np.concatenate([np.asarray(x, dtype), np.full((m - n,) + np.shape(x)[1:], fill, dtype)])
    actions = pad(boot.actions, 0.0, np.float32)
    labels = np.asarray(boot.labels, np.int32)
    fam = np.where(labels >= 0, np.asarray(boot.region_family)[np.maximum(labels, 0)], -1)
    memory = Memory(
        actions=jnp.asarray(actions),
        latent=to_latent(latent_map, jnp.asarray(actions)),
        effect=jnp.asarray(pad(boot.effects, 0.0, np.float32)),
        valid=jnp.asarray(pad(boot.valid, False, bool)),
        scored=jnp.zeros((m,), bool), correct=jnp.zeros((m,), bool),
        region=jnp.asarray(pad(labels, -1, np.int32)), family=jnp.asarray(pad(fam, -1, np.int32)),
        error=jnp.zeros((m,), jnp.float32) if config.peers else None,
    )
    k = len(boot.region_family)
    regions = make_regions(boot.lo, boot.hi, boot.region_family, [np.flatnonzero(labels == r) for r in range(k)],
                           config.max_regions, config.capacity, config.gamma_len, born=n)
    zero = jnp.zeros((), jnp.int32)
    state = LearnerState(
        memory=memory, regions=regions, splits=empty_log(config.max_splits), latent_map=latent_map,
        scaler=fm.FeatureScaler(mean=jnp.asarray(boot.feature_mean), std=jnp.asarray(boot.feature_std)),
        params=params.resolve(config).as_arrays(), key=key, t=jnp.asarray(n, jnp.int32), n_invalid=zero, n_fallback=zero,
        n_dropped=zero, peers={}, config=config,
    )
    if not config.peers:
        return state
    cap = competence_cap(*_bootstrap_errors(state, jnp.arange(k)))
    return state.replace(peers={name: PEERS[name].init(peer_params[name], config, n, cap) for name in config.peers})


@jax.jit
def _bootstrap_errors(state: LearnerState, initial: jax.Array) -> tuple[jax.Array, jax.Array]:
    """((k, C) in-sample prediction errors, (k, C) mask) of the initial regions ``initial`` (k,): each
    region's ridge model fitted on all the bootstrap interactions it owns (weight 1, whatever
    ``boot_weight``), scored on those same interactions.  Their percentile is the peers' competence cap."""
    def one(region):
        rows, mask, target = region_data(state, region)
        design = fm.design_matrix(state.memory.actions[rows], state.scaler)
        model = fm.fit(design, target, mask.astype(jnp.float32), state.params.ridge)
        return prediction_error(fm.predict(model, design), target, units(state)), mask
    return jax.vmap(one)(initial)


# ---------------------------------------------------------------------------------------------------
# models and learning progress

def units(state: LearnerState) -> effects.EffectUnits:
    """The scaled-effect units of this run's world (static)."""
    return effects.object_units(state.config.world)


def region_data(state: LearnerState, region: jax.Array) -> tuple[jax.Array, jax.Array, jax.Array]:
    """(memory rows (C,), mask (C,), learner effects (C, 6)) of the interactions ``region`` owns."""
    idx = state.regions.members[region]
    rows = jnp.maximum(idx, 0)
    return rows, idx >= 0, effects.learner_effect(state.memory.effect[rows])


def region_weights(state: LearnerState, rows: jax.Array, mask: jax.Array) -> jax.Array:
    """(C,) float32 weight of each owned interaction in the region's model: 1 for the loop's own (scored)
    interactions, ``params.boot_weight`` for the bootstrap's, 0 outside ``mask``."""
    w = jnp.where(state.memory.scored[rows], 1.0, state.params.boot_weight)
    return jnp.where(mask, w, 0.0).astype(jnp.float32)


def region_model(state: LearnerState, region: jax.Array) -> fm.LinearModel:
    """Ridge model of one region, fitted on the interactions it owns (targets: learner effects), the
    bootstrap's weighted by ``params.boot_weight``."""
    rows, mask, target = region_data(state, region)
    design = fm.design_matrix(state.memory.actions[rows], state.scaler)
    return fm.fit(design, target, region_weights(state, rows, mask), state.params.ridge)


def predict(state: LearnerState, action: jax.Array, region: jax.Array) -> jax.Array:
    """(6,) the region's forward-model prediction of the learner effect of ``action`` (5,)."""
    return fm.predict(region_model(state, region), fm.design_matrix(action, state.scaler))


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


# ---------------------------------------------------------------------------------------------------
# ask

def choose_region(state: LearnerState, key: jax.Array) -> jax.Array:
    """ε-greedy (§6.3): a uniformly random leaf with probability ε (always for ``random``), else the leaf of
    highest LP; ties broken uniformly at random."""
    key_eps, key_any, key_tie = jax.random.split(key, 3)
    leaf = state.regions.leaf
    lp = jnp.where(leaf, region_lp(state), -jnp.inf)
    any_leaf = jnp.argmax(jnp.where(leaf, jax.random.uniform(key_any, leaf.shape), -1.0))
    best = leaf & (lp >= jnp.max(lp))
    greedy = jnp.argmax(jnp.where(best, jax.random.uniform(key_tie, leaf.shape), -1.0))
    explore = strategies.chooses_randomly(state.params.strategy) | (jax.random.uniform(key_eps) < state.params.epsilon)
    return jnp.where(explore, any_leaf, greedy).astype(jnp.int32)


def ask(key: jax.Array, state: LearnerState) -> tuple[jax.Array, jax.Array]:
    """(action (5,), region ()): the next interaction of this run (§6.3); for R-IAC and ALP-GMM runs their
    own choice (``Peer.ask`` of ``peers.registry.PEERS``: their plan keys folded from ``key``, their uniform
    candidates those of ``key_action``), selected by the traced strategy.  The region is always a leaf:
    the one that predicts and owns the action."""
    key_region, key_action = jax.random.split(key)
    region = choose_region(state, key_region)
    action, _ = sample_in_box(key_action, state.regions.lo[region], state.regions.hi[region], state.latent_map,
                              state.config.world, state.config.sample_attempts,
                              latent_uniform=("sampling" in state.config.readings
                                              and state.params.sampling == LATENT_UNIFORM))
    for name, g in state.peers.items():     # static: only the peers this sweep includes
        strategy = STRATEGY_IDS[name]
        a, r = PEERS[name].ask(g, jax.random.fold_in(key, strategy), key_action, state)
        chosen = state.params.strategy == strategy
        action, region = jnp.where(chosen, a, action), jnp.where(chosen, r, region)
    return action, region


def ask_runs(keys: jax.Array, states: LearnerState) -> tuple[jax.Array, jax.Array]:
    """``ask`` over a leading run axis: keys (R,), states (R, …) -> (actions (R, 5), regions (R,))."""
    return jax.vmap(ask)(keys, states)


# ---------------------------------------------------------------------------------------------------
# tell

def record(state: LearnerState, action: jax.Array, region: jax.Array, outcome: Outcome) -> tuple[LearnerState, jax.Array]:
    """Score the region's prediction (made from the state before this outcome), store the interaction,
    and add it to the region when valid.  Returns the state and whether the region should now split."""
    i = state.t
    room = i < state.config.memory_size
    valid = jnp.asarray(outcome.valid, bool) & room & state.regions.leaf[region]
    effect = jnp.where(valid, jnp.asarray(outcome.effect, jnp.float32), 0.0)
    predicted = predict(state, action, region)
    correct = effects.is_correct(predicted, effects.learner_effect(effect), state.params.pos_tol,
                                 state.params.rot_tol) & valid
    z = to_latent(state.latent_map, action)
    fam = state.regions.family[region]
    mem = state.memory
    w = lambda arr, v: arr.at[i].set(v, mode="drop")
    memory = mem.replace(
        actions=w(mem.actions, action), latent=w(mem.latent, z), effect=w(mem.effect, effect),
        valid=w(mem.valid, valid), scored=w(mem.scored, valid), correct=w(mem.correct, correct),
        region=w(mem.region, region), family=w(mem.family, fam),
    )
    peer_states = state.peers
    if mem.error is not None:           # static: a sweep with peers (their competence, and their records)
        error = jnp.where(valid, prediction_error(predicted, effects.learner_effect(effect), units(state)), 0.0)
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
    """(dim, value, admissible) of the best of the 60 candidate cuts of ``region`` (one batched call)."""
    rows, mask, target = region_data(state, region)
    key = jax.random.fold_in(state.key, state.t)
    dims, values = split_candidates(key, state.regions.lo[region], state.regions.hi[region], state.config.n_cuts)
    scores = score_candidates(dims, values, state.memory.latent[rows],
                              fm.design_matrix(state.memory.actions[rows], state.scaler),
                              target, region_weights(state, rows, mask), state.params.pos_tol, state.params.rot_tol,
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
    z = to_latent(state.latent_map, action[None])[0]
    now = assign(state.regions, z, subtree(state.regions, region))
    return jnp.where(state.regions.leaf[region], region, now)
