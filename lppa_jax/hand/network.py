"""One hand forward model (thesis §6.2.2, §8.3): the encoder LSTM with its MLP head, and the pure functions
of a single model (no model axis): init, features and normalisation, predict, train, per-sample error.
"""
from __future__ import annotations

import functools

import jax
import jax.numpy as jnp
import optax
from flax import nnx

from lppa_jax.hand.config import N_FEATURES, N_OBSERVED, N_PREDICTED, HandModelConfig, Params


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
    """(centre (3,), scale ()) of one model's masked training set (N, 60, 3), (N,) — see ``hand_model``'s module doc."""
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
