"""The sweep's state: its types, the host set-up, and the one state constructor.

* ``setup`` (host, once per sweep): the shared test set (world call 0), the bootstrap of every seed
  (calls 1..S: spectral clustering, LDA), then ``learner.init`` for every (seed, grid point, strategy),
  stacked into one batched pytree (run axis first, runs seed-major: run = (seed · points + point) ·
  strategies + strategy).
* ``make_state`` — the one constructor of ``ExperimentState`` at t = n_bootstrap from the set-up's
  results; ``initial_state`` is set-up + constructor, and the checkpoint template is
  ``jax.eval_shape`` of the same constructor (``codec.state_template``).
"""
from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np
from flax import struct

from lppa_jax import learner
from lppa_jax.hand import model as hand_model
from lppa_jax.bootstrap import BootstrapResult, bootstrap
from lppa_jax.driver.config import ExperimentConfig, schedule_sizes
from lppa_jax.driver.worlds import WorldCalls, call_world, hand_key, master_keys, seed_keys
from lppa_jax.protocols import as_world
from lppa_jax.evaluation import TestSet, make_test_set
from lppa_jax.learner import LearnerState
from lppa_jax.outcome import Outcome
from lppa_jax.timing import phase


@struct.dataclass
class StepRecord:
    """Per step and run, recorded before the outcome is told (batched: (R,) per step)."""

    region: jax.Array   # int32 region drawn from
    family: jax.Array   # int32 its family (labels.Family)
    lp: jax.Array       # (2,) float32 mean LP of push / grasp leaves at selection time (labels.Family index)
    valid: jax.Array    # bool outcome validity
    lp_nonzero: jax.Array  # bool some leaf's LP was non-zero at selection (else the choice is a random tie-break)
    lp_chosen: jax.Array   # float32 LP of the region drawn from, at selection (the LP the choice was made on)


@struct.dataclass
class ExperimentState:
    """Everything a sweep changes (R = runs, N = memory rows, T = loop steps, E / P = evaluation points).

    This pytree (keys as key_data) plus the bootstrap results is what a checkpoint holds.
    """

    t: jax.Array                 # () int32 interactions done per run (memory time of the next step)
    learners: LearnerState       # (R, ...) batched learner states
    run_keys: jax.Array          # (R,) ask keys (folded with the memory time t of each interaction)
    records: StepRecord          # (R, T) per-step records (numpy; rows ≥ t − n_bootstrap not yet written)
    test_error: jax.Array        # (R, E) float32 generalisation error, NaN until measured
    test: TestSet                # the shared held-out set (T_test rows)
    test_hand: jax.Array | None  # (T_test, 60, 3) float32 its hand trajectories (None: hand models off)
    hand: jax.Array | None       # (R, N, 60, 3) float16/32 Outcome.hand of every memory row (NaN: invalid)
    hand_params: dict | None     # (R, M, ...) LSTM parameters (hand_model.Params), M = n_hand_slots
    hand_error: jax.Array | None  # (R, P, 2) float32 held-out hand error (m), indexed by labels.Family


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
    hand_error: np.ndarray | None = None  # (R, P, 2) metres, indexed by labels.Family; None: off
    hand_params: dict | None = None       # (R, M, ...) final LSTM parameters
    wall_s: float = 0.0
    loop_s: float = 0.0
    resumed_from: int | None = None       # t of the checkpoint this run continued from
    n_devices: int = 1                    # devices the run axis was sharded over
    phases: dict = dataclasses.field(default_factory=dict)  # wall time per phase (lppa_jax.timing)


# ---------------------------------------------------------------------------------------------------
# set-up (host)

def setup(cfg: ExperimentConfig, world):
    """Test set, bootstrap of every seed, batched initial learner states and per-run ask keys (host).

    Returns (learners, test, boots, run_keys, test_hand (T_test, 60, 3), boot_hand [(N_boot, 60, 3)] per seed).
    """
    world = as_world(world)
    k_world, k_test, _ = master_keys(cfg.seed)
    keys = seed_keys(cfg.seed, cfg.n_seeds)
    captured = {}

    def execute_test(actions):
        captured["outcome"] = call_world(world, k_world, WorldCalls.TEST, actions)
        return captured["outcome"]

    lcfg = cfg.resolved_learner()
    with phase("setup/test set"):
        test = make_test_set(k_test, cfg.n_test, execute_test, lcfg.task)
    test_hand = np.asarray(captured["outcome"].hand, np.float32)
    boots, states, run_keys, boot_hand = [], [], [], []
    for s in range(cfg.n_seeds):
        _, k_learn, k_ask = jax.random.split(keys[s], 3)
        boot, outcome = bootstrap_seed(cfg, world, s)
        boots.append(boot)
        boot_hand.append(np.asarray(outcome.hand, np.float32))
        with phase("setup/learner init"):
            for point in cfg.points:
                for name in cfg.strategies:
                    params = dataclasses.replace(cfg.point_params(point), strategy=lcfg.index(name))
                    states.append(learner.init(k_learn, lcfg, boot, params, cfg.stateful_params(), holdout=test))
                    run_keys.append(k_ask)
    with phase("setup/learner init"):
        batched = jax.block_until_ready(jax.tree.map(lambda *xs: jnp.stack(xs), *states))
    return batched, test, boots, jnp.stack(run_keys), test_hand, boot_hand


def bootstrap_seed(cfg: ExperimentConfig, world, s: int) -> tuple[BootstrapResult, Outcome]:
    """Seed ``s``'s bootstrap exactly as a sweep makes it: ``n_bootstrap`` uniform actions of the learner's
    action space (world call 1 + s), clustered on the host.  Returns (result, the outcome as numpy)."""
    k_world = master_keys(cfg.seed)[0]
    k_actions = jax.random.split(seed_keys(cfg.seed, cfg.n_seeds)[s], 3)[0]
    lcfg = cfg.resolved_learner()
    with phase("setup/bootstrap world"):
        actions = lcfg.task.sample_actions(k_actions, cfg.n_bootstrap)
        outcome = jax.tree.map(np.asarray, call_world(as_world(world), k_world, WorldCalls.of(cfg).bootstrap(s),
                                                      actions))
    with phase("setup/bootstrap clustering"):
        boot = bootstrap(np.asarray(actions), outcome, seed=cfg.seed * 1000 + s, world=lcfg.task)
    return boot, outcome


# ---------------------------------------------------------------------------------------------------
# the one state constructor

def make_state(cfg: ExperimentConfig, learners: LearnerState, run_keys: jax.Array, test: TestSet,
               test_hand: jax.Array | None, boot_hand: jax.Array | None) -> ExperimentState:
    """The whole experiment state at t = n_bootstrap (before any evaluation), from the set-up's results.

    learners (R, …) and run_keys (R,) batched; test_hand (T_test, 60, 3) float32 and boot_hand
    (R, n_bootstrap, 60, 3) in ``cfg.hand_dtype`` (each run's seed's bootstrap trajectories), both None
    with hand models off.  Traceable, and built of jax arrays only, so that ``jax.eval_shape`` gives the
    checkpoint template (and the memory estimate) without allocating anything; the parts the host writes
    between chunks (t, records, errors) become numpy in ``with_host_parts``.
    """
    R, N, n, n_steps = cfg.n_runs, cfg.n_interactions, cfg.n_bootstrap, cfg.n_interactions - cfg.n_bootstrap
    n_eval, n_hand = schedule_sizes(cfg)
    records = StepRecord(region=jnp.zeros((R, n_steps), np.int32), family=jnp.zeros((R, n_steps), np.int32),
                         lp=jnp.zeros((R, n_steps, 2), np.float32), valid=jnp.zeros((R, n_steps), bool),
                         lp_nonzero=jnp.zeros((R, n_steps), bool), lp_chosen=jnp.zeros((R, n_steps), np.float32))
    hand = hand_params = hand_error = None
    if cfg.hand is not None:
        dtype = np.dtype(cfg.hand_dtype)
        hand = jnp.concatenate([jnp.asarray(boot_hand, dtype), jnp.full((R, N - n, 60, 3), np.nan, dtype)], axis=1)
        hand_params = hand_model.init_params(jax.random.fold_in(hand_key(cfg), 2**31 - 1), cfg.hand,
                                             (R, cfg.n_hand_slots))
        hand_error = jnp.full((R, n_hand, 2), np.nan, np.float32)
        test_hand = jnp.asarray(test_hand, jnp.float32)
    return ExperimentState(
        t=jnp.asarray(n, np.int32), learners=learners, run_keys=run_keys, records=records,
        test_error=jnp.full((R, n_eval), np.nan, np.float32), test=test,
        test_hand=None if cfg.hand is None else test_hand, hand=hand, hand_params=hand_params,
        hand_error=hand_error)


def initial_state(cfg: ExperimentConfig, world) -> tuple[ExperimentState, list[BootstrapResult]]:
    """Set-up on the host, then ``make_state``: the experiment state at t = n_bootstrap."""
    learners, test, boots, run_keys, test_hand, boot_hand = setup(cfg, world)
    with phase("setup/state"):
        runs_hand = None
        if cfg.hand is not None:   # each run's seed's bootstrap rows, cast on the host
            runs_hand = np.stack([boot_hand[s] for s in cfg.run_index()[0]]).astype(cfg.hand_dtype)
        state = with_host_parts(jax.block_until_ready(make_state(cfg, learners, run_keys, test, test_hand, runs_hand)))
    return state, boots


def with_host_parts(state: ExperimentState) -> ExperimentState:
    """The state with the parts the host writes between chunks as numpy: t, records, test and hand errors."""
    return state.replace(records=jax.tree.map(np.asarray, state.records), test_error=np.asarray(state.test_error),
                         t=np.asarray(state.t),
                         hand_error=None if state.hand_error is None else np.asarray(state.hand_error))
