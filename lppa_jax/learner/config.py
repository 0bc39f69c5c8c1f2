"""The learner's configuration (thesis §6.2–§6.4): the static ``LearnerConfig`` (structural sizes; changing
it recompiles) against the traced ``LearnerParams`` (numeric hyper-parameters, the strategy and the open
readings, which may differ between the rows of one vmapped batch), each with its host-side ``validate``.
``LearnerConfig.world`` is the world's ``task.Task`` (the robot's reach: ``lppa_jax.worlds.robot.task.ReachTask``).
"""
from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np
from flax import struct

from lppa_jax import forward_model as fm
from lppa_jax import progress
from lppa_jax.config_error import ConfigError
from lppa_jax.learner.readings import (ACTION_UNIFORM, GAMMA_ESTIMATORS, GAMMA_HELDOUT, GAMMA_PREDICTION, GAMMA_RESCORED,
                               INTERACTION_CLOCK, LATENT_UNIFORM, TRACED_READINGS, VISIT_CLOCK)
from lppa_jax.splitting import N_CUTS
from lppa_jax.learner.strategies import THESIS
from lppa_jax.strategy import Strategy
from lppa_jax.task import Task, as_task, dims

__all__ = ["VISIT_CLOCK", "INTERACTION_CLOCK", "ACTION_UNIFORM", "LATENT_UNIFORM", "GAMMA_PREDICTION", "GAMMA_RESCORED",
           "GAMMA_HELDOUT", "GAMMA_ESTIMATORS", "TRACED_READINGS", "PER_PARAMETER", "CHILDREN_PER_SPLIT",
           "INTEGER_PARAMS", "LearnerConfig", "LearnerParams"]

# Samples a child must own for its local linear fit to count: 10 per parameter of the fit, F features + bias
# (the reach: 10 · 7 = 70; see design), from the task's feature count.
PER_PARAMETER = 10
# Split when more than this many smallest children's worth of interactions were sampled from a region (§6.4;
# the reach: 4 · 70 = 280; see docs/design/learner.md).
CHILDREN_PER_SPLIT = 4
# The LearnerParams fields that are integers (int32 when traced; whole numbers on the command line).
INTEGER_PARAMS = frozenset({"tau", "omega", "split_threshold", "min_child", "strategy", "gamma_clock", "lp_partial",
                            "sampling", "gamma_estimator", "lp_abs"})


@dataclasses.dataclass(frozen=True)
class LearnerConfig:
    """Static structure (hashable; changing it recompiles)."""

    memory_size: int = 3000      # rows of the interaction memory: bootstrap + loop interactions
    max_regions: int = 64        # region slots (initial regions + 2 per split)
    capacity: int = 1024         # members per region (≥ bootstrap + split threshold + 1: see design)
    gamma_len: int = 64          # γ history per region (≥ τ + ω + 1)
    sample_attempts: int = 512   # rejection-sampling candidates per proposal
    n_cuts: int = N_CUTS         # cut values per latent dimension
    # the world's task (lppa_jax.task.Task; the robot's reach: lppa_jax.worlds.robot.task.REACH); no default, the learner
    # knows no world
    world: object = None
    # The strategies a run's params.strategy indexes (lppa_jax.strategy): only these are traced.  The default,
    # the thesis's three; ExperimentConfig sets them from its strategies' names (lppa_jax.registry).
    strategies: tuple[Strategy, ...] = THESIS
    # The costly open readings (LearnerParams fields in TRACED_READINGS) whose other value some run takes:
    # only those trace their alternative, so a sweep of the default reading runs the default program.
    # ExperimentConfig sets it from its params and grid.
    readings: tuple[str, ...] = ()

    @property
    def stateful(self) -> tuple[Strategy, ...]:
        """The strategies with a state of their own, which every run carries (``LearnerState.strategy_state``)."""
        return tuple(s for s in self.strategies if s.stateful)

    @property
    def reads_error(self) -> bool:
        """Whether the memory keeps the prediction-error column (``Memory.error``): some strategy reads it."""
        return any(s.reads_error for s in self.strategies)

    def index(self, name: str) -> int:
        """The ``LearnerParams.strategy`` of the strategy named ``name``; ValueError naming the others."""
        names = [s.name for s in self.strategies]
        if name not in names:
            raise ValueError(f"unknown strategy {name!r}; this learner has {', '.join(names)}")
        return names.index(name)

    @property
    def max_splits(self) -> int:
        return self.max_regions // 2

    @property
    def task(self) -> Task:
        """What the learner needs from its world (``task.as_task`` of ``world``)."""
        return as_task(self.world)

    def validate(self) -> "LearnerConfig":
        if self.world is None:
            raise ConfigError("learner config: {} is not set: give the world's lppa_jax.task.Task (the robot: "
                              "lppa_jax.worlds.robot.task.REACH)", ("world", "None"))
        self.task                       # TypeError unless world is a Task
        for name in ("memory_size", "max_regions", "capacity", "gamma_len", "sample_attempts", "n_cuts"):
            if getattr(self, name) < 1:
                raise ConfigError("learner config: {} must be ≥ 1", (name, getattr(self, name)))
        if self.max_regions < 2:
            raise ConfigError("learner config: {} must be ≥ 2", ("max_regions", self.max_regions))
        if (not isinstance(self.strategies, tuple) or not self.strategies
                or any(not isinstance(s, Strategy) for s in self.strategies)):
            raise ConfigError("learner config: {} must be a non-empty tuple of lppa_jax.strategy.Strategy values",
                              ("strategies", repr(self.strategies)))
        if len({s.name for s in self.strategies}) != len(self.strategies):
            raise ConfigError("learner config: {} names a strategy twice",
                              ("strategies", ",".join(s.name for s in self.strategies)))
        if not isinstance(self.readings, tuple) or any(r not in TRACED_READINGS for r in self.readings):
            raise ConfigError(f"learner config: {{}} must be a tuple of {', '.join(TRACED_READINGS)}",
                              ("readings", repr(self.readings)))
        return self


@struct.dataclass
class LearnerParams:
    """Traced hyper-parameters (thesis defaults); may differ between vmapped runs."""

    epsilon: jax.Array = 0.10                      # §6.3 ε-greedy
    tau: jax.Array = progress.TAU                  # §6.3
    omega: jax.Array = progress.OMEGA              # §6.3
    pos_tol: jax.Array | None = None               # m; None: the task's unit (the reach: the object radius)
    tilt_tol: jax.Array | None = None               # rad, tilt; None: the task's unit (the reach: the object size)
    ridge: jax.Array = fm.RIDGE
    # split when interactions sampled from a region exceed this; None: CHILDREN_PER_SPLIT · min_child
    split_threshold: jax.Array | None = None
    min_child: jax.Array | None = None             # degenerate-child guard; None: PER_PARAMETER · (F + 1)
    strategy: jax.Array = 0                        # index into LearnerConfig.strategies (0: the first, LPPA)
    # The readings of what §6.2–§6.4 leave open (docs/design/learner.md, "Open readings"); the defaults are
    # the pre-registered reading.  Each is traced, so a --grid over them is one vmapped sweep.
    boot_weight: jax.Array = 1.0   # weight of the bootstrap interactions in a region's forward model and its
                                   # split scoring: 1 fitted on them, 0 on the loop's own interactions only,
                                   # between: a weak prior that the loop's interactions outweigh
    gamma_clock: jax.Array = VISIT_CLOCK   # γ_i indexed by the region's own visits, or by every interaction
                                           # (INTERACTION_CLOCK: an unvisited region repeats its last value)
    lp_partial: jax.Array = 0      # LP of a history shorter than τ + ω + 1: 0 (0), or over what exists (1)
    sampling: jax.Array = ACTION_UNIFORM   # an action in a box: uniform actions whose latent image falls in it,
                                           # or LATENT_UNIFORM: the candidate nearest a uniform point of the box
    gamma_estimator: jax.Array = GAMMA_PREDICTION   # what one γ value is (GAMMA_ESTIMATORS)
    lp_abs: jax.Array = 0          # the region chosen by LP (0, eq. 6.1 as signed) or by |LP| (1, IAC's interest)

    def resolve(self, config: LearnerConfig) -> "LearnerParams":
        """The fields left None set from ``config.task``: the tolerances by its ``units()`` (the reach: the
        object-size rule), ``min_child`` by its feature count, ``split_threshold`` by ``min_child``."""
        task = config.task
        units = task.units()
        min_child = PER_PARAMETER * (dims(task).features + 1) if self.min_child is None else self.min_child
        threshold = CHILDREN_PER_SPLIT * min_child if self.split_threshold is None else self.split_threshold
        return dataclasses.replace(self, pos_tol=units.position if self.pos_tol is None else self.pos_tol,
                                   tilt_tol=units.tilt if self.tilt_tol is None else self.tilt_tol,
                                   min_child=min_child, split_threshold=threshold)

    def as_arrays(self) -> "LearnerParams":
        return LearnerParams(**{f.name: jnp.asarray(getattr(self, f.name),
                                                    jnp.int32 if f.name in INTEGER_PARAMS else jnp.float32)
                                for f in dataclasses.fields(self)})

    def validate(self, config: LearnerConfig) -> "LearnerParams":
        """ValueError naming the first out-of-range field (host-side, concrete values)."""
        resolved = self.resolve(config)
        v = {f.name: np.asarray(getattr(resolved, f.name)) for f in dataclasses.fields(self)}
        named = ", ".join(f"{i} ({s.name})" for i, s in enumerate(config.strategies))
        checks = [
            ("epsilon", np.all((v["epsilon"] >= 0) & (v["epsilon"] <= 1)), "in [0, 1]"),
            ("tau", np.all(v["tau"] >= 1), "≥ 1"),
            ("omega", np.all(v["omega"] >= 0), "≥ 0"),
            ("tau", np.all(v["tau"] + v["omega"] + 1 <= config.gamma_len), f"with ω: τ + ω + 1 ≤ gamma_len={config.gamma_len}"),
            ("pos_tol", np.all(np.isfinite(v["pos_tol"]) & (v["pos_tol"] > 0)), "finite and > 0 m"),
            ("tilt_tol", np.all(np.isfinite(v["tilt_tol"]) & (v["tilt_tol"] > 0)), "finite and > 0 rad"),
            ("ridge", np.all(np.isfinite(v["ridge"]) & (v["ridge"] > 0)), "finite and > 0"),
            ("min_child", np.all(v["min_child"] >= 1), "≥ 1"),
            ("split_threshold", np.all(v["split_threshold"] >= 2 * v["min_child"]), "≥ 2 · min_child"),
            ("split_threshold", np.all(v["split_threshold"] < config.capacity), f"< capacity={config.capacity}"),
            ("strategy", np.all(np.isin(v["strategy"], np.arange(len(config.strategies)))),
             f"an index into LearnerConfig.strategies: {named}"),
            ("boot_weight", np.all((v["boot_weight"] >= 0) & (v["boot_weight"] <= 1)), "in [0, 1]"),
            ("gamma_clock", np.all(np.isin(v["gamma_clock"], [VISIT_CLOCK, INTERACTION_CLOCK])),
             "0 (per visit) or 1 (per interaction)"),
            ("lp_partial", np.all(np.isin(v["lp_partial"], [0, 1])), "0 or 1"),
            ("sampling", np.all(np.isin(v["sampling"], [ACTION_UNIFORM, LATENT_UNIFORM])),
             "0 (action-uniform) or 1 (latent-uniform)"),
            ("gamma_estimator", np.all(np.isin(v["gamma_estimator"], list(GAMMA_ESTIMATORS))),
             ", ".join(f"{k} ({n})" for k, n in GAMMA_ESTIMATORS.items())),
            ("lp_abs", np.all(np.isin(v["lp_abs"], [0, 1])), "0 (signed LP) or 1 (|LP|)"),
        ]
        for name, ok, allowed in checks:
            if not ok:
                raise ConfigError("learner params: {} out of range; must be " + allowed.replace("min_child", "{}"),
                                  (name, repr(v[name].tolist())), *([("min_child", ConfigError.BARE)]
                                                                     if "min_child" in allowed else []))
        for name in TRACED_READINGS:
            if name not in config.readings and np.any(v[name] != TRACED_READINGS[name]):
                raise ConfigError(f"learner params: {{}} needs {name!r} in LearnerConfig.readings (the learner "
                                  f"traces that reading only where asked)", (name, repr(v[name].tolist())))
        return self
