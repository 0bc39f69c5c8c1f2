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

The parts, one module each, re-exported here: ``hand_config`` (sizes, ``Params``, ``HandModelConfig``),
``hand_network`` (the network and one model's functions), ``hand_stacked`` (stacks of models in one vmap,
the constant-velocity baseline), ``hand_retraining`` (the sweep's interface: schedule, owned rows,
retrain-and-evaluate, the summary entry).

Family axes follow ``lppa_jax.labels.Family``: index ``Family.PUSH`` (0) is push, ``Family.GRASP`` (1) is grasp.
"""
from lppa_jax.hand.config import N_FEATURES, N_OBSERVED, N_PREDICTED, HandModelConfig, Params
from lppa_jax.hand.network import (HandLSTM, init_single, normalisation, predict_single,
                                   sample_errors_single, train_single)
from lppa_jax.hand.retraining import (assigned_errors, family_errors, hand_error_summary,
                                      owned_mask, retrain_and_evaluate, retrain_times)
from lppa_jax.hand.stacked import (constant_velocity_baseline, constant_velocity_error, init_params,
                                   predict, train, trajectory_error)
from lppa_jax.outcome import N_WAYPOINTS

__all__ = [
    "N_FEATURES", "N_OBSERVED", "N_PREDICTED", "N_WAYPOINTS", "HandModelConfig", "Params",
    "HandLSTM", "init_single", "normalisation", "predict_single", "sample_errors_single", "train_single",
    "constant_velocity_baseline", "constant_velocity_error", "init_params", "predict", "train", "trajectory_error",
    "assigned_errors", "family_errors", "hand_error_summary", "owned_mask", "retrain_and_evaluate", "retrain_times",
]
