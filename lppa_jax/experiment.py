"""The developmental loop driver (thesis §8.2, SPEC §5, §7, §9): seeds × strategies advance together.

    result = run_experiment(ExperimentConfig(...), world)

* ``world`` is either a pure JAX world, ``JaxWorld(fn)`` with ``fn(key, actions (R, 5)) -> Outcome``
  (the toy world), or a host callable ``execute(actions (R, 5) numpy) -> Outcome`` (the robot world: the
  C engine runs on the host; any object with ``__call__``).
* Bootstrapping runs on the host for every seed (spectral clustering, LDA), then ``learner.init`` builds
  one state per (seed, strategy); the states are stacked into one batched pytree (run axis first, runs
  ordered seed-major: run = seed · n_strategies + strategy).
* Pure world: the loop is a ``lax.scan`` over steps, in jitted chunks of ``chunk`` steps.  Host world: a
  Python loop over steps with jitted, vmapped ask / tell halves around the host call.  Both paths consume
  the same keys in the same order, so on the same world they give identical results (tested on the toy
  world through ``toy_world.HostToyWorld``).
* Chunk boundaries are where the generalisation error is evaluated (every ``chunk`` steps), the hand
  LSTMs are retrained and evaluated (``hand_model.retrain_times``), progress is reported and checkpoints
  are written; the boundaries are the union of the first two schedules only, so results never depend on
  the checkpoint interval or on a resume.  Everything that changes lives in one ``ExperimentState``
  pytree (learners, keys, hand buffer and LSTM parameters, records and errors so far), which is what a
  checkpoint holds (``lppa_jax.checkpoint``), together with the bootstrap results.

World calls are numbered: call 0 draws the shared test set, calls 1..S the bootstrap of each seed, call
S + 1 + j the j-th loop step.  A pure world gets ``fold_in(world_key, call)`` as its key.

``batch = K > 1`` groups K consecutive interactions into one loop step: each run proposes K actions from
the same learner state (keys folded with t, t + 1, …, t + K − 1, as K single steps would use), the world
runs all R·K of them in one call, and the K outcomes are told in order, so memory time, hand rows and
records stay per interaction.  An action whose region was split by an earlier outcome of its group is
credited to the leaf of that region's subtree that now contains it.  K = 1 is the one-at-a-time loop,
unchanged.
"""
from __future__ import annotations

import dataclasses
import functools
import time
from typing import Callable

import jax
import jax.numpy as jnp
import numpy as np
from flax import struct

from lppa_jax import hand_model, learner
from lppa_jax.bootstrap import BootstrapResult, bootstrap
from lppa_jax.hand_model import HandModelConfig
from lppa_jax.evaluation import TestSet, make_test_set, test_error
from lppa_jax.learner import LearnerConfig, LearnerParams, LearnerState
from lppa_jax.outcome import Outcome
from lppa_jax.regions import GRASP, PUSH, assign, subtree, to_latent
from lppa_jax.sharding import replicate, run_mesh, shard_runs, to_host, tree_to_host
from lppa_jax.strategies import STRATEGY_NAMES, strategy_id
from lppa_jax.timing import PHASES
from lppa_jax.world.action import sample_actions


@dataclasses.dataclass(frozen=True)
class JaxWorld:
    """A pure JAX world: ``execute(key, actions (R, 5)) -> Outcome`` (batch first)."""

    execute: Callable


HAND_MODELS = ("family", "leaf")


@dataclasses.dataclass(frozen=True)
class ExperimentConfig:
    n_seeds: int = 10
    strategies: tuple[str, ...] = STRATEGY_NAMES
    n_interactions: int = 3000   # total, bootstrap included (thesis: t = 1 … 3000)
    n_bootstrap: int = 500       # §8.1.1
    n_test: int = 1000           # held-out interactions, shared by all runs
    chunk: int = 100             # steps between evaluations / progress / checkpoints
    seed: int = 0
    learner: LearnerConfig = LearnerConfig()
    params: LearnerParams = LearnerParams()
    hand: HandModelConfig | None = HandModelConfig()  # §6.2.2 / §8.3 hand LSTMs; None: off
    hand_models: str = "family"  # "family": one LSTM per family (M = 2); "leaf": one per region slot
    hand_dtype: str = "float16"  # storage of the (R, N, 60, 3) hand-trajectory buffer
    checkpoint_every: int = 0    # write a checkpoint at the first boundary after every N loop steps; 0: off
    # A hyper-parameter grid as one more run axis: each point is ((LearnerParams field, value), ...),
    # applied on top of ``params``; () is the single point ``params``.  Runs = seeds × points × strategies.
    grid: tuple[tuple[tuple[str, float], ...], ...] = ()
    # K interactions per run per loop step, all proposed from one LP snapshot and executed in one world call
    # of R·K actions, then told in order.  1 (the default) is the thesis's exact one-at-a-time loop.
    batch: int = 1

    def validate(self, memory_bytes: int | None = None) -> "ExperimentConfig":
        """The one check of a configuration's values, host-side, before anything is compiled.

        Raises ValueError naming the first bad field as ``field=value`` (the sweep CLI rewrites these
        tokens to its flags: ``n_interactions=…`` → ``--interactions …``).  Sizes have upper bounds from
        what the fixed-shape state needs: memory times and indices are int32, so every count is ≤ 2³¹ − 1;
        ``n_seeds`` ≤ 1000 and ``seed`` keep the bootstrap clustering seeds (seed · 1000 + s) distinct and
        within scikit-learn's 32-bit range.  ``memory_bytes``: also refuse a configuration whose
        ``memory_estimate()`` (the fixed-shape state plus the bootstrap clustering) is larger — the CLI
        passes this machine's physical memory.
        """
        def is_int(v):
            return isinstance(v, (int, np.integer)) and not isinstance(v, bool)

        int32_max = 2**31 - 1
        bounds = [  # (field, low, high, why the upper bound)
            ("n_seeds", 1, 1000, "seed s clusters its bootstrap with seed · 1000 + s: more would reuse the next "
                                 "master seed's"),
            ("n_bootstrap", 10, int32_max, "memory rows are int32"),
            ("n_interactions", 1, int32_max, "memory rows and times are int32"),
            ("n_test", 1, int32_max, "int32 sizes"),
            ("chunk", 1, int32_max, "int32 times"),
            ("seed", 0, (2**32 - 1 - 999) // 1000, "the clustering seed seed · 1000 + s must fit scikit-learn's 32 "
                                                 "bits"),
            ("checkpoint_every", 0, int32_max, "int32 times"),
            ("batch", 1, int32_max, "int32 times"),
        ]
        for name, low, high, why in bounds:
            value = getattr(self, name)
            if not is_int(value):
                raise ValueError(f"{name}={value!r} must be an integer")
            if not low <= value <= high:
                raise ValueError(f"{name}={value} out of range; must be in [{low}, {high}]"
                                 + (f" ({why})" if value > high else ""))
        if self.n_interactions <= self.n_bootstrap:
            raise ValueError(f"n_interactions={self.n_interactions} must exceed n_bootstrap={self.n_bootstrap} "
                             f"(interactions count the bootstrap)")
        names = self.strategies
        if isinstance(names, str) or not isinstance(names, (tuple, list)):
            raise ValueError(f"strategies={names!r} must be a tuple of strategy names")
        if not names:
            raise ValueError(f"strategies=(none) must name at least one of {', '.join(STRATEGY_NAMES)}")
        unknown = [s for s in names if s not in STRATEGY_NAMES]
        if unknown:
            raise ValueError(f"strategies={','.join(map(str, names))}: unknown {', '.join(map(str, unknown))}; "
                             f"choose from {', '.join(STRATEGY_NAMES)}")
        if len(set(names)) != len(names):
            raise ValueError(f"strategies={','.join(names)} has duplicates")
        if self.hand is not None:
            if not isinstance(self.hand, HandModelConfig):
                raise ValueError(f"hand must be a HandModelConfig or None (got {type(self.hand).__name__})")
            for name in ("retrain_interval", "steps", "hidden_size", "batch_size"):
                if getattr(self.hand, name) > int32_max:   # ≥ 1 is HandModelConfig's own check
                    raise ValueError(f"hand.{name}={getattr(self.hand, name)} out of range; must be ≤ {int32_max} "
                                     f"(int32 counters and sizes)")
        if self.hand_models not in HAND_MODELS:
            raise ValueError(f"hand_models={self.hand_models!r} must be one of {', '.join(HAND_MODELS)}")
        if self.hand_dtype not in ("float16", "float32"):
            raise ValueError(f"hand_dtype={self.hand_dtype!r} must be float16 or float32")
        lcfg = self.resolved_learner()
        lcfg.validate()
        if memory_bytes is not None:
            parts = self.memory_estimate()
            need = sum(parts.values())
            if need > memory_bytes:
                def gib(nbytes):
                    x = nbytes / 2**30
                    return f"{x:.2g} GiB" if x < 10 else f"{x:,.0f} GiB"
                top = ", ".join(f"{k} {gib(v)}" for k, v in sorted(parts.items(), key=lambda kv: -kv[1])[:3])
                raise ValueError(
                    f"{self.n_runs} runs (n_seeds={self.n_seeds} × {len(self.points)} grid point(s) × "
                    f"{len(names)} strategies) of n_interactions={self.n_interactions} would need ≈ {gib(need)} "
                    f"of memory for their fixed-shape state ({top}, …), more than this machine's "
                    f"{gib(memory_bytes)}; use fewer seeds, strategies or interactions, or no hand models")
        if self.batch > 1:
            bounds = schedule(self).bounds
            gaps = sorted({b - a for a, b in zip(bounds[:-1], bounds[1:])})
            if any(g % self.batch for g in gaps):
                hand = "" if self.hand is None else f"hand.retrain_interval={self.hand.retrain_interval}, "
                raise ValueError(f"batch={self.batch} must divide every stretch between evaluation and hand-"
                                 f"retraining points (here {', '.join(map(str, gaps))} steps, from chunk={self.chunk}, "
                                 f"{hand}n_interactions={self.n_interactions})")
        self.params.validate(lcfg)
        fields = {f.name for f in dataclasses.fields(LearnerParams)} - {"strategy"}
        for point in self.grid:
            where = "grid point " + ", ".join(f"{name} {value}" for name, value in point)
            for name, _ in point:
                if name not in fields:
                    raise ValueError(f"grid: {name!r} is not a learner parameter; choose from "
                                     f"{', '.join(sorted(fields))}")
            try:
                self.point_params(point).validate(lcfg)
            except ValueError as err:
                raise ValueError(f"{where}: {err}") from None
        return self

    def memory_estimate(self) -> dict[str, int]:
        """Bytes of the fixed-shape state a run of this configuration holds (``state_template``'s arrays,
        by arithmetic on the shapes, so that it is cheap for any size), plus the bootstrap's clustering
        workspace (pairwise distances of one seed's effects).  Keys name the parts."""
        lcfg = self.resolved_learner()
        R, N, n_steps = self.n_runs, self.n_interactions, self.n_interactions - self.n_bootstrap
        slots, C, G = lcfg.max_regions, lcfg.capacity, lcfg.gamma_len
        n_eval = -(-n_steps // self.chunk) + 1                     # schedule(): t0, t0 + chunk, …, t_end
        n_params = len(dataclasses.fields(LearnerParams))
        parts = {
            # Memory: actions 5, latent 2, effect 6 float32; valid, scored, correct bool; region, family int32
            "interaction memory": R * N * (13 * 4 + 3 + 2 * 4),
            # Regions: lo, hi (2,) float32, leaf, used bool, family, parent, born, n_owned, n_sampled int32;
            # members (C,), gamma (G,) int32; n_nodes
            "region buffers": R * (slots * (4 * 4 + 2 + 5 * 4 + 4 * (C + G)) + 4),
            # split log (S = slots // 2: t, parent, dim, family int32, value float32, children (2,) int32, n),
            # latent map, scaler, params, key data, 4 counters; the run keys; t
            "split logs, keys, counters": R * ((slots // 2) * 7 * 4 + 4 + (12 + 2) * 4 + 12 * 4
                                               + 4 * n_params + 8 + 4 * 4 + 8) + 4,
            # StepRecord: region, family int32, lp (2,) float32, valid, lp_nonzero bool
            "records": R * n_steps * (4 + 4 + 8 + 2),
            "test set and errors": self.n_test * (11 * 4 + 1) + R * n_eval * 4,
            # bootstrap.cluster_effects: (n, n, 6) float64 differences and their squares, (n, n) distances,
            # triangle indices and the affinity matrix (one seed at a time)
            "bootstrap clustering": 112 * self.n_bootstrap ** 2,
        }
        if self.hand is not None:
            H, slots_h = self.hand.hidden_size, self.n_hand_slots
            n_hand = len(range(self.n_bootstrap, self.n_interactions + 1, self.hand.retrain_interval))
            n_hand += (self.n_interactions - self.n_bootstrap) % self.hand.retrain_interval != 0
            waypoints = hand_model.N_WAYPOINTS * 3
            lstm = (hand_model.N_FEATURES * 4 * H + H * 4 * H + 4 * H     # cell: input and recurrent kernels, bias
                    + H * H + H + H * hand_model.N_PREDICTED * 3 + hand_model.N_PREDICTED * 3   # MLP head
                    + 3 + 1)                                               # normalisation centre, scale
            parts["hand buffers"] = R * N * waypoints * np.dtype(self.hand_dtype).itemsize + self.n_test * waypoints * 4
            parts["hand models"] = R * slots_h * lstm * 4 + R * n_hand * 2 * 4
        return parts

    def point_params(self, point: tuple[tuple[str, float], ...]) -> LearnerParams:
        return dataclasses.replace(self.params, **dict(point))

    @property
    def points(self) -> tuple[tuple[tuple[str, float], ...], ...]:
        return self.grid or ((),)

    @property
    def n_hand_slots(self) -> int:
        return 2 if self.hand_models == "family" else self.learner.max_regions

    def resolved_learner(self) -> LearnerConfig:
        return dataclasses.replace(self.learner, memory_size=self.n_interactions)

    @property
    def n_runs(self) -> int:
        return self.n_seeds * len(self.points) * len(self.strategies)

    def run_index(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(seed, grid point, strategy id) of every run; runs are ordered seed-major, then point, then
        strategy: run = (seed · points + point) · strategies + strategy."""
        S, G, K = self.n_seeds, len(self.points), len(self.strategies)
        ids = np.asarray([strategy_id(s) for s in self.strategies])
        return np.repeat(np.arange(S), G * K), np.tile(np.repeat(np.arange(G), K), S), np.tile(ids, S * G)


@struct.dataclass
class StepRecord:
    """Per step and run, recorded before the outcome is told (batched: (R,) per step)."""

    region: jax.Array   # int32 region drawn from
    family: jax.Array   # int32 its family
    lp: jax.Array       # (2,) float32 mean LP of push / grasp leaves at selection time
    valid: jax.Array    # bool outcome validity
    lp_nonzero: jax.Array  # bool some leaf's LP was non-zero at selection (else the choice is a random tie-break)


@struct.dataclass
class ExperimentState:
    """Everything a sweep changes (R = runs, N = memory rows, T = loop steps, E / P = evaluation points).

    This pytree (keys as key_data) plus the bootstrap results is what a checkpoint holds.
    """

    t: jax.Array                 # () int32 interactions done per run (memory time of the next step)
    learners: LearnerState       # (R, ...) batched learner states
    run_keys: jax.Array          # (R,) proposal keys
    records: StepRecord          # (R, T) per-step records (numpy; rows ≥ t − n_bootstrap not yet written)
    test_error: jax.Array        # (R, E) float32 generalisation error, NaN until measured
    test: TestSet                # the shared held-out set (T_test rows)
    test_hand: jax.Array | None  # (T_test, 60, 3) float32 its hand trajectories (None: hand models off)
    hand: jax.Array | None       # (R, N, 60, 3) float16/32 Outcome.hand of every memory row (NaN: invalid)
    hand_params: dict | None     # (R, M, ...) LSTM parameters (hand_model.Params), M = n_hand_slots
    hand_error: jax.Array | None  # (R, P, 2) float32 held-out hand error (m), [..., PUSH] / [..., GRASP]


@dataclasses.dataclass(frozen=True)
class Schedule:
    """Host-side timeline (t = interactions done, bootstrap included)."""

    eval_t: tuple[int, ...]        # test-error points: t0, t0 + chunk, …, t_end
    hand_t: tuple[int, ...]        # hand retraining points (empty when off)
    bounds: tuple[int, ...]        # chunk boundaries: eval_t ∪ hand_t (t0 first, t_end last)
    checkpoint_t: tuple[int, ...]  # boundaries at which a checkpoint is written


def schedule(cfg: ExperimentConfig) -> Schedule:
    t0, t_end = cfg.n_bootstrap, cfg.n_interactions
    eval_t = sorted(set(range(t0, t_end, cfg.chunk)) | {t_end})
    hand_t = [] if cfg.hand is None else hand_model.retrain_times(t0, t_end, cfg.hand.retrain_interval).tolist()
    bounds = sorted(set(eval_t) | set(hand_t))
    ckpt = []
    if cfg.checkpoint_every > 0:
        ckpt = [t0] + [b for a, b in zip(bounds[:-1], bounds[1:])
                       if (b - t0) // cfg.checkpoint_every > (a - t0) // cfg.checkpoint_every or b == t_end]
    return Schedule(tuple(eval_t), tuple(int(t) for t in hand_t), tuple(bounds), tuple(ckpt))


@dataclasses.dataclass
class ExperimentResult:
    config: ExperimentConfig
    states: LearnerState            # batched final states (run axis first)
    records: StepRecord             # numpy, (R, T) per field (lp: (R, T, 2)); T = loop steps
    step_t: np.ndarray              # (T,) memory time of each loop step
    eval_t: np.ndarray              # (E,) times at which the test error was measured
    test_error: np.ndarray          # (R, E)
    boots: list[BootstrapResult]    # one per seed
    run_seed: np.ndarray            # (R,)
    run_strategy: np.ndarray        # (R,) strategy ids
    run_point: np.ndarray           # (R,) grid point
    hand_t: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros((0,), np.int64))  # (P,)
    hand_error: np.ndarray | None = None  # (R, P, 2) metres, [..., PUSH] / [..., GRASP]; None: off
    hand_params: dict | None = None       # (R, M, ...) final LSTM parameters
    wall_s: float = 0.0
    loop_s: float = 0.0
    resumed_from: int | None = None       # t of the checkpoint this run continued from
    n_devices: int = 1                    # devices the run axis was sharded over
    phases: dict = dataclasses.field(default_factory=dict)  # wall time per phase (lppa_jax.timing)


# ---------------------------------------------------------------------------------------------------
# keys and setup

def _keys(cfg: ExperimentConfig):
    master = jax.random.key(cfg.seed)
    k_world, k_test, k_seeds = jax.random.split(master, 3)
    seed_keys = jax.random.split(k_seeds, cfg.n_seeds)
    return k_world, k_test, seed_keys


def _call(world, world_key, call: int, actions):
    if isinstance(world, JaxWorld):
        return jax.jit(world.execute)(jax.random.fold_in(world_key, call), jnp.asarray(actions))
    return world(np.asarray(actions))


def world_key(cfg: ExperimentConfig) -> jax.Array:
    """The key a pure world's calls are folded from (and that a host toy world must be built with)."""
    return _keys(cfg)[0]


def setup(cfg: ExperimentConfig, world):
    """Test set, bootstrap of every seed, batched initial states and per-run proposal keys (host).

    Returns (states, test, boots, run_keys, test_hand (T_test, 60, 3), boot_hand [(N_boot, 60, 3)] per seed).
    """
    k_world, k_test, seed_keys = _keys(cfg)
    captured = {}

    def execute_test(actions):
        captured["outcome"] = _call(world, k_world, 0, actions)
        return captured["outcome"]

    lcfg = cfg.resolved_learner()
    with PHASES("setup/test set"):
        test = make_test_set(k_test, cfg.n_test, execute_test, lcfg.world)
    test_hand = np.asarray(captured["outcome"].hand, np.float32)
    boots, states, run_keys, boot_hand = [], [], [], []
    for s in range(cfg.n_seeds):
        _, k_learn, k_propose = jax.random.split(seed_keys[s], 3)
        boot, outcome = bootstrap_seed(cfg, world, s)
        boots.append(boot)
        boot_hand.append(np.asarray(outcome.hand, np.float32))
        with PHASES("setup/learner init"):
            for point in cfg.points:
                for name in cfg.strategies:
                    params = dataclasses.replace(cfg.point_params(point), strategy=strategy_id(name))
                    states.append(learner.init(lcfg, boot, params, k_learn))
                    run_keys.append(k_propose)
    with PHASES("setup/learner init"):
        batched = jax.block_until_ready(jax.tree.map(lambda *xs: jnp.stack(xs), *states))
    return batched, test, boots, jnp.stack(run_keys), test_hand, boot_hand


def bootstrap_seed(cfg: ExperimentConfig, world, s: int) -> tuple[BootstrapResult, Outcome]:
    """Seed ``s``'s bootstrap exactly as a sweep makes it: ``n_bootstrap`` uniform actions of the learner's
    action space (world call 1 + s), clustered on the host.  Returns (result, the outcome as numpy)."""
    k_world, _, seed_keys = _keys(cfg)
    k_actions = jax.random.split(seed_keys[s], 3)[0]
    lcfg = cfg.resolved_learner()
    with PHASES("setup/bootstrap world"):
        actions = sample_actions(k_actions, cfg.n_bootstrap, lcfg.world)
        outcome = jax.tree.map(np.asarray, _call(world, k_world, 1 + s, actions))
    with PHASES("setup/bootstrap clustering"):
        boot = bootstrap(np.asarray(actions), outcome, seed=cfg.seed * 1000 + s, world=lcfg.world)
    return boot, outcome


def _hand_key(cfg: ExperimentConfig) -> jax.Array:
    """Key of the hand-model retraining (independent of the learner's keys): fold_in(·, t) per point."""
    return jax.random.fold_in(jax.random.key(cfg.seed), 0x48414E44)


def initial_state(cfg: ExperimentConfig, world) -> tuple[ExperimentState, list[BootstrapResult]]:
    """Setup on the host, then the whole experiment state at t = n_bootstrap (before any evaluation)."""
    states, test, boots, run_keys, test_hand, boot_hand = setup(cfg, world)
    sch = schedule(cfg)
    with PHASES("setup/state"):
        R, N, n_steps = cfg.n_runs, cfg.n_interactions, cfg.n_interactions - cfg.n_bootstrap
        records = StepRecord(region=np.zeros((R, n_steps), np.int32), family=np.zeros((R, n_steps), np.int32),
                             lp=np.zeros((R, n_steps, 2), np.float32), valid=np.zeros((R, n_steps), bool),
                             lp_nonzero=np.zeros((R, n_steps), bool))
        hand = hand_params = hand_error = None
        if cfg.hand is not None:
            hand = np.full((R, N, 60, 3), np.nan, cfg.hand_dtype)
            for r, s in enumerate(cfg.run_index()[0]):
                hand[r, :cfg.n_bootstrap] = boot_hand[s]
            hand = jnp.asarray(hand)
            hand_params = hand_model.init_params(jax.random.fold_in(_hand_key(cfg), 2**31 - 1), cfg.hand,
                                                 (R, cfg.n_hand_slots))
            hand_error = np.full((R, len(sch.hand_t), 2), np.nan, np.float32)
        state = ExperimentState(
            t=np.asarray(cfg.n_bootstrap, np.int32), learners=states, run_keys=run_keys, records=records,
            test_error=np.full((R, len(sch.eval_t)), np.nan, np.float32), test=test,
            test_hand=None if cfg.hand is None else jnp.asarray(test_hand), hand=hand, hand_params=hand_params,
            hand_error=hand_error)
        state = jax.block_until_ready(state)
    return state, boots


# ---------------------------------------------------------------------------------------------------
# one step, in two halves around the world call

def ask(states: LearnerState, run_keys: jax.Array, t: jax.Array):
    """Batched propose at memory time t: (actions (R, 5), regions (R,), partial record)."""
    keys = jax.vmap(lambda k: jax.random.fold_in(k, t))(run_keys)
    lp = jax.vmap(learner.family_lp)(states)
    nonzero = jnp.any(jax.vmap(learner.region_lp)(states) != 0.0, axis=-1)
    actions, regions = jax.vmap(learner.propose)(states, keys)
    family = jnp.take_along_axis(states.regions.family, regions[:, None], axis=1)[:, 0]
    return actions, regions, StepRecord(region=regions, family=family, lp=lp, valid=jnp.zeros_like(regions, bool),
                                        lp_nonzero=nonzero)


def tell(states: LearnerState, actions: jax.Array, regions: jax.Array, outcome: Outcome) -> LearnerState:
    """Batched observe; the split is computed only when some run needs one (a batch-level cond)."""
    states, need = jax.vmap(learner.record)(states, actions, regions, outcome)
    return jax.lax.cond(jnp.any(need), lambda s: jax.vmap(learner.maybe_split)(s, regions, need), lambda s: s, states)


def ask_group(states: LearnerState, run_keys: jax.Array, t: jax.Array, k: int):
    """``ask`` at memory times t … t + k − 1, all from the same states: run axis first, then the k
    interactions ((R, k, 5), (R, k), records (R, k, …)).  k = 1 is ``ask`` itself."""
    if k == 1:
        return jax.tree.map(lambda x: x[:, None], ask(states, run_keys, t))
    return jax.vmap(lambda tj: ask(states, run_keys, tj), out_axes=1)(t + jnp.arange(k, dtype=jnp.int32))


def _current_leaf(states: LearnerState, actions: jax.Array, regions: jax.Array) -> jax.Array:
    """The proposed region, or where an earlier told outcome split it, the leaf of its subtree that now
    holds the action."""
    def one(state, action, region):
        z = to_latent(state.latent_map, action[None])[0]
        now = assign(state.regions, z, subtree(state.regions, region))
        return jnp.where(state.regions.leaf[region], region, now)
    return jax.vmap(one)(states, actions, regions)


def tell_group(states: LearnerState, hand, t: jax.Array, actions: jax.Array, regions: jax.Array,
               outcome: Outcome):
    """``tell`` + ``_store_hand`` for the k interactions of ``ask_group`` ((R, k, …)), in order."""
    k = regions.shape[1]
    if k == 1:
        first = lambda x: x[:, 0]
        return (tell(states, first(actions), first(regions), jax.tree.map(first, outcome)),
                _store_hand(hand, t, outcome.hand[:, 0]))

    def one(carry, j):
        states, hand = carry
        at = lambda x: x[:, j]
        out = jax.tree.map(at, outcome)
        states = tell(states, at(actions), _current_leaf(states, at(actions), at(regions)), out)
        return (states, _store_hand(hand, t + j, out.hand)), None

    (states, hand), _ = jax.lax.scan(one, (states, hand), jnp.arange(k, dtype=jnp.int32))
    return states, hand


def _flat(tree):
    """(R, k, …) → (R·k, …): one world call for the group (rows run-major)."""
    return jax.tree.map(lambda x: x.reshape((-1,) + x.shape[2:]), tree)


def _grouped(tree, k: int):
    """(R·k, …) → (R, k, …)."""
    return jax.tree.map(lambda x: x.reshape((-1, k) + x.shape[1:]), tree)


def _per_step(recs):
    """Records stacked per group (G, R, k, …) → per interaction (G·k, R, …)."""
    return jax.tree.map(lambda x: np.swapaxes(x, 1, 2).reshape((-1, x.shape[1]) + x.shape[3:]), recs)


def _as_outcome(out) -> Outcome:
    return Outcome(effect=jnp.asarray(out.effect, jnp.float32), hand=jnp.asarray(out.hand, jnp.float32),
                   contact=jnp.asarray(out.contact, bool), contact_time=jnp.asarray(out.contact_time, jnp.int32),
                   valid=jnp.asarray(out.valid, bool), lifted=jnp.asarray(out.lifted, jnp.float32))


def _store_hand(hand: jax.Array | None, t: jax.Array, outcome_hand: jax.Array) -> jax.Array | None:
    """Write every run's hand trajectory of this step into memory row t (same row as ``Memory``)."""
    if hand is None:
        return None
    return hand.at[:, t].set(outcome_hand.astype(hand.dtype), mode="drop")


@functools.lru_cache(maxsize=8)
def make_scan_chunk(world: JaxWorld, n_seeds: int, n_bootstrap: int, k: int = 1):
    """jit(chunk(states, run_keys, world_key, hand, ts) -> (states, hand, records)): lax.scan over the
    group starts ts (every k-th memory time); records (G, R, k, …)."""

    def step(carry, t):
        states, run_keys, wkey, hand = carry
        actions, regions, rec = ask_group(states, run_keys, t, k)
        call = jax.random.fold_in(wkey, 1 + n_seeds + (t - n_bootstrap) // k)
        outcome = _grouped(_as_outcome(world.execute(call, _flat(actions))), k)
        states, hand = tell_group(states, hand, t, actions, regions, outcome)
        return (states, run_keys, wkey, hand), rec.replace(valid=outcome.valid)

    @jax.jit
    def chunk(states, run_keys, wkey, hand, ts):
        (states, _, _, hand), recs = jax.lax.scan(step, (states, run_keys, wkey, hand), ts)
        return states, hand, recs

    return chunk


_ask_jit = jax.jit(ask_group, static_argnums=3)
_tell_store_jit = jax.jit(tell_group)


_eval_jit = jax.jit(jax.vmap(test_error, in_axes=(0, None)))


@functools.partial(jax.jit, static_argnames=("hand_models",))
def hand_inputs(states: LearnerState, test: TestSet, test_hand: jax.Array, hand_models: str):
    """(owned (R, M, N), test_slot (R, T), test_family (R, T), test_mask (T,)) for ``retrain_and_evaluate``.

    A test point is routed through each run's regions as for the generalisation error (``regions.assign``
    of its latent image); its family is that leaf's family; it is predicted by that leaf's LSTM
    (``"leaf"``) or by its family's LSTM (``"family"``).  Per family, a model owns every valid memory row
    drawn from (or clustered into) a region of its family; per leaf, the leaf's members (``owned_mask``).
    """
    def one(state):
        leaf = jax.vmap(lambda z: assign(state.regions, z))(to_latent(state.latent_map, test.actions))
        family = state.regions.family[leaf]
        if hand_models == "family":
            owned = state.memory.valid[None, :] & (state.memory.family[None, :] == jnp.arange(2)[:, None])
            slot = jnp.clip(family, 0, 1)
        else:
            owned = hand_model.owned_mask(state.regions.members, state.memory.valid, state.regions.leaf)
            slot = leaf
        return owned, slot, family

    owned, slot, family = jax.vmap(one)(states)
    mask = test.valid & jnp.all(jnp.isfinite(test_hand), axis=(-2, -1))
    return owned, slot, family, mask


def retrain_hand(cfg: ExperimentConfig, state: ExperimentState, t: int,
                 whole: Callable = lambda x: x) -> tuple[dict, np.ndarray]:
    """One retraining point: all runs × model slots in one vmapped ``hand_model.retrain_and_evaluate``."""
    owned, slot, family, mask = hand_inputs(state.learners, state.test, state.test_hand, cfg.hand_models)
    params, err = hand_model.retrain_and_evaluate(
        state.hand_params, whole(jax.random.fold_in(_hand_key(cfg), t)), state.hand, owned, state.test_hand, slot,
        family, mask, cfg.hand)
    return params, to_host(err).astype(np.float32)


# ---------------------------------------------------------------------------------------------------
# checkpoints: the state as plain arrays (keys as key_data) + the bootstrap results

_BOOT_ARRAYS = tuple(f.name for f in dataclasses.fields(BootstrapResult)
                     if f.name not in ("cluster_sizes", "degenerate", "note"))


def _saveable(state: ExperimentState) -> ExperimentState:
    kd = jax.random.key_data
    return state.replace(learners=state.learners.replace(key=kd(state.learners.key)), run_keys=kd(state.run_keys))


def _from_saveable(state: ExperimentState) -> ExperimentState:
    wrap = lambda x: jax.random.wrap_key_data(jnp.asarray(x))
    state = jax.tree.map(jnp.asarray, state)
    rec = jax.tree.map(np.asarray, state.records)
    return state.replace(learners=state.learners.replace(key=wrap(state.learners.key)), run_keys=wrap(state.run_keys),
                         records=rec, test_error=np.asarray(state.test_error), t=np.asarray(state.t),
                         hand_error=None if state.hand_error is None else np.asarray(state.hand_error))


def _config_digest(cfg: ExperimentConfig) -> str:
    import hashlib
    return hashlib.sha256(repr(dataclasses.replace(cfg, checkpoint_every=0)).encode()).hexdigest()[:16]


def state_template(cfg: ExperimentConfig) -> ExperimentState:
    """Shapes / dtypes / tree structure of the saveable state, without running any world (host, cheap)."""
    lcfg = cfg.resolved_learner()
    n, R = cfg.n_bootstrap, cfg.n_runs
    dummy = BootstrapResult(
        actions=np.zeros((n, 5), np.float32), effects=np.zeros((n, 6), np.float32), valid=np.ones(n, bool),
        feature_mean=np.zeros(6, np.float32), feature_std=np.ones(6, np.float32),
        matrix=np.zeros((6, 2), np.float32), offset=np.zeros(2, np.float32), labels=np.full(n, -1, np.int32),
        region_family=np.asarray([GRASP, PUSH], np.int32), lo=np.zeros((2, 2), np.float32),
        hi=np.ones((2, 2), np.float32), categories=np.zeros(n, np.int32), cluster_sizes={})
    one = learner.init(lcfg, dummy, cfg.params, jax.random.key(0))
    one = one.replace(key=jax.random.key_data(one.key))
    batch = lambda tree: jax.tree.map(lambda x: jax.ShapeDtypeStruct((R,) + np.shape(x), np.asarray(x).dtype), tree)
    sds = jax.ShapeDtypeStruct
    sch = schedule(cfg)
    n_steps = cfg.n_interactions - n
    hand = cfg.hand is not None
    return ExperimentState(
        t=sds((), np.int32), learners=batch(one), run_keys=sds((R, 2), np.uint32),
        records=StepRecord(region=sds((R, n_steps), np.int32), family=sds((R, n_steps), np.int32),
                           lp=sds((R, n_steps, 2), np.float32), valid=sds((R, n_steps), bool),
                           lp_nonzero=sds((R, n_steps), bool)),
        test_error=sds((R, len(sch.eval_t)), np.float32),
        test=TestSet(actions=sds((cfg.n_test, 5), np.float32), effect=sds((cfg.n_test, 6), np.float32),
                     valid=sds((cfg.n_test,), bool)),
        test_hand=sds((cfg.n_test, 60, 3), np.float32) if hand else None,
        hand=sds((R, cfg.n_interactions, 60, 3), np.dtype(cfg.hand_dtype)) if hand else None,
        hand_params=jax.eval_shape(lambda k: hand_model.init_params(k, cfg.hand, (R, cfg.n_hand_slots)),
                                   jax.random.key(0)) if hand else None,
        hand_error=sds((R, len(sch.hand_t), 2), np.float32) if hand else None,
    )


def save_checkpoint(store, cfg: ExperimentConfig, state: ExperimentState, boots: list[BootstrapResult]) -> None:
    from lppa_jax import checkpoint
    arrays = {"state": checkpoint.flatten(_saveable(state)),
              "boot": {str(s): {f: np.asarray(getattr(b, f)) for f in _BOOT_ARRAYS} for s, b in enumerate(boots)}}
    meta = {"t": int(state.t), "config": _config_digest(cfg),
            "boot": [{"cluster_sizes": {k: int(v) for k, v in b.cluster_sizes.items()},
                      "degenerate": bool(b.degenerate), "note": b.note} for b in boots]}
    store.save(int(state.t), arrays, meta)


def load_checkpoint(store, cfg: ExperimentConfig, report: Callable[[str], None] = print):
    """(state, boots) of the newest usable checkpoint; ``checkpoint.NoCheckpointError`` if none."""
    from lppa_jax import checkpoint
    template = state_template(cfg)

    def decode(arrays, meta):
        if meta.get("config") != _config_digest(cfg):
            raise ValueError("written by a different configuration")
        state = checkpoint.unflatten(template, arrays["state"])
        boots = []
        for s, m in enumerate(meta["boot"]):
            fields = {f: np.asarray(arrays["boot"][str(s)][f]) for f in _BOOT_ARRAYS}
            boots.append(BootstrapResult(**fields, cluster_sizes=m["cluster_sizes"], degenerate=m["degenerate"],
                                         note=m["note"]))
        if len(boots) != cfg.n_seeds:
            raise ValueError(f"has {len(boots)} bootstrap results, the configuration {cfg.n_seeds} seeds")
        return _from_saveable(state), boots

    decoded = {}
    store.restore_latest(report=report, check=lambda a, m: decoded.update(out=decode(a, m)))
    return decoded["out"]


# ---------------------------------------------------------------------------------------------------
# the driver

def _gathered(tree):
    """Every leaf as numpy on this host (gathered across processes); typed PRNG keys stay keys."""
    def one(x):
        if isinstance(x, jax.Array) and jax.dtypes.issubdtype(x.dtype, jax.dtypes.prng_key):
            return jax.random.wrap_key_data(to_host(jax.random.key_data(x)))
        return to_host(x)
    return jax.tree.map(one, tree)


def _host_call(world, actions, mesh, n_runs: int) -> Outcome:
    """A host world on every run's k actions (R, k, 5), gathered to this host and run as one call of R·k;
    the outcome (R, k, …) placed like the runs."""
    a = to_host(actions)
    out = _grouped(_as_outcome(world(a.reshape(-1, a.shape[-1]))), a.shape[1])
    return out if mesh is None else shard_runs(jax.tree.map(np.asarray, out), mesh, n_runs)


def run_experiment(cfg: ExperimentConfig, world, progress: Callable[[int], None] | None = None,
                   checkpoint_dir: str | None = None, resume: bool = False,
                   report: Callable[[str], None] = print, devices=None) -> ExperimentResult:
    """Bootstrap + developmental loop for all seeds × strategies; ``progress(steps_done)`` at chunk ends.

    ``devices``: the devices the run axis is sharded over (default: all visible; ``lppa_jax.sharding``);
    the results do not depend on how many.

    ``checkpoint_dir``: where checkpoints go (every ``cfg.checkpoint_every`` steps, at chunk boundaries,
    keeping the last 2).  ``resume``: continue from the newest usable checkpoint there (the result is
    identical to an uninterrupted run).  A host world with a ``calls`` counter (``toy_world.HostToyWorld``)
    is moved to the call index of the resumed step.
    """
    cfg.validate()
    start = time.perf_counter()
    PHASES.reset()
    sch = schedule(cfg)
    store = None
    if checkpoint_dir is not None and (cfg.checkpoint_every > 0 or resume):
        from lppa_jax.checkpoint import CheckpointStore
        store = CheckpointStore(checkpoint_dir, keep=2)
    resumed_from = None
    if resume:
        if store is None:
            raise ValueError("resume needs a checkpoint directory")
        state, boots = load_checkpoint(store, cfg, report)
        resumed_from = int(state.t)
        if hasattr(world, "calls"):
            world.calls = 1 + cfg.n_seeds + (resumed_from - cfg.n_bootstrap) // cfg.batch
    else:
        state, boots = initial_state(cfg, world)
    mesh = run_mesh(cfg.n_runs, devices)
    R = cfg.n_runs

    def split(tree):   # per-run jit inputs: the run axis sharded (identity on one device)
        return shard_runs(tree, mesh, R)

    def whole(tree):   # jit inputs shared by all runs: replicated
        return replicate(tree, mesh)

    state = state.replace(learners=split(state.learners), run_keys=split(state.run_keys), hand=split(state.hand),
                          hand_params=split(state.hand_params), test=whole(state.test),
                          test_hand=whole(state.test_hand))
    wkey = whole(world_key(cfg))
    t0, t_end = cfg.n_bootstrap, cfg.n_interactions
    k = cfg.batch
    chunk_fn = make_scan_chunk(world, cfg.n_seeds, cfg.n_bootstrap, k) if isinstance(world, JaxWorld) else None
    eval_index = {t: i for i, t in enumerate(sch.eval_t)}
    hand_index = {t: i for i, t in enumerate(sch.hand_t)}
    ckpt_t = set(sch.checkpoint_t)
    loop_start = time.perf_counter()

    def at_boundary(state: ExperimentState, t: int) -> ExperimentState:
        if t in eval_index:
            with PHASES("boundary/test error"):
                err = state.test_error.copy()
                err[:, eval_index[t]] = to_host(_eval_jit(state.learners, state.test))
                state = state.replace(test_error=err)
        if t in hand_index:
            with PHASES("boundary/hand models"):
                params, err = retrain_hand(cfg, state, t, whole)
                hand_error = state.hand_error.copy()
                hand_error[:, hand_index[t]] = err
                state = state.replace(hand_params=params, hand_error=hand_error)
        if store is not None and t in ckpt_t and cfg.checkpoint_every > 0:
            with PHASES("boundary/checkpoint"):
                save_checkpoint(store, cfg, state, boots)
        return state

    if resumed_from is None:
        state = at_boundary(state, t0)
    t = int(state.t)
    if progress is not None:
        progress(t - t0)
    bounds = [b for b in sch.bounds if b > t]
    for t_next in bounds:
        learners, hand = state.learners, state.hand
        if chunk_fn is not None:
            with PHASES("loop/scan chunk"):
                learners, hand, rec = chunk_fn(learners, state.run_keys, wkey, hand,
                                               whole(np.arange(t, t_next, k, dtype=np.int32)))
                rec = _per_step(tree_to_host(rec))                        # (steps, R, ...)
        else:
            chunk_recs = []
            for step_t in range(t, t_next, k):
                # Each phase waits for its device work, where the next one would wait anyway (timing.py).
                with PHASES("loop/ask"):
                    t_arr = whole(np.asarray(step_t, np.int32))
                    actions, regions, rec = jax.block_until_ready(_ask_jit(learners, state.run_keys, t_arr, k))
                with PHASES("loop/world"):
                    outcome = jax.block_until_ready(_host_call(world, actions, mesh, R))
                with PHASES("loop/tell"):
                    learners, hand = jax.block_until_ready(
                        _tell_store_jit(learners, hand, t_arr, actions, regions, outcome))
                with PHASES("loop/records"):
                    chunk_recs.append(tree_to_host(rec.replace(valid=outcome.valid)))
            rec = _per_step(jax.tree.map(lambda *xs: np.stack(xs), *chunk_recs))
        records = jax.tree.map(np.copy, state.records)
        for full, part in zip(jax.tree.leaves(records), jax.tree.leaves(rec)):
            full[:, t - t0:t_next - t0] = np.swapaxes(part, 0, 1)
        state = state.replace(learners=learners, hand=hand, records=records, t=np.asarray(t_next, np.int32))
        t = t_next
        state = at_boundary(state, t)
        if progress is not None:
            progress(t - t0)
    jax.block_until_ready(state.learners)
    if store is not None:
        store.close()
    end = time.perf_counter()
    run_seed, run_point, run_strategy = cfg.run_index()
    return ExperimentResult(
        config=cfg, states=_gathered(state.learners), records=state.records,
        step_t=np.arange(t0, t_end), eval_t=np.asarray(sch.eval_t), test_error=state.test_error, boots=boots,
        run_seed=run_seed, run_strategy=run_strategy, run_point=run_point,
        hand_t=np.asarray(sch.hand_t, np.int64), hand_error=state.hand_error,
        hand_params=None if state.hand_params is None else _gathered(state.hand_params),
        wall_s=end - start, loop_s=end - loop_start, resumed_from=resumed_from,
        n_devices=1 if mesh is None else int(mesh.devices.size), phases=PHASES.table(),
    )


# ---------------------------------------------------------------------------------------------------
# summaries (SPEC §10): lppa_jax.summary, re-exported here for the driver's callers

from lppa_jax.summary import run_arrays, summarize  # noqa: E402,F401
