"""Next-point and target-point LSTMs of the preliminary study (thesis §5.2.3, Figs. 5.3, 5.5 b).

Two LSTMs read a window of 10 trajectory points (§5.2.3): one predicts the point that follows the window,
the other predicts the target (the last point of the window's parent trajectory) from the window plus the
2-D posture feature of the hand that performs the reach (t-SNE coordinates of one image of its class).

The developmental schedule (Fig. 5.3) is modelled, as in the thesis, through the *variance of the output
value the network is trained on*: a training label is the parent's true end point plus Gaussian noise of a
standard deviation that depends on the posture and the stage; with zero variance "the output value is equal
to the last point of the parent trajectory sequence".  Four networks are trained from scratch, one per stage:

    stage 1: grasp high,   push high     (4-month-old: neither action predicted)
    stage 2: grasp lower,  push high     (6-month-old: grasping learnt)
    stage 3: grasp lower still, push high
    stage 4: grasp 0,      push lower    (10-month-old)

The noise is drawn once per parent trajectory and shared by its 40 windows (an observed reach ends in one
place, seen imprecisely), so it cannot be averaged out over the windows of one reach.  Errors are measured
against the true end point on held-out parents.  Units are workspace units (the unit square); the thesis's
−6 margin becomes `margin` = 0.06 (6 % of the workspace side, i.e. 6 on a 0–100 workspace).

Sign convention (Fig. 5.5 b): to look like Kanakogi et al.'s gaze-arrival plot, where negative means the gaze
arrived before the hand (a prediction), the thesis plots the mean error with its sign changed, s = −ē, and
draws the margin at −6.  A prediction "looks correct" when its error is within the margin, ē < 6, i.e. when
the bar lies between −6 and 0.  (Read literally, "less than −6" would call the large errors correct and
contradict the thesis's own Fig. 5.6 text, where push errors "higher than the error margin" are wrong.)
"""

from __future__ import annotations

import dataclasses
from typing import Callable, NamedTuple

import jax
import jax.numpy as jnp
import optax
from flax import nnx

@dataclasses.dataclass(frozen=True)
class NetworkConfig:
    """LSTM settings and the Fig. 5.3 schedule (standard deviations, workspace units; variance = std**2)."""

    hidden: int = 64
    epochs: int = 8
    batch_size: int = 256
    learning_rate: float = 3e-3
    # (stage, posture) standard deviation of the training label noise; posture 0 = grasp, 1 = push
    label_std: tuple[tuple[float, float], ...] = ((0.2, 0.2), (0.1, 0.2), (0.05, 0.2), (0.0, 0.1))
    margin: float = 0.06  # the thesis's 6, in workspace units

    def __post_init__(self):
        for name in ("hidden", "epochs", "batch_size"):
            if getattr(self, name) < 1:
                raise ValueError(f"{name} must be >= 1, got {getattr(self, name)}")
        if not self.learning_rate > 0:
            raise ValueError(f"learning_rate must be > 0, got {self.learning_rate}")
        if any(len(row) != 2 or min(row) < 0 for row in self.label_std):
            raise ValueError(f"label_std must be rows of two non-negative (grasp, push) values, got {self.label_std}")
        if not self.margin > 0:
            raise ValueError(f"margin must be > 0, got {self.margin}")

    @property
    def label_std_array(self) -> jax.Array:
        return jnp.asarray(self.label_std, jnp.float32)  # (n_stages, 2)


def check_schedule(label_std) -> bool:
    """True if a (stage, posture) schedule follows Fig. 5.3: grasp decreases stage by stage down to 0 in the
    last stage; push stays at its first value until the last stage, where it is lower."""
    std = jnp.asarray(label_std)
    grasp, push = std[:, 0], std[:, 1]
    return bool(jnp.all(jnp.diff(grasp) < 0) & (grasp[-1] == 0) & jnp.all(push[:-1] == push[0])
                & (push[-1] < push[0]) & (grasp[0] == push[0]))


# ----------------------------------------------------------------------------------------------------------
# Inputs


def window_features(windows: jax.Array, n_points: int) -> jax.Array:
    """Per-step LSTM inputs of windows (..., T, 2): centred position, velocity and acceleration.

    velocity = (p_t - p_{t-1}) * (n_points - 1), so a straight reach of length d has |velocity| = d;
    acceleration = (p_{t+1} - 2 p_t + p_{t-1}) * (n_points - 1)^2 / 2, which is a * chord-normal for the
    parabola of `trajectories.parabola`, i.e. of order 1.  Without it the bend shows only as a 1/49 change in
    velocity per step and the target LSTM barely learns (test error 0.107 vs 0.027 units in a 640-reach
    probe, see docs/design/preliminary.md).  Edge steps repeat their neighbour's value.  Returns (..., T, 6).
    """
    step = jnp.diff(windows, axis=-2) * (n_points - 1)
    velocity = jnp.concatenate([step[..., :1, :], step], axis=-2)
    bend = jnp.diff(windows, n=2, axis=-2) * (n_points - 1) ** 2 / 2
    acceleration = jnp.concatenate([bend[..., :1, :], bend, bend[..., -1:, :]], axis=-2)
    return jnp.concatenate([windows - 0.5, velocity, acceleration], axis=-1)


def with_posture(features: jax.Array, posture_features: jax.Array) -> jax.Array:
    """Append the 2-D posture feature to every step: (..., T, F), (..., 2) -> (..., T, F + 2)."""
    tiled = jnp.broadcast_to(posture_features[..., None, :], (*features.shape[:-1], posture_features.shape[-1]))
    return jnp.concatenate([features, tiled], axis=-1)


def noisy_targets(key: jax.Array, targets: jax.Array, posture: jax.Array, std: jax.Array) -> jax.Array:
    """Training labels of one stage: targets (n, 2) + std[posture] * N(0, 1), one draw per parent (§5.2.3)."""
    return targets + std[posture][:, None] * jax.random.normal(key, targets.shape)


# ----------------------------------------------------------------------------------------------------------
# The network


class TrajectoryLSTM(nnx.Module):
    """LSTM over a window, linear read-out of its last output as a displacement from the window's last point."""

    def __init__(self, in_features: int, hidden: int, output_scale: float = 1.0, *, rngs: nnx.Rngs):
        self.output_scale = output_scale  # displacement units per read-out unit (1/49 for the next point)
        self.rnn = nnx.RNN(nnx.OptimizedLSTMCell(in_features, hidden, rngs=rngs), rngs=False)
        self.head = nnx.Linear(hidden, 2, rngs=rngs)

    def __call__(self, features: jax.Array, last_point: jax.Array) -> jax.Array:
        """features (b, T, F), last_point (b, 2) -> predicted point (b, 2)."""
        zeros = jnp.zeros((features.shape[0], self.head.in_features), features.dtype)
        return last_point + self.output_scale * self.head(self.rnn(features, initial_carry=(zeros, zeros))[:, -1])


class Trainer(NamedTuple):
    """Pure functions of one LSTM regressor (optax style): vmap `init` and `epoch` over networks."""

    init: Callable  # key -> (params, opt_state)
    epoch: Callable  # (params, opt_state, key, features, last, labels) -> (params, opt_state, mean loss)
    predict: Callable  # (params, features, last) -> (n, 2)


def make_trainer(in_features: int, config: NetworkConfig, output_scale: float = 1.0) -> Trainer:
    """Adam on the mean squared distance between prediction and label, shuffled mini-batches per epoch.

    output_scale: size of the displacement one read-out unit stands for (1 for the target, which may be a
    whole reach away; 1 / (n_points - 1) for the next point, one step away)."""
    def build(rngs):
        return TrajectoryLSTM(in_features, config.hidden, output_scale, rngs=rngs)

    graphdef, _ = nnx.split(nnx.eval_shape(lambda: build(nnx.Rngs(0))))
    optimizer = optax.adam(config.learning_rate)

    def predict(params, features, last):
        return nnx.merge(graphdef, params)(features, last)

    def loss_fn(params, features, last, labels):
        return jnp.mean(jnp.sum((predict(params, features, last) - labels) ** 2, -1))

    def init(key):
        _, params = nnx.split(build(nnx.Rngs(key)))
        return params, optimizer.init(params)

    def epoch(params, opt_state, key, features, last, labels):
        n_batches = max(features.shape[0] // config.batch_size, 1)
        size = min(config.batch_size, features.shape[0])
        order = jax.random.permutation(key, features.shape[0])[: n_batches * size].reshape(n_batches, size)

        def step(carry, index):
            params, opt_state = carry
            loss, grads = jax.value_and_grad(loss_fn)(params, features[index], last[index], labels[index])
            updates, opt_state = optimizer.update(grads, opt_state, params)
            return (optax.apply_updates(params, updates), opt_state), loss

        (params, opt_state), losses = jax.lax.scan(step, (params, opt_state), order)
        return params, opt_state, losses.mean()

    return Trainer(init, epoch, predict)


def train(key: jax.Array, trainer: Trainer, features, last, labels, epochs: int):
    """All epochs of one network in one jittable function: (params, loss per epoch)."""
    key_init, key_epochs = jax.random.split(key)
    params, opt_state = trainer.init(key_init)

    def body(carry, key_epoch):
        params, opt_state, loss = trainer.epoch(*carry, key_epoch, features, last, labels)
        return (params, opt_state), loss

    (params, _), losses = jax.lax.scan(body, (params, opt_state), jax.random.split(key_epochs, epochs))
    return params, losses


# ----------------------------------------------------------------------------------------------------------
# Fig. 5.5 b


def distance(prediction: jax.Array, truth: jax.Array) -> jax.Array:
    """Euclidean distance per row, workspace units."""
    return jnp.linalg.norm(prediction - truth, axis=-1)


def error_per_posture(errors: jax.Array, posture: jax.Array) -> jax.Array:
    """Mean error of each posture: errors (n,), posture (n,) in {0, 1} -> (2,) [grasp, push]."""
    counts = jnp.bincount(posture, length=2)
    return jnp.bincount(posture, weights=errors, length=2) / jnp.maximum(counts, 1)


def signed_error(mean_error: jax.Array) -> jax.Array:
    """The thesis's plotted quantity: the mean error with its sign changed (Fig. 5.5 b)."""
    return -mean_error


def looks_correct(mean_error: jax.Array, margin: float) -> jax.Array:
    """A prediction "looks correct" when its mean error is within the margin (signed error above −margin)."""
    return signed_error(mean_error) > -margin
