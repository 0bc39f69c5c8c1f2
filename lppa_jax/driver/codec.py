"""The checkpoint codec: the experiment state as plain arrays (keys as key_data) + the bootstrap results.

``state_template(cfg)`` is ``jax.eval_shape`` of the one state constructor (``state.make_state``) on
abstract set-up results: the restore template (tree structure, shapes, dtypes) without running any world
or compiling anything.  The store itself (orbax, atomic steps, digests) is ``lppa_jax.checkpoint``.
"""
from __future__ import annotations

import dataclasses
from typing import Callable

import jax
import jax.numpy as jnp
import numpy as np

from lppa_jax import formats, learner
from lppa_jax.bootstrap import BootstrapResult
from lppa_jax.driver.config import ExperimentConfig
from lppa_jax.driver.state import ExperimentState, make_state, with_host_parts
from lppa_jax.evaluation import TestSet
from lppa_jax.labels import Family
from lppa_jax.task import dims

BOOT_ARRAYS = tuple(f.name for f in dataclasses.fields(BootstrapResult)
                    if f.name not in ("cluster_sizes", "degenerate", "note"))


def to_saveable(state: ExperimentState) -> ExperimentState:
    kd = jax.random.key_data
    return state.replace(learners=state.learners.replace(key=kd(state.learners.key)), run_keys=kd(state.run_keys))


def from_saveable(state: ExperimentState) -> ExperimentState:
    wrap = lambda x: jax.random.wrap_key_data(jnp.asarray(x))
    state = jax.tree.map(jnp.asarray, state)
    return with_host_parts(state.replace(learners=state.learners.replace(key=wrap(state.learners.key)),
                                         run_keys=wrap(state.run_keys)))


def config_digest(cfg: ExperimentConfig) -> str:
    """What a checkpoint must have been written by (the configuration, whatever its checkpoint interval;
    ``formats.config_digest`` in the current format)."""
    return formats.config_digest(cfg)


def state_template(cfg: ExperimentConfig) -> ExperimentState:
    """Shapes / dtypes / tree structure of the saveable state: ``eval_shape`` of ``make_state`` (host, cheap)."""
    lcfg = cfg.resolved_learner()
    n, R, T = cfg.n_bootstrap, cfg.n_runs, cfg.n_test
    A, F, E = dims(lcfg.task)
    if E is None:
        raise ValueError(f"{type(lcfg.task).__name__} declares no effect_size (the raw Outcome.effect's last axis): "
                         f"a checkpoint's shapes, and the memory estimate, need it")
    L = 2                                      # the driver's bootstrap: the 2-D latent space of §6.1
    dummy = BootstrapResult(
        actions=np.zeros((n, A), np.float32), effects=np.zeros((n, E), np.float32), valid=np.ones(n, bool),
        feature_mean=np.zeros(F, np.float32), feature_std=np.ones(F, np.float32),
        matrix=np.zeros((F, L), np.float32), offset=np.zeros(L, np.float32), labels=np.full(n, -1, np.int32),
        region_family=np.asarray([Family.GRASP, Family.PUSH], np.int32), lo=np.zeros((2, L), np.float32),
        hi=np.ones((2, L), np.float32), categories=np.zeros(n, np.int32), cluster_sizes={})
    abstract_key = jax.eval_shape(jax.random.key, 0)      # shapes only: nothing is compiled or run
    sds = jax.ShapeDtypeStruct
    test = TestSet(actions=sds((T, A), np.float32), effect=sds((T, E), np.float32), valid=sds((T,), bool))
    one = jax.eval_shape(lambda key, held: learner.init(key, lcfg, dummy, cfg.params,
                                                        cfg.stateful_params(), holdout=held), abstract_key, test)
    runs = lambda tree: jax.tree.map(lambda x: jax.ShapeDtypeStruct((R,) + x.shape, x.dtype), tree)
    hand = cfg.hand is not None
    return jax.eval_shape(lambda *args: to_saveable(make_state(cfg, *args)), runs(one),
                          runs(abstract_key), test,
                          sds((T, 60, 3), np.float32) if hand else None,
                          sds((R, n, 60, 3), np.dtype(cfg.hand_dtype)) if hand else None)


def save_checkpoint(store, cfg: ExperimentConfig, state: ExperimentState, boots: list[BootstrapResult]) -> None:
    from lppa_jax import checkpoint
    arrays = {"state": checkpoint.flatten(to_saveable(state)),
              "boot": {str(s): {f: np.asarray(getattr(b, f)) for f in BOOT_ARRAYS} for s, b in enumerate(boots)}}
    meta = {"t": int(state.t), "format": formats.FORMAT, "config": formats.config_digest(cfg, formats.FORMAT),
            "boot": [{"cluster_sizes": {k: int(v) for k, v in b.cluster_sizes.items()},
                      "degenerate": bool(b.degenerate), "note": b.note} for b in boots]}
    store.save(int(state.t), arrays, meta)


def load_checkpoint(store, cfg: ExperimentConfig, report: Callable[[str], None] = print):
    """(state, boots) of the newest usable checkpoint; ``checkpoint.NoCheckpointError`` if none."""
    from lppa_jax import checkpoint
    template = state_template(cfg)

    def decode(arrays, meta):
        if not formats.digest_matches(meta, cfg):
            raise ValueError("written by a different configuration")
        state = checkpoint.unflatten(template, arrays["state"])
        boots = []
        for s, m in enumerate(meta["boot"]):
            fields = {f: np.asarray(arrays["boot"][str(s)][f]) for f in BOOT_ARRAYS}
            boots.append(BootstrapResult(**fields, cluster_sizes=m["cluster_sizes"], degenerate=m["degenerate"],
                                         note=m["note"]))
        if len(boots) != cfg.n_seeds:
            raise ValueError(f"has {len(boots)} bootstrap results, the configuration {cfg.n_seeds} seeds")
        return from_saveable(state), boots

    decoded = {}
    store.restore_latest(report=report, check=lambda a, m: decoded.update(out=decode(a, m)))
    return decoded["out"]
