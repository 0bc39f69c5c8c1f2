"""Hand forward model (thesis §6.2.2, §8.3, Fig. 9.1): an LSTM per region that sees the first
20 of the 60 measured hand (tool-point) positions of a reach and predicts the remaining 40.

Design (docs/design/hand_model.md has the reasoning):

* **Decoding: direct multi-step.**  An ``nnx.OptimizedLSTMCell`` encodes the 20 observed points; a
  two-layer MLP head maps its final hidden state to all 40 future points at once (120 numbers).  No
  autoregressive roll-out, so there is no exposure bias and one forward pass costs 20 LSTM steps.
* **Normalisation** is per model and computed from that model's own (masked) training data at every
  (re)training: ``anchor`` = the 20th point ``p[19]`` of each trajectory, ``centre`` = mean anchor
  over the training set (3,), ``scale`` = RMS distance of all 60 points from their trajectory's anchor
  (a scalar in metres, at least ``config.min_scale_m``).  Input features per observed step ``i`` are
  ``[(p_i − anchor)/scale, (p_i − centre)/scale]`` (6 numbers: shape of the reach so far and where it
  is); targets are ``(p_{20+k} − anchor)/scale``.  ``centre`` and ``scale`` are stored in the
  parameters, so a model predicts in metres on its own.
* **Parameters are a plain pytree**: ``{"net": <nnx pure dict>, "centre": (3,), "scale": ()}``, with any
  number of leading model axes (models per run, runs) on every leaf.  It drops into the orbax-
  checkpointed experiment state unchanged.
* **Training** is a pure function of (params, key, trajectories, mask): ``config.steps`` Adam steps on
  minibatches drawn uniformly (with replacement) from the valid entries of a fixed-size masked buffer, inside a
  ``lax.scan``.  Stacks of models train in one ``jax.vmap``; masked-out entries never influence the
  result (they are zeroed before use and never drawn).

Family axes follow ``lppa_jax.labels.Family``: index ``Family.PUSH`` (0) is push, ``Family.GRASP`` (1) is grasp.
"""
from __future__ import annotations

import dataclasses
import functools
import math
import warnings
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np
import optax
from flax import nnx

from lppa_jax.outcome import N_WAYPOINTS

N_OBSERVED = 20                          # §8.3: "Given the initial 20 steps of the trajectory"
N_PREDICTED = N_WAYPOINTS - N_OBSERVED   # 40
N_FEATURES = 6                           # (p − anchor)/scale and (p − centre)/scale

Params = dict[str, Any]  # {"net": nested dict of arrays, "centre": (*B, 3), "scale": (*B,)}


@dataclasses.dataclass(frozen=True)
class HandModelConfig:
    """Static settings of the hand forward model (hashable: it is a static jit argument).

    Nothing here is vmapped by the sweep, so the whole config is static; changing it recompiles.
    """

    hidden_size: int = 64          # LSTM cell width (also the width of the MLP head)
    learning_rate: float = 3e-3    # Adam peak learning rate (cosine-decayed to 10 % over ``steps``)
    steps: int = 600               # optimisation steps per (re)training, fixed so it jits once
    batch_size: int = 32           # minibatch size (drawn with replacement from the valid entries)
    retrain_interval: int = 250    # interactions between retraining points along the timeline
    grad_clip: float = 1.0         # global-norm gradient clipping
    min_scale_m: float = 0.01      # lower bound of the normalisation scale (m), for tiny/empty data
    warm_start: bool = False       # retrain from the previous point's parameters instead of a fresh init
    warm_steps: int | None = None  # Adam steps of a warm retraining (None: ``steps``); see ``at_point``

    def __post_init__(self):
        def check(name, ok, allowed):
            value = getattr(self, name)
            if not ok(value):
                raise ValueError(f"HandModelConfig.{name} = {value!r}: must be {allowed}")

        is_int = lambda v: isinstance(v, (int, np.integer)) and not isinstance(v, bool)
        is_pos_float = lambda v: isinstance(v, (int, float, np.floating)) and not isinstance(v, bool) \
            and math.isfinite(v) and v > 0
        check("hidden_size", lambda v: is_int(v) and v >= 1, "an integer >= 1")
        check("learning_rate", is_pos_float, "a finite float > 0")
        check("steps", lambda v: is_int(v) and v >= 1, "an integer >= 1")
        check("batch_size", lambda v: is_int(v) and v >= 1, "an integer >= 1")
        check("retrain_interval", lambda v: is_int(v) and v >= 1, "an integer >= 1")
        check("grad_clip", is_pos_float, "a finite float > 0")
        check("min_scale_m", is_pos_float, "a finite float > 0 (metres)")
        check("warm_start", lambda v: isinstance(v, bool), "a bool")
        check("warm_steps", lambda v: v is None or (is_int(v) and v >= 1), "None or an integer >= 1")

    def at_point(self, first: bool) -> "HandModelConfig":
        """The config one retraining point trains with.

        Cold (``warm_start`` off): every point trains ``steps`` Adam steps from a fresh init.  Warm: the
        first point has nothing to continue from, so it trains cold; every later point continues from the
        previous point's models for ``warm_steps`` steps (the cosine schedule restarts over them).
        """
        if not self.warm_start:
            return self
        if first:
            return dataclasses.replace(self, warm_start=False)
        return dataclasses.replace(self, steps=self.warm_steps or self.steps)


# --------------------------------------------------------------------------------------------- network


class HandLSTM(nnx.Module):
    """Encoder LSTM over the 20 observed points + MLP head emitting the 40 future points at once."""

    def __init__(self, hidden_size: int, *, rngs: nnx.Rngs):
        self.cell = nnx.OptimizedLSTMCell(N_FEATURES, hidden_size, rngs=rngs)
        self.hidden = nnx.Linear(hidden_size, hidden_size, rngs=rngs)
        self.out = nnx.Linear(hidden_size, N_PREDICTED * 3, rngs=rngs)

    def __call__(self, features: jax.Array) -> jax.Array:
        """features (T=20, ..., 6) time-major -> normalised future offsets (..., 40, 3)."""
        zeros = jnp.zeros(features.shape[1:-1] + (self.cell.hidden_features,), features.dtype)

        def step(carry, x_t):
            carry, h = self.cell(carry, x_t)
            return carry, None

        (_, h), _ = jax.lax.scan(step, (zeros, zeros), features)
        y = self.out(jax.nn.gelu(self.hidden(h)))
        return y.reshape(y.shape[:-1] + (N_PREDICTED, 3))


@functools.lru_cache(maxsize=None)
def _graphdef(hidden_size: int):
    abstract = nnx.eval_shape(lambda: HandLSTM(hidden_size, rngs=nnx.Rngs(0)))
    graphdef, _ = nnx.split(abstract)
    return graphdef


def _hidden_size(params: Params) -> int:
    return params["net"]["cell"]["dense_h"]["kernel"].shape[-2]  # (H, 4H)


def _model(params: Params) -> HandLSTM:
    return nnx.merge(_graphdef(_hidden_size(params)), params["net"])


# ----------------------------------------------------------------------------------- single-model core


def init_single(key: jax.Array, config: HandModelConfig) -> Params:
    """Fresh parameters of one model (no model axis); normalisation is identity until trained."""
    _, state = nnx.split(HandLSTM(config.hidden_size, rngs=nnx.Rngs(params=key)))
    return {"net": nnx.to_pure_dict(state), "centre": jnp.zeros(3, jnp.float32),
            "scale": jnp.ones((), jnp.float32)}


def _features(first20: jax.Array, centre: jax.Array, scale: jax.Array) -> jax.Array:
    """first20 (..., 20, 3) -> time-major features (20, ..., 6), anchor (..., 1, 3)."""
    anchor = first20[..., N_OBSERVED - 1:N_OBSERVED, :]
    feats = jnp.concatenate([(first20 - anchor) / scale, (first20 - centre) / scale], axis=-1)
    return jnp.moveaxis(feats, -2, 0), anchor


def predict_single(params: Params, first20: jax.Array) -> jax.Array:
    """One model: first 20 positions (..., 20, 3) in metres -> predicted last 40 (..., 40, 3) in metres."""
    feats, anchor = _features(first20, params["centre"], params["scale"])
    return anchor + params["scale"] * _model(params)(feats)


def normalisation(trajectories: jax.Array, mask: jax.Array, config: HandModelConfig):
    """(centre (3,), scale ()) of one model's masked training set (N, 60, 3), (N,) — see module doc."""
    w = mask.astype(jnp.float32)
    n = jnp.maximum(w.sum(), 1.0)
    anchor = trajectories[:, N_OBSERVED - 1, :]                                    # (N, 3)
    centre = jnp.sum(w[:, None] * anchor, axis=0) / n
    sq = jnp.sum((trajectories - anchor[:, None, :]) ** 2, axis=-1).mean(axis=-1)  # (N,)
    scale = jnp.sqrt(jnp.sum(w * sq) / n)
    scale = jnp.where(w.sum() > 0, jnp.maximum(scale, config.min_scale_m), 1.0)
    return centre, scale


def _optimizer(config: HandModelConfig) -> optax.GradientTransformation:
    schedule = optax.cosine_decay_schedule(config.learning_rate, config.steps, alpha=0.1)
    return optax.chain(optax.clip_by_global_norm(config.grad_clip), optax.adam(schedule))


def train_single(params: Params, key: jax.Array, trajectories: jax.Array, mask: jax.Array,
                 config: HandModelConfig) -> Params:
    """Train one model for ``config.steps`` Adam steps on the valid entries of a masked buffer.

    trajectories (N, 60, 3) metres, mask (N,) bool.  ``params`` is the starting point (fresh or
    previous); the normalisation is recomputed from the data.  With an empty mask the network is
    returned unchanged (zero gradients) and the normalisation is the identity.
    """
    mask = mask.astype(bool)
    trajectories = jnp.where(mask[:, None, None], trajectories, 0.0).astype(jnp.float32)
    centre, scale = normalisation(trajectories, mask, config)
    feats, anchor = _features(trajectories[:, :N_OBSERVED], centre, scale)  # (20, N, 6), (N, 1, 3)
    targets = (trajectories[:, N_OBSERVED:] - anchor) / scale                 # (N, 40, 3)
    graphdef = _graphdef(config.hidden_size)
    optimizer = _optimizer(config)
    # Uniform draws over the valid entries by inverting their cumulative count: O(B log N) per step
    # (a categorical over N logits would cost B × N random numbers).  Masked entries have zero width,
    # so they are never drawn; with an empty buffer the (clipped) index has weight 0.
    cumulative = jnp.cumsum(mask.astype(jnp.float32))
    n_valid = cumulative[-1]
    n_rows = mask.shape[0]

    def loss_fn(net, idx):
        w = mask[idx].astype(jnp.float32)
        pred = nnx.merge(graphdef, net)(feats[:, idx])
        per_sample = jnp.mean((pred - targets[idx]) ** 2, axis=(-2, -1))
        return jnp.sum(w * per_sample) / jnp.maximum(w.sum(), 1.0)

    def step(carry, key_step):
        net, opt_state = carry
        u = jax.random.uniform(key_step, (config.batch_size,)) * n_valid
        idx = jnp.minimum(jnp.searchsorted(cumulative, u, side="right"), n_rows - 1)
        grads = jax.grad(loss_fn)(net, idx)
        updates, opt_state = optimizer.update(grads, opt_state, net)
        return (optax.apply_updates(net, updates), opt_state), None

    net = params["net"]
    (net, _), _ = jax.lax.scan(step, (net, optimizer.init(net)), jax.random.split(key, config.steps))
    return {"net": net, "centre": centre, "scale": scale}


def sample_errors_single(params: Params, trajectories: jax.Array) -> jax.Array:
    """One model, trajectories (..., 60, 3) -> mean Euclidean error (m) over the 40 predicted points (...)."""
    pred = predict_single(params, trajectories[..., :N_OBSERVED, :])
    return jnp.linalg.norm(pred - trajectories[..., N_OBSERVED:, :], axis=-1).mean(axis=-1)


def _masked_mean(x: jax.Array, mask: jax.Array) -> jax.Array:
    """Mean of x over the last axis where mask; NaN where nothing is valid."""
    n = mask.sum(axis=-1)
    s = jnp.sum(jnp.where(mask, x, 0.0), axis=-1)
    return jnp.where(n > 0, s / jnp.maximum(n, 1), jnp.nan)


# ------------------------------------------------------------------------------- stacked (vmapped) API


def _batch_shape(params: Params) -> tuple[int, ...]:
    return tuple(params["scale"].shape)


def _over_models(fn, n_dims: int, in_axes):
    for _ in range(n_dims):
        fn = jax.vmap(fn, in_axes=in_axes)
    return fn


def _split_keys(key: jax.Array, batch_shape: tuple[int, ...]) -> jax.Array:
    n = int(np.prod(batch_shape, dtype=int))
    keys = jax.random.split(key, n)
    return keys.reshape(batch_shape + keys.shape[1:])


@functools.partial(jax.jit, static_argnames=("config", "n_models"))
def init_params(key: jax.Array, config: HandModelConfig, n_models: int | tuple[int, ...]) -> Params:
    """Stacked fresh parameters: every leaf gets leading model axes ``n_models`` (int or shape tuple).

    Model ``i`` (in row-major order) is ``init_single(jax.random.split(key, prod)[i], config)``.
    """
    shape = (n_models,) if isinstance(n_models, int) else tuple(n_models)
    keys = _split_keys(key, shape)
    return _over_models(lambda k: init_single(k, config), len(shape), 0)(keys)


@functools.partial(jax.jit, static_argnames=("config",))
def train(params: Params, key: jax.Array, trajectories: jax.Array, mask: jax.Array,
          config: HandModelConfig) -> Params:
    """Train a stack of models in one vmap.

    params: leaves with leading model axes B (e.g. (M,) or (R, M)); mask: (*B, N) bool — which buffer
    entries each model owns; trajectories: (*B, N, 60, 3), or (*B[:-1], N, 60, 3) when the models of
    the last axis share one buffer (e.g. a run's interaction buffer, each region owning a subset via
    its mask row), or (N, 60, 3) shared by all.  Model ``i`` (row-major over B) trains with key
    ``jax.random.split(key, prod(B))[i]``, exactly as ``train_single`` would.
    """
    shape = _batch_shape(params)
    keys = _split_keys(key, shape)
    return _apply_stacked(lambda p, k, x, m: train_single(p, k, x, m, config), shape,
                          params, keys, trajectories, mask, data_rank=3)


def _apply_stacked(fn, shape, params, keys, data, mask, data_rank):
    """Nested vmap over model axes; ``data`` may lack trailing model axes (then it is shared)."""
    n_model_dims = len(shape)
    n_data_dims = data.ndim - data_rank
    if n_data_dims > n_model_dims or tuple(data.shape[:n_data_dims]) != shape[:n_data_dims]:
        raise ValueError(f"trajectories shape {data.shape} does not match the model axes {shape}")
    if tuple(mask.shape[:n_model_dims]) != shape:
        raise ValueError(f"mask shape {mask.shape} does not match the model axes {shape}")
    f = fn
    for level in reversed(range(n_model_dims)):
        f = jax.vmap(f, in_axes=(0, 0, 0 if level < n_data_dims else None, 0))
    return f(params, keys, data, mask)


@jax.jit
def predict(params: Params, first20: jax.Array) -> jax.Array:
    """first20 (*B, ..., 20, 3) -> (*B, ..., 40, 3): each model of the stack B predicts its own inputs.

    For one model (params without model axes) any leading shape works.
    """
    fn = predict_single
    for _ in _batch_shape(params):
        fn = jax.vmap(fn)
    return fn(params, first20)


@jax.jit
def trajectory_error(params: Params, trajectories: jax.Array, mask: jax.Array) -> jax.Array:
    """Mean Euclidean error (m) over the 40 predicted points and the valid trajectories -> (*B,).

    trajectories (*B, N, 60, 3) or shared like in ``train``; mask (*B, N).  NaN for an empty mask.
    """
    shape = _batch_shape(params)
    dummy_keys = jnp.zeros(shape, jnp.uint32)
    return _apply_stacked(lambda p, _k, x, m: _masked_mean(sample_errors_single(p, x), m.astype(bool)),
                          shape, params, dummy_keys, trajectories, mask, data_rank=3)


def constant_velocity_baseline(first20: jax.Array) -> jax.Array:
    """Extrapolate the last observed velocity: p[19] + k (p[19] − p[18]), k = 1..40 -> (..., 40, 3)."""
    last = first20[..., N_OBSERVED - 1:N_OBSERVED, :]
    velocity = last - first20[..., N_OBSERVED - 2:N_OBSERVED - 1, :]
    k = jnp.arange(1, N_PREDICTED + 1, dtype=first20.dtype)[:, None]
    return last + k * velocity


def constant_velocity_error(trajectories: jax.Array, mask: jax.Array) -> jax.Array:
    """The baseline's mean Euclidean error (m), same reduction as ``trajectory_error``: (..., N) -> (...)."""
    pred = constant_velocity_baseline(trajectories[..., :N_OBSERVED, :])
    err = jnp.linalg.norm(pred - trajectories[..., N_OBSERVED:, :], axis=-1).mean(axis=-1)
    return _masked_mean(err, mask.astype(bool))


# ------------------------------------------------------------------------------- the sweep's interface


def retrain_times(n_bootstrap: int, n_interactions: int, interval: int) -> np.ndarray:
    """Interaction counts t at which the models are (re)trained and evaluated (host-side schedule).

    t = n_bootstrap (on the bootstrap data alone), then every ``interval`` interactions, and always the
    last one: 500, 750, …, 3000 for the thesis's timeline.  ``t`` counts interactions done, bootstrap
    included.
    """
    if not 0 <= n_bootstrap <= n_interactions:
        raise ValueError(f"need 0 <= n_bootstrap ({n_bootstrap}) <= n_interactions ({n_interactions})")
    if interval < 1:
        raise ValueError(f"retrain interval must be >= 1, got {interval}")
    t = list(range(n_bootstrap, n_interactions + 1, interval))
    if t[-1] != n_interactions:
        t.append(n_interactions)
    return np.asarray(t, dtype=np.int64)


def owned_mask(members: jax.Array, valid: jax.Array, slot_active: jax.Array | None = None) -> jax.Array:
    """Which memory rows each region slot owns: members (M, C) int memory indices (−1 empty, as in
    ``regions.Regions.members``), valid (N,) bool (``learner.Memory.valid``) -> (M, N) bool.

    ``slot_active`` (M,) bool (e.g. ``regions.leaf``) clears the rows of other slots.  One run; vmap
    over runs.
    """
    n_slots, n_rows = members.shape[0], valid.shape[0]
    rows = jnp.where(members >= 0, members, n_rows)            # empty -> out of range, dropped
    mask = jnp.zeros((n_slots, n_rows), bool).at[jnp.arange(n_slots)[:, None], rows].set(True, mode="drop")
    mask = mask & valid[None, :].astype(bool)
    if slot_active is not None:
        mask = mask & slot_active[:, None].astype(bool)
    return mask


def family_errors(errors: jax.Array, family: jax.Array, mask: jax.Array,
                  n_families: int = 2) -> jax.Array:
    """Mean of per-sample errors (..., T) per family label (..., T) int -> (..., n_families); NaN if none."""
    onehot = (family[..., None] == jnp.arange(n_families)) & mask.astype(bool)[..., None]  # (..., T, F)
    return _masked_mean(jnp.moveaxis(jnp.broadcast_to(errors[..., None], onehot.shape), -2, -1),
                        jnp.moveaxis(onehot, -2, -1))


def assigned_errors(params: Params, trajectories: jax.Array, slot: jax.Array) -> jax.Array:
    """One run's stack of M models (leaves (M, ...)); each test trajectory (T, 60, 3) is predicted by
    the model ``slot`` (T,) int it is assigned to (e.g. the leaf containing its latent image) -> (T,)."""
    all_errors = jax.vmap(sample_errors_single, in_axes=(0, None))(params, trajectories)  # (M, T)
    return jnp.take_along_axis(all_errors, slot[None, :].astype(jnp.int32), axis=0)[0]


@functools.partial(jax.jit, static_argnames=("config", "n_families"))
def retrain_and_evaluate(params: Params, key: jax.Array, owned_trajectories: jax.Array,
                         owned_mask: jax.Array, test_trajectories: jax.Array, test_slot: jax.Array,
                         test_family: jax.Array, test_mask: jax.Array, config: HandModelConfig,
                         n_families: int = 2) -> tuple[Params, jax.Array]:
    """One retraining point of the sweep, for R runs × M model slots in one jit/vmap.

    params: leaves (R, M, ...) (the previous models; used as the start only if ``config.warm_start``).
    owned_trajectories: (R, N, 60, 3) each run's interaction buffer (or (R, M, N, 60, 3)).
    owned_mask: (R, M, N) bool — entry n is owned by slot m of run r and is valid and already seen.
    test_trajectories: (T, 60, 3) held-out set shared by all runs, or (R, T, 60, 3).
    test_slot: (T,) or (R, T) int — model slot that predicts each test trajectory in each run.
    test_family: (T,) or (R, T) int — labels.Family label (PUSH 0, GRASP 1) of each test point
        (best: ``regions.family[test_slot]``, the family of the leaf that predicts it).
    test_mask: (T,) or (R, T) bool — which test points count.
    Returns (new params (R, M, ...), held-out error (R, n_families) in metres — ``[:, Family.PUSH]``,
    ``[:, Family.GRASP]`` — NaN for a family with no test points).
    """
    shape = _batch_shape(params)
    if len(shape) != 2:
        raise ValueError(f"params must have model axes (R, M), got {shape}")
    n_runs = shape[0]
    key_init, key_train = jax.random.split(key)
    start = params if config.warm_start else init_params(key_init, config, shape)
    new_params = train(start, key_train, owned_trajectories, owned_mask, config)
    if test_trajectories.ndim == 3:
        test_trajectories = jnp.broadcast_to(test_trajectories, (n_runs,) + test_trajectories.shape)
    test_slot = jnp.broadcast_to(test_slot, (n_runs,) + test_slot.shape[-1:])
    test_family = jnp.broadcast_to(test_family, (n_runs,) + test_family.shape[-1:])
    test_mask = jnp.broadcast_to(test_mask, (n_runs,) + test_mask.shape[-1:])
    errors = jax.vmap(assigned_errors)(new_params, test_trajectories, test_slot)  # (R, T)
    return new_params, family_errors(errors, test_family, test_mask, n_families)


def _to_list(x) -> list:
    """Nested list of floats with NaN -> None (strict JSON)."""
    arr = np.asarray(x, dtype=np.float64)
    return [None if not np.isfinite(v) else float(v) for v in arr] if arr.ndim == 1 \
        else [_to_list(row) for row in arr]


def hand_error_summary(t, grasp, push) -> dict:
    """The ``hand_error`` entry of summary.json for one strategy.

    t: (P,) retraining points; grasp, push: (S, P) held-out error (m) per seed and point (e.g.
    ``errors[..., Family.GRASP]`` and ``errors[..., Family.PUSH]`` of ``retrain_and_evaluate``, stacked over points).
    Means and standard deviations are over seeds, ignoring NaN; NaN becomes null.
    """
    t = np.asarray(t)
    grasp = np.atleast_2d(np.asarray(grasp, dtype=np.float64))
    push = np.atleast_2d(np.asarray(push, dtype=np.float64))
    if grasp.shape != push.shape or grasp.shape[-1] != t.shape[0]:
        raise ValueError(f"grasp {grasp.shape} and push {push.shape} must both be (seeds, {t.shape[0]})")

    def stats(a):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # all-NaN column -> NaN, said above
            return np.nanmean(a, axis=0), np.nanstd(a, axis=0)

    g_mean, g_std = stats(grasp)
    p_mean, p_std = stats(push)
    return {"t": [int(v) for v in t], "grasp": _to_list(g_mean), "push": _to_list(p_mean),
            "grasp_std": _to_list(g_std), "push_std": _to_list(p_std),
            "per_seed_grasp": _to_list(grasp), "per_seed_push": _to_list(push)}
