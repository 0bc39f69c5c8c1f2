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
* Chunk boundaries are where the generalisation error is evaluated, progress is reported, and (later)
  checkpoints are written; the batched state is a single pytree.

World calls are numbered: call 0 draws the shared test set, calls 1..S the bootstrap of each seed, call
S + 1 + j the j-th loop step.  A pure world gets ``fold_in(world_key, call)`` as its key.
"""
from __future__ import annotations

import dataclasses
import time
from typing import Callable

import jax
import jax.numpy as jnp
import numpy as np
from flax import struct

from lppa_jax import learner
from lppa_jax.bootstrap import BootstrapResult, bootstrap
from lppa_jax.evaluation import TestSet, make_test_set, test_error
from lppa_jax.learner import LearnerConfig, LearnerParams, LearnerState
from lppa_jax.outcome import Outcome
from lppa_jax.regions import FAMILY_NAMES
from lppa_jax.strategies import STRATEGY_NAMES, strategy_id
from lppa_jax.world.action import sample_actions


@dataclasses.dataclass(frozen=True)
class JaxWorld:
    """A pure JAX world: ``execute(key, actions (R, 5)) -> Outcome`` (batch first)."""

    execute: Callable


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

    def validate(self) -> "ExperimentConfig":
        if self.n_seeds < 1:
            raise ValueError(f"--seeds must be ≥ 1 (got {self.n_seeds})")
        if not self.strategies:
            raise ValueError("--strategies must name at least one strategy")
        for s in self.strategies:
            strategy_id(s)
        if len(set(self.strategies)) != len(self.strategies):
            raise ValueError(f"--strategies has duplicates: {','.join(self.strategies)}")
        if self.n_bootstrap < 10:
            raise ValueError(f"--bootstrap must be ≥ 10 (got {self.n_bootstrap})")
        if self.n_interactions <= self.n_bootstrap:
            raise ValueError(f"--interactions ({self.n_interactions}) must exceed --bootstrap ({self.n_bootstrap})")
        if self.n_test < 1 or self.chunk < 1:
            raise ValueError("n_test and chunk must be ≥ 1")
        self.resolved_learner().validate()
        self.params.validate(self.resolved_learner())
        return self

    def resolved_learner(self) -> LearnerConfig:
        return dataclasses.replace(self.learner, memory_size=self.n_interactions)

    @property
    def n_runs(self) -> int:
        return self.n_seeds * len(self.strategies)


@struct.dataclass
class StepRecord:
    """Per step and run, recorded before the outcome is told (batched: (R,) per step)."""

    region: jax.Array   # int32 region drawn from
    family: jax.Array   # int32 its family
    lp: jax.Array       # (2,) float32 mean LP of push / grasp leaves at selection time
    valid: jax.Array    # bool outcome validity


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
    wall_s: float = 0.0
    loop_s: float = 0.0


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


def setup(cfg: ExperimentConfig, world) -> tuple[LearnerState, TestSet, list[BootstrapResult], jax.Array]:
    """Test set, bootstrap of every seed, batched initial states and per-run proposal keys (host)."""
    k_world, k_test, seed_keys = _keys(cfg)
    test = make_test_set(k_test, cfg.n_test, lambda a: _call(world, k_world, 0, a))
    lcfg = cfg.resolved_learner()
    boots, states, run_keys = [], [], []
    for s in range(cfg.n_seeds):
        k_actions, k_learn, k_propose = jax.random.split(seed_keys[s], 3)
        actions = sample_actions(k_actions, cfg.n_bootstrap, lcfg.world)
        outcome = _call(world, k_world, 1 + s, actions)
        boot = bootstrap(np.asarray(actions), jax.tree.map(np.asarray, outcome), seed=cfg.seed * 1000 + s)
        boots.append(boot)
        for name in cfg.strategies:
            params = dataclasses.replace(cfg.params, strategy=strategy_id(name))
            states.append(learner.init(lcfg, boot, params, k_learn))
            run_keys.append(k_propose)
    batched = jax.tree.map(lambda *xs: jnp.stack(xs), *states)
    return batched, test, boots, jnp.stack(run_keys)


# ---------------------------------------------------------------------------------------------------
# one step, in two halves around the world call

def ask(states: LearnerState, run_keys: jax.Array, t: jax.Array):
    """Batched propose at memory time t: (actions (R, 5), regions (R,), partial record)."""
    keys = jax.vmap(lambda k: jax.random.fold_in(k, t))(run_keys)
    lp = jax.vmap(learner.family_lp)(states)
    actions, regions = jax.vmap(learner.propose)(states, keys)
    family = jnp.take_along_axis(states.regions.family, regions[:, None], axis=1)[:, 0]
    return actions, regions, StepRecord(region=regions, family=family, lp=lp, valid=jnp.zeros_like(regions, bool))


def tell(states: LearnerState, actions: jax.Array, regions: jax.Array, outcome: Outcome) -> LearnerState:
    """Batched observe; the split is computed only when some run needs one (a batch-level cond)."""
    states, need = jax.vmap(learner.record)(states, actions, regions, outcome)
    return jax.lax.cond(jnp.any(need), lambda s: jax.vmap(learner.maybe_split)(s, regions, need), lambda s: s, states)


def _as_outcome(out) -> Outcome:
    return Outcome(effect=jnp.asarray(out.effect, jnp.float32), hand=jnp.asarray(out.hand, jnp.float32),
                   contact=jnp.asarray(out.contact, bool), contact_time=jnp.asarray(out.contact_time, jnp.int32),
                   valid=jnp.asarray(out.valid, bool), lifted=jnp.asarray(out.lifted, jnp.float32))


def make_scan_chunk(world: JaxWorld, n_seeds: int, n_bootstrap: int):
    """jit(chunk(states, run_keys, world_key, ts) -> (states, records)): lax.scan over the steps ts."""

    def step(carry, t):
        states, run_keys, wkey = carry
        actions, regions, rec = ask(states, run_keys, t)
        outcome = _as_outcome(world.execute(jax.random.fold_in(wkey, 1 + n_seeds + (t - n_bootstrap)), actions))
        states = tell(states, actions, regions, outcome)
        return (states, run_keys, wkey), rec.replace(valid=outcome.valid)

    @jax.jit
    def chunk(states, run_keys, wkey, ts):
        (states, _, _), recs = jax.lax.scan(step, (states, run_keys, wkey), ts)
        return states, recs

    return chunk


_ask_jit = jax.jit(ask)
_tell_jit = jax.jit(tell)
_eval_jit = jax.jit(jax.vmap(test_error, in_axes=(0, None)))


def run_experiment(cfg: ExperimentConfig, world, progress: Callable[[int], None] | None = None) -> ExperimentResult:
    """Bootstrap + developmental loop for all seeds × strategies; ``progress(steps_done)`` at chunk ends."""
    cfg.validate()
    start = time.perf_counter()
    states, test, boots, run_keys = setup(cfg, world)
    wkey = world_key(cfg)
    t0, t_end = cfg.n_bootstrap, cfg.n_interactions
    eval_t, errors, recs = [t0], [np.asarray(_eval_jit(states, test))], []
    loop_start = time.perf_counter()
    chunk_fn = make_scan_chunk(world, cfg.n_seeds, cfg.n_bootstrap) if isinstance(world, JaxWorld) else None
    t = t0
    while t < t_end:
        t_next = min(t + cfg.chunk, t_end)
        if chunk_fn is not None:
            states, rec = chunk_fn(states, run_keys, wkey, jnp.arange(t, t_next, dtype=jnp.int32))
            recs.append(jax.tree.map(np.asarray, rec))
        else:
            chunk_recs = []
            for step_t in range(t, t_next):
                actions, regions, rec = _ask_jit(states, run_keys, jnp.asarray(step_t, jnp.int32))
                outcome = _as_outcome(world(np.asarray(actions)))
                states = _tell_jit(states, actions, regions, outcome)
                chunk_recs.append(jax.tree.map(np.asarray, rec.replace(valid=outcome.valid)))
            recs.append(jax.tree.map(lambda *xs: np.stack(xs), *chunk_recs))
        t = t_next
        eval_t.append(t)
        errors.append(np.asarray(_eval_jit(states, test)))
        if progress is not None:
            progress(t - t0)
    jax.block_until_ready(states)
    end = time.perf_counter()
    records = jax.tree.map(lambda *xs: np.swapaxes(np.concatenate(xs, 0), 0, 1), *recs)  # (R, T, ...)
    n_k = len(cfg.strategies)
    return ExperimentResult(
        config=cfg, states=states, records=records, step_t=np.arange(t0, t_end), eval_t=np.asarray(eval_t),
        test_error=np.stack(errors, axis=1), boots=boots,
        run_seed=np.repeat(np.arange(cfg.n_seeds), n_k),
        run_strategy=np.tile(np.asarray([strategy_id(s) for s in cfg.strategies]), cfg.n_seeds),
        wall_s=end - start, loop_s=end - loop_start,
    )


# ---------------------------------------------------------------------------------------------------
# summaries (SPEC §10)

def _windows(values: np.ndarray, width: int) -> tuple[np.ndarray, np.ndarray]:
    """(index of window ends, window means) along the last-but-trailing time axis (axis 1)."""
    T = values.shape[1]
    ends = np.arange(width, T + width, width).clip(max=T)
    starts = np.concatenate([[0], ends[:-1]])
    means = np.stack([values[:, a:b].mean(axis=1) for a, b in zip(starts, ends)], axis=1)
    return ends, means


def summarize(result: ExperimentResult) -> dict:
    cfg = result.config
    fr = [b.fractions for b in result.boots]
    boot = {k: float(np.mean([f[k] for f in fr])) for k in fr[0]}
    boot["cluster_sizes"] = {
        "grasp": [b.cluster_sizes["grasp"] for b in result.boots],
        "push": [b.cluster_sizes["push"] for b in result.boots],
        "grasp_mean": float(np.mean([b.cluster_sizes["grasp"] for b in result.boots])),
        "push_mean": float(np.mean([b.cluster_sizes["push"] for b in result.boots])),
    }
    boot["notes"] = [b.note for b in result.boots]
    out = {"bootstrap": boot, "strategies": {}}
    rec = result.records
    for name in cfg.strategies:
        rows = np.flatnonzero(result.run_strategy == strategy_id(name))
        err = result.test_error[rows]
        ends, grasp_share = _windows((rec.family[rows] == 1).astype(float), cfg.chunk)
        _, push_share = _windows((rec.family[rows] == 0).astype(float), cfg.chunk)
        _, lp_push = _windows(rec.lp[rows, :, 0], cfg.chunk)
        _, lp_grasp = _windows(rec.lp[rows, :, 1], cfg.chunk)
        t_win = (result.step_t[0] + ends).tolist()
        splits = []
        for r in rows:
            log = jax.tree.map(lambda x: np.asarray(x[r]), result.states.splits)
            splits.append([{"t": int(log.t[i]) + 1, "family": FAMILY_NAMES[int(log.family[i])], "dim": int(log.dim[i]),
                            "value": float(log.value[i]), "parent": int(log.parent[i])} for i in range(int(log.n))])
        out["strategies"][name] = {
            "test_error": {"t": result.eval_t.tolist(), "mean": err.mean(0).tolist(), "std": err.std(0).tolist(),
                           "per_seed": err.tolist()},
            "family_share": {"t": t_win, "grasp": grasp_share.mean(0).tolist(), "push": push_share.mean(0).tolist(),
                             "grasp_std": grasp_share.std(0).tolist(), "push_std": push_share.std(0).tolist()},
            "lp": {"t": t_win, "grasp": lp_grasp.mean(0).tolist(), "push": lp_push.mean(0).tolist(),
                   "grasp_std": lp_grasp.std(0).tolist(), "push_std": lp_push.std(0).tolist()},
            "splits": splits,
            "hand_error": {"t": [], "grasp": [], "push": [], "per_seed_grasp": [], "per_seed_push": []},
            "counts": {"invalid": np.asarray(result.states.n_invalid)[rows].tolist(),
                       "fallback": np.asarray(result.states.n_fallback)[rows].tolist(),
                       "leaves": np.asarray(result.states.regions.leaf)[rows].sum(-1).tolist()},
        }
    return out


def run_arrays(result: ExperimentResult) -> dict[str, np.ndarray]:
    """Every per-run array the figures need (runs.npz; documented in docs/design/learner.md)."""
    s = jax.tree.map(np.asarray, result.states.replace(key=jax.random.key_data(result.states.key)))
    r = result.records
    return {
        "strategy_names": np.asarray(result.config.strategies),
        "run_seed": result.run_seed, "run_strategy": result.run_strategy,
        "eval_t": result.eval_t, "test_error": result.test_error,
        "step_t": result.step_t, "step_region": r.region, "step_family": r.family, "step_lp": r.lp,
        "step_valid": r.valid,
        "memory_actions": s.memory.actions, "memory_latent": s.memory.latent, "memory_effect": s.memory.effect,
        "memory_valid": s.memory.valid, "memory_scored": s.memory.scored, "memory_correct": s.memory.correct,
        "memory_region": s.memory.region, "memory_family": s.memory.family,
        "region_lo": s.regions.lo, "region_hi": s.regions.hi, "region_leaf": s.regions.leaf,
        "region_used": s.regions.used, "region_family": s.regions.family, "region_parent": s.regions.parent,
        "region_born": s.regions.born, "region_n_owned": s.regions.n_owned,
        "split_t": s.splits.t, "split_parent": s.splits.parent, "split_dim": s.splits.dim,
        "split_value": s.splits.value, "split_family": s.splits.family, "split_children": s.splits.children,
        "split_n": s.splits.n,
        "latent_matrix": s.latent_map.matrix, "latent_offset": s.latent_map.offset,
        "feature_mean": s.scaler.mean, "feature_std": s.scaler.std,
        "n_invalid": s.n_invalid, "n_fallback": s.n_fallback,
        "bootstrap_labels": np.stack([b.labels for b in result.boots]),
        "bootstrap_categories": np.stack([b.categories for b in result.boots]),
    }
