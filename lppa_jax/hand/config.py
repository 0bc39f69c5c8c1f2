"""The hand forward model's settings (thesis §6.2.2, §8.3): the 20 observed / 40 predicted points, the
feature width, the parameter pytree's type and the static ``HandModelConfig`` with its checks.
"""
from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np

from lppa_jax.outcome import N_WAYPOINTS
from lppa_jax.config_error import ConfigError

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
                raise ConfigError(f"{{}}: must be {allowed}", (f"HandModelConfig.{name}", repr(value)))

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
