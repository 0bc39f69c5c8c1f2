"""The learner's state (thesis §6.1–§6.4): a run's interaction ``Memory``, the ``LearnerState`` pytree
(memory, regions, split log, latent map, traced params, the strategies' own states) and ``init``, its host-side
constructor from a bootstrap result.
"""
from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
from flax import struct

from lppa_jax import forward_model as fm
from lppa_jax.config_error import ConfigError
from lppa_jax.learner.config import LearnerConfig, LearnerParams
from lppa_jax.learner.models import region_data, units
from lppa_jax.peers.common import competence_cap, prediction_error
from lppa_jax.regions import LatentMap, Regions, make_regions, to_latent
from lppa_jax.splitting import SplitLog, empty_log

__all__ = ["Memory", "Holdout", "LearnerState", "init"]


@struct.dataclass
class Memory:
    """A run's interactions, row = time (bootstrap first)."""

    actions: jax.Array   # (M, A) float32 (the reach: A = 5)
    latent: jax.Array    # (M, L) float32 latent image of the action (L = 2 unless the bootstrap made another)
    effect: jax.Array    # (M, E) float32 the world's raw effect (the reach: Δpos m, rotation vector rad), 0: invalid
    valid: jax.Array     # (M,) bool (False also for rows not written yet)
    scored: jax.Array    # (M,) bool: predicted before execution (loop interactions, not bootstrap)
    correct: jax.Array   # (M,) bool: that prediction was within tolerance
    region: jax.Array    # (M,) int32 region drawn for / initial cluster region; −1 none
    family: jax.Array    # (M,) int32 family of that region; −1 none
    # (M,) float32 the peers' competence: ‖scaled (prediction − effect)‖ of the scored prediction
    # (peers.prediction_error), 0 where not scored; None unless a strategy of LearnerConfig.strategies reads it
    error: jax.Array | None = None
    # (M,) float32 the γ value of a scored interaction under the run's ``params.gamma_estimator`` (0 where not
    # scored); None unless LearnerConfig.readings traces "gamma_estimator" (then γ histories read this, not
    # ``correct``)
    gamma: jax.Array | None = None


@struct.dataclass
class Holdout:
    """Held-out interactions of the run's world (the sweep's shared test set), for the held-out γ estimator:
    an oracle a robot could not have (docs/design/learner.md, "What γ is")."""

    actions: jax.Array   # (T, A) float32
    latent: jax.Array    # (T, L) float32 their latent image under this run's map
    target: jax.Array    # (T, E) float32 learner effects (task.learner_effect of the world's effect)
    valid: jax.Array     # (T,) bool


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
    # the own state of each strategy of config.strategies that has one (``Strategy.init``), by name; empty for
    # the thesis's three
    strategy_state: dict = struct.field(default_factory=dict)
    holdout: Holdout | None = None   # None unless LearnerConfig.readings traces "gamma_estimator"
    config: LearnerConfig = struct.field(pytree_node=False, default=LearnerConfig())

    def with_strategy_state(self, name: str, own) -> "LearnerState":
        """The state with strategy ``name``'s own state replaced."""
        return self.replace(strategy_state={**self.strategy_state, name: own})


# ---------------------------------------------------------------------------------------------------
# init (host)

def init(key: jax.Array, config: LearnerConfig, boot, params: LearnerParams = LearnerParams(),
         strategy_params: dict | None = None, holdout=None) -> LearnerState:
    """Learner state from a ``bootstrap.BootstrapResult`` (host-side; values validated here).  ``key``: the
    run's own PRNG key (its splits' candidates, its peers' refits), first as everywhere; no default, so that
    two runs never share a stream by accident.  ``strategy_params``: parameters of the stateful strategies of
    ``config.strategies`` by name (default each one's ``Strategy.params``); ``holdout``: held-out interactions (an ``evaluation.TestSet``: actions, raw effects,
    valid), required where ``config.readings`` traces "gamma_estimator" (the held-out estimator scores on them)."""
    config.validate()
    params.validate(config)
    n = len(boot.actions)
    m = config.memory_size
    if n > m:
        raise ConfigError(f"learner config: {{}} smaller than the {n} bootstrap interactions", ("memory_size", m))
    given = dict(strategy_params or {})
    unknown = sorted(set(given) - {s.name for s in config.stateful})
    if unknown:
        raise ConfigError(f"learner init: {{}} for {', '.join(unknown)}, which config.strategies holds no state for",
                          ("strategy_params", ",".join(unknown)))
    own_params = {s.name: given.get(s.name, s.params) for s in config.stateful}
    for s in config.stateful:
        if s.validate is not None:
            s.validate(own_params[s.name], config, m - n)
    if len(boot.region_family) > config.max_regions:
        raise ConfigError(f"learner config: {{}} < {len(boot.region_family)} initial regions",
                          ("max_regions", config.max_regions))
    latent_map = LatentMap(matrix=jnp.asarray(boot.matrix), offset=jnp.asarray(boot.offset))
    # jnp, not np: under jax.eval_shape (the checkpoint template, the memory estimate) nothing is allocated
    pad = lambda x, fill, dtype: jnp.concatenate([jnp.asarray(x, dtype), jnp.full((m - n,) + np.shape(x)[1:], fill, dtype)])
    actions = pad(boot.actions, 0.0, np.float32)
    labels = np.asarray(boot.labels, np.int32)
    fam = np.where(labels >= 0, np.asarray(boot.region_family)[np.maximum(labels, 0)], -1)
    memory = Memory(
        actions=jnp.asarray(actions),
        latent=to_latent(latent_map, jnp.asarray(actions), config.task),
        effect=jnp.asarray(pad(boot.effects, 0.0, np.float32)),
        valid=jnp.asarray(pad(boot.valid, False, bool)),
        scored=jnp.zeros((m,), bool), correct=jnp.zeros((m,), bool),
        region=jnp.asarray(pad(labels, -1, np.int32)), family=jnp.asarray(pad(fam, -1, np.int32)),
        error=jnp.zeros((m,), jnp.float32) if config.reads_error else None,
        gamma=jnp.zeros((m,), jnp.float32) if "gamma_estimator" in config.readings else None,
    )
    held = None
    if "gamma_estimator" in config.readings:
        if holdout is None:
            raise ConfigError("learner init: {} needs held-out interactions (init's holdout=) for the held-out γ "
                              "estimator", ("readings", "gamma_estimator"))
        h_actions = jnp.asarray(holdout.actions, jnp.float32)
        held = Holdout(actions=h_actions, latent=to_latent(latent_map, h_actions, config.task),
                       target=config.task.learner_effect(jnp.asarray(holdout.effect, jnp.float32)),
                       valid=jnp.asarray(holdout.valid, bool))
    k = len(boot.region_family)
    regions = make_regions(boot.lo, boot.hi, boot.region_family, [np.flatnonzero(labels == r) for r in range(k)],
                           config.max_regions, config.capacity, config.gamma_len, born=n)
    zero = jnp.zeros((), jnp.int32)
    state = LearnerState(
        memory=memory, regions=regions, splits=empty_log(config.max_splits), latent_map=latent_map,
        scaler=fm.FeatureScaler(mean=jnp.asarray(boot.feature_mean), std=jnp.asarray(boot.feature_std)),
        params=params.resolve(config).as_arrays(), key=key, t=jnp.asarray(n, jnp.int32), n_invalid=zero, n_fallback=zero,
        n_dropped=zero, strategy_state={}, holdout=held, config=config,
    )
    if not config.stateful:
        return state
    cap = competence_cap(*_bootstrap_errors(state, jnp.arange(k)))
    return state.replace(strategy_state={s.name: s.init(own_params[s.name], config, n, cap) for s in config.stateful})


@jax.jit
def _bootstrap_errors(state: LearnerState, initial: jax.Array) -> tuple[jax.Array, jax.Array]:
    """((k, C) in-sample prediction errors, (k, C) mask) of the initial regions ``initial`` (k,): each
    region's ridge model fitted on all the bootstrap interactions it owns (weight 1, whatever
    ``boot_weight``), scored on those same interactions.  Their percentile is the peers' competence cap."""
    def one(region):
        rows, mask, target = region_data(state, region)
        design = fm.design_matrix(state.memory.actions[rows], state.scaler, state.config.task)
        model = fm.fit(design, target, mask.astype(jnp.float32), state.params.ridge)
        return prediction_error(fm.predict(model, design), target, units(state)), mask
    return jax.vmap(one)(initial)

