"""``run_experiment``: bootstrap + developmental loop for all runs, in chunks between boundaries.

    result = run_experiment(ExperimentConfig(...), world)

Two drivers around the one ``step.step``, chosen by the kind of world (``worlds``):

* pure (``JaxWorld``): each chunk is one jitted ``lax.scan`` of the step (``step.make_scan_chunk``);
* host (``HostWorld`` or a plain callable): a Python loop over steps, the step's ask and tell halves
  jitted and vmapped, the world called on the host with the step's call index.

Both consume the same keys in the same order, so on the same world they give identical results (tested on
the toy world through ``worlds.toy.host_world``).  Chunk boundaries (``config.schedule``) are where the
generalisation error is evaluated, the hand LSTMs are retrained and evaluated, progress is reported and
checkpoints are written, in that order; a resume continues at a boundary with the same numbers as an
uninterrupted run.
"""
from __future__ import annotations

import dataclasses
import time
from typing import Callable

import jax
import numpy as np

from lppa_jax.driver import step as steps
from lppa_jax.driver.boundary import retrain_hand, test_errors
from lppa_jax.driver.codec import load_checkpoint, save_checkpoint
from lppa_jax.driver.config import ExperimentConfig, schedule
from lppa_jax.driver.state import ExperimentResult, ExperimentState, initial_state
from lppa_jax.driver.worlds import WorldCalls, world_key
from lppa_jax.protocols import JaxWorld, as_world, typed_outcome
from lppa_jax.outcome import Outcome
from lppa_jax.sharding import replicate, run_mesh, shard_runs, to_host, tree_to_host
from lppa_jax.timing import Phases, phase, recording


def _gathered(tree):
    """Every leaf as numpy on this host (gathered across processes); typed PRNG keys stay keys."""
    def one(x):
        if isinstance(x, jax.Array) and jax.dtypes.issubdtype(x.dtype, jax.dtypes.prng_key):
            return jax.random.wrap_key_data(to_host(jax.random.key_data(x)))
        return to_host(x)
    return jax.tree.map(one, tree)


def _per_step(recs):
    """Records stacked per group (G, R, k, …) → per interaction (G·k, R, …)."""
    return jax.tree.map(lambda x: np.swapaxes(x, 1, 2).reshape((-1, x.shape[1]) + x.shape[3:]), recs)


def _host_call(world, call: int, actions, mesh, n_runs: int) -> Outcome:
    """A host world on every run's k actions (R, k, 5), gathered to this host and run as one call of R·k;
    the outcome (R, k, …) placed like the runs."""
    a = to_host(actions)
    out = steps.grouped(typed_outcome(world.execute(call, a.reshape(-1, a.shape[-1]))), a.shape[1])
    return out if mesh is None else shard_runs(jax.tree.map(np.asarray, out), mesh, n_runs)


def _host_chunk(world, calls: WorldCalls, learners, hand, run_keys, t: int, t_next: int, mesh, n_runs: int,
                whole: Callable):
    """The host driver over [t, t_next): ``step`` with jitted halves, each phase timed (and waited for,
    where the next phase would wait anyway: timing.py).  Records (steps, R, …) numpy."""
    def ask(states, run_keys, t, k):
        with phase("loop/ask"):
            return jax.block_until_ready(steps.ask_jit(states, run_keys, whole(np.asarray(t, np.int32)), k))

    def execute(call, actions):
        with phase("loop/world"):
            return jax.block_until_ready(_host_call(world, call, actions, mesh, n_runs))

    def tell(states, hand, t, actions, regions, outcome):
        with phase("loop/tell"):
            return jax.block_until_ready(
                steps.tell_jit(states, hand, whole(np.asarray(t, np.int32)), actions, regions, outcome))

    records = []
    for step_t in range(t, t_next, calls.batch):
        learners, hand, record = steps.step(learners, hand, run_keys, step_t, calls, execute, ask, tell)
        with phase("loop/records"):
            records.append(tree_to_host(record))
    return learners, hand, _per_step(jax.tree.map(lambda *xs: np.stack(xs), *records))


def run_experiment(cfg: ExperimentConfig, world, progress: Callable[[int], None] | None = None,
                   checkpoint_dir: str | None = None, resume: bool = False,
                   report: Callable[[str], None] = print, devices=None) -> ExperimentResult:
    """Bootstrap + developmental loop for all seeds × strategies; ``progress(steps_done)`` at chunk ends.

    ``world``: a ``JaxWorld``, a ``HostWorld`` or a plain callable ``world(actions)`` (``worlds``).
    ``devices``: the devices the run axis is sharded over (default: all visible; ``lppa_jax.sharding``);
    the results do not depend on how many.

    ``checkpoint_dir``: where checkpoints go (every ``cfg.checkpoint_every`` steps, at chunk boundaries,
    keeping the last 2).  ``resume``: continue from the newest usable checkpoint there (the result is
    identical to an uninterrupted run: every step's world call index follows from its memory time).
    """
    with recording(Phases()) as phases:      # this run's wall time per phase (lppa_jax.timing)
        result = _run(cfg, world, progress, checkpoint_dir, resume, report, devices)
    return dataclasses.replace(result, phases=phases.table())


def _run(cfg, world, progress, checkpoint_dir, resume, report, devices) -> ExperimentResult:
    cfg.validate()
    world = as_world(world)
    start = time.perf_counter()
    sch = schedule(cfg)
    calls = WorldCalls.of(cfg)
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
    chunk_fn = steps.make_scan_chunk(world, calls) if isinstance(world, JaxWorld) else None
    eval_index = {t: i for i, t in enumerate(sch.eval_t)}
    hand_index = {t: i for i, t in enumerate(sch.hand_t)}
    ckpt_t = set(sch.checkpoint_t)
    loop_start = time.perf_counter()

    def at_boundary(state: ExperimentState, t: int) -> ExperimentState:
        if t in eval_index:
            with phase("boundary/test error"):
                err = state.test_error.copy()
                err[:, eval_index[t]] = to_host(test_errors(state.learners, state.test))
                state = state.replace(test_error=err)
        if t in hand_index:
            with phase("boundary/hand models"):
                params, err = retrain_hand(cfg, state, t, whole)
                hand_error = state.hand_error.copy()
                hand_error[:, hand_index[t]] = err
                state = state.replace(hand_params=params, hand_error=hand_error)
        if store is not None and t in ckpt_t and cfg.checkpoint_every > 0:
            with phase("boundary/checkpoint"):
                save_checkpoint(store, cfg, state, boots)
        return state

    if resumed_from is None:
        state = at_boundary(state, t0)
    t = int(state.t)
    if progress is not None:
        progress(t - t0)
    for t_next in [b for b in sch.bounds if b > t]:
        learners, hand = state.learners, state.hand
        if chunk_fn is not None:
            with phase("loop/scan chunk"):
                learners, hand, rec = chunk_fn(learners, state.run_keys, wkey, hand,
                                               whole(np.arange(t, t_next, cfg.batch, dtype=np.int32)))
                rec = _per_step(tree_to_host(rec))                        # (steps, R, ...)
        else:
            learners, hand, rec = _host_chunk(world, calls, learners, hand, state.run_keys, t, t_next, mesh, R, whole)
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
        n_devices=1 if mesh is None else int(mesh.devices.size),
    )
