"""The sweep's configuration and its timeline (host-side, before anything is compiled).

* ``ExperimentConfig`` — sizes, strategies, learner config (static) and parameters (traced), hand models,
  the hyper-parameter grid and K interactions per loop step; ``validate()`` is the one check of its values
  (a ``ConfigError``: the fields it names travel apart from its prose, so the sweep CLI names them as flags).
* ``Schedule`` / ``schedule(cfg)`` — the chunk boundaries: test-error points ∪ hand-retraining points, and
  the boundaries at which checkpoints are written (chosen among them, so results never depend on the
  checkpoint interval or on a resume).
"""
from __future__ import annotations

import dataclasses

import numpy as np

from lppa_jax.hand import model as hand_model
from lppa_jax.config_error import ConfigError
from lppa_jax.hand.model import HandModelConfig
from lppa_jax import registry
from lppa_jax.learner import LearnerConfig, LearnerParams
from lppa_jax.names import THESIS_STRATEGIES
from lppa_jax.learner.readings import TRACED_READINGS
from lppa_jax.worlds.robot.task import REACH

HAND_MODELS = ("family", "leaf")


@dataclasses.dataclass(frozen=True)
class ExperimentConfig:
    """One sweep: runs = seeds × grid points × strategies (static; the defaults are the thesis's)."""

    n_seeds: int = 10
    strategies: tuple[str, ...] = THESIS_STRATEGIES   # names in lppa_jax.registry (riac, alpgmm: docs/design/peers.md)
    n_interactions: int = 3000   # total, bootstrap included (thesis: t = 1 … 3000)
    n_bootstrap: int = 500       # §8.1.1
    n_test: int = 1000           # held-out interactions, shared by all runs
    chunk: int = 100             # steps between evaluations / progress / checkpoints
    seed: int = 0
    learner: LearnerConfig = LearnerConfig(world=REACH)    # the robot's reach unless told otherwise
    params: LearnerParams = LearnerParams()
    hand: HandModelConfig | None = HandModelConfig()  # §6.2.2 / §8.3 hand LSTMs; None: off
    hand_models: str = "family"  # "family": one LSTM per family (M = 2); "leaf": one per region slot
    hand_dtype: str = "float16"  # storage of the (R, N, 60, 3) hand-trajectory buffer
    checkpoint_every: int = 0    # write a checkpoint at the first boundary after every N loop steps; 0: off
    # A hyper-parameter grid as one more run axis: each point is ((LearnerParams field, value), ...),
    # applied on top of ``params``; () is the single point ``params``.  Runs = seeds × points × strategies.
    grid: tuple[tuple[tuple[str, float], ...], ...] = ()
    # K interactions per run per loop step, all proposed from one LP snapshot and executed in one world call
    # of R·K actions, then told in order.  1 (the default) is the thesis's exact one-at-a-time loop.
    batch: int = 1
    # Parameters of strategies with a state of their own, by name (the peers': docs/design/peers.md), used by the
    # runs of those strategies only; a strategy not named here runs with its own defaults (``Strategy.params``).
    # A dict is accepted and kept as sorted (name, params) pairs.
    strategy_params: tuple[tuple[str, object], ...] = ()

    def __post_init__(self):
        if isinstance(self.strategy_params, dict):
            object.__setattr__(self, "strategy_params", tuple(sorted(self.strategy_params.items())))

    def params_of(self, name: str):
        """The parameters strategy ``name``'s runs use: ``strategy_params``'s, else its own defaults."""
        return dict(self.strategy_params).get(name, registry.get(name).params)

    def stateful_params(self) -> dict:
        """``learner.init``'s ``strategy_params``: each swept stateful strategy's parameters, by name."""
        return {s.name: self.params_of(s.name) for s in self.resolved_learner().stateful}

    def validate(self) -> "ExperimentConfig":
        """The one check of a configuration's values, host-side, before anything is compiled.

        Raises ``ConfigError`` (a ValueError) naming the first bad field, ``field=value`` in its message and
        the field apart (the sweep CLI renders it as its flag: ``n_interactions=…`` → ``--interactions …``).  Sizes have upper bounds from
        what the fixed-shape state needs: memory times and indices are int32, so every count is ≤ 2³¹ − 1;
        ``n_seeds`` ≤ 1000 and ``seed`` keep the bootstrap clustering seeds (seed · 1000 + s) distinct and
        within scikit-learn's 32-bit range.  Whether the state fits a machine's memory is
        ``driver.build.check_memory`` (it needs the state's shapes, which are the codec's).
        """
        def is_int(v):
            return isinstance(v, (int, np.integer)) and not isinstance(v, bool)

        int32_max = 2**31 - 1
        bounds = [  # (field, low, high, why the upper bound)
            ("n_seeds", 1, 1000, "seed s clusters its bootstrap with seed · 1000 + s: more would reuse the next "
                                 "master seed's"),
            ("n_bootstrap", 10, int32_max, "memory rows are int32"),
            ("n_interactions", 1, int32_max, "memory rows and times are int32"),
            ("n_test", 1, int32_max, "int32 sizes"),
            ("chunk", 1, int32_max, "int32 times"),
            ("seed", 0, (2**32 - 1 - 999) // 1000, "the clustering seed seed · 1000 + s must fit scikit-learn's 32 "
                                                 "bits"),
            ("checkpoint_every", 0, int32_max, "int32 times"),
            ("batch", 1, int32_max, "int32 times"),
        ]
        for name, low, high, why in bounds:
            value = getattr(self, name)
            if not is_int(value):
                raise ConfigError("{} must be an integer", (name, repr(value)))
            if not low <= value <= high:
                raise ConfigError(f"{{}} out of range; must be in [{low}, {high}]" + (f" ({why})" if value > high else ""),
                                  (name, value))
        if self.n_interactions <= self.n_bootstrap:
            raise ConfigError("{} must exceed {} (interactions count the bootstrap)",
                              ("n_interactions", self.n_interactions), ("n_bootstrap", self.n_bootstrap))
        names = self.strategies
        if isinstance(names, str) or not isinstance(names, (tuple, list)):
            raise ConfigError("{} must be a tuple of strategy names", ("strategies", repr(names)))
        known = registry.names()
        if not names:
            raise ConfigError(f"{{}} must name at least one of {', '.join(known)}", ("strategies", "(none)"))
        unknown = [s for s in names if s not in known]
        if unknown:
            raise ConfigError(f"{{}}: unknown {', '.join(map(str, unknown))}; choose from {', '.join(known)}",
                              ("strategies", ",".join(map(str, names))))
        if len(set(names)) != len(names):
            raise ConfigError("{} has duplicates", ("strategies", ",".join(names)))
        if self.hand is not None:
            if not isinstance(self.hand, HandModelConfig):
                raise ConfigError(f"hand must be a HandModelConfig or None (got {type(self.hand).__name__})")
            for name in ("retrain_interval", "steps", "hidden_size", "batch_size", "warm_steps"):
                if (getattr(self.hand, name) or 0) > int32_max:   # ≥ 1 is HandModelConfig's own check
                    raise ConfigError(f"{{}} out of range; must be ≤ {int32_max} (int32 counters and sizes)",
                                      (f"hand.{name}", getattr(self.hand, name)))
        if self.hand_models not in HAND_MODELS:
            raise ConfigError(f"{{}} must be one of {', '.join(HAND_MODELS)}", ("hand_models", repr(self.hand_models)))
        if self.hand_dtype not in ("float16", "float32"):
            raise ConfigError("{} must be float16 or float32", ("hand_dtype", repr(self.hand_dtype)))
        pairs = self.strategy_params
        if not isinstance(pairs, tuple) or any(not (isinstance(p, tuple) and len(p) == 2) for p in pairs):
            raise ConfigError("{} must be a dict or (name, params) pairs", ("strategy_params", repr(pairs)))
        lcfg = self.resolved_learner()
        lcfg.validate()
        stateful = [s.name for s in lcfg.stateful if s.name in names]
        stray = [n for n, _ in pairs if n not in stateful]
        if stray:
            raise ConfigError(f"{{}} for {', '.join(stray)}: only the swept strategies with a state of their own "
                              f"take parameters ({', '.join(stateful) or 'none in this sweep'})",
                              ("strategy_params", ",".join(stray)))
        try:
            for s in lcfg.stateful:
                if s.validate is not None:
                    s.validate(self.params_of(s.name), lcfg, self.n_interactions - self.n_bootstrap)
        except ConfigError as err:
            raise err.within("{}: ", ("strategies", ",".join(names))) from None
        if self.batch > 1:
            bounds = schedule(self).bounds
            gaps = sorted({b - a for a, b in zip(bounds[:-1], bounds[1:])})
            if any(g % self.batch for g in gaps):
                hand = () if self.hand is None else (("hand.retrain_interval", self.hand.retrain_interval),)
                raise ConfigError(f"{{}} must divide every stretch between evaluation and hand-retraining points "
                                  f"(here {', '.join(map(str, gaps))} steps, from {{}}, " + "{}, " * len(hand) + "{})",
                                  ("batch", self.batch), ("chunk", self.chunk), *hand,
                                  ("n_interactions", self.n_interactions))
        self.params.validate(lcfg)
        fields = {f.name for f in dataclasses.fields(LearnerParams)} - {"strategy"}
        for point in self.grid:
            where = "{} point " + ", ".join(f"{name} {value}" for name, value in point).replace("{", "{{").replace("}", "}}")
            for name, _ in point:
                if name not in fields:
                    raise ConfigError(f"{{}}: {name!r} is not a learner parameter; choose from "
                                      f"{', '.join(sorted(fields))}", ("grid", ConfigError.BARE))
            try:
                self.point_params(point).validate(lcfg)
            except ConfigError as err:
                raise err.within(where + ": ", ("grid", ConfigError.BARE), literal=True) from None
        return self

    def point_params(self, point: tuple[tuple[str, float], ...]) -> LearnerParams:
        return dataclasses.replace(self.params, **dict(point))

    @property
    def points(self) -> tuple[tuple[tuple[str, float], ...], ...]:
        return self.grid or ((),)

    @property
    def n_hand_slots(self) -> int:
        return 2 if self.hand_models == "family" else self.learner.max_regions

    def resolved_learner(self) -> LearnerConfig:
        """The learner's structure: memory for every interaction, the swept strategies
        (``registry.learner_strategies``: the thesis's three first, so that their indices are their ids)."""
        readings = tuple(name for name, default in TRACED_READINGS.items()
                         if any(np.any(np.asarray(getattr(self.point_params(p), name)) != default) for p in self.points))
        return dataclasses.replace(self.learner, memory_size=self.n_interactions,
                                   strategies=registry.learner_strategies(self.strategies),
                                   readings=tuple(dict.fromkeys(self.learner.readings + readings)))

    @property
    def n_runs(self) -> int:
        return self.n_seeds * len(self.points) * len(self.strategies)

    def run_index(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(seed, grid point, strategy id ``registry.strategy_id``) of every run; runs are ordered seed-major,
        then point, then strategy: run = (seed · points + point) · strategies + strategy."""
        S, G, K = self.n_seeds, len(self.points), len(self.strategies)
        ids = np.asarray([registry.strategy_id(s) for s in self.strategies])
        return np.repeat(np.arange(S), G * K), np.tile(np.repeat(np.arange(G), K), S), np.tile(ids, S * G)


@dataclasses.dataclass(frozen=True)
class Schedule:
    """Host-side timeline (t = interactions done, bootstrap included)."""

    eval_t: tuple[int, ...]        # test-error points: t0, t0 + chunk, …, t_end
    hand_t: tuple[int, ...]        # hand retraining points (empty when off)
    bounds: tuple[int, ...]        # chunk boundaries: eval_t ∪ hand_t (t0 first, t_end last)
    checkpoint_t: tuple[int, ...]  # boundaries at which a checkpoint is written


def schedule_sizes(cfg: ExperimentConfig) -> tuple[int, int]:
    """(len(schedule(cfg).eval_t), len(schedule(cfg).hand_t)) by arithmetic: what the state's shapes need,
    cheap for any size (the memory estimate of a 2·10⁹-interaction request must not build its schedule)."""
    t0, t_end = cfg.n_bootstrap, cfg.n_interactions
    n_eval = len(range(t0, t_end, cfg.chunk)) + 1                 # t0, t0 + chunk, …, and always t_end
    if cfg.hand is None:
        return n_eval, 0
    interval = cfg.hand.retrain_interval
    return n_eval, len(range(t0, t_end + 1, interval)) + ((t_end - t0) % interval != 0)


def schedule(cfg: ExperimentConfig) -> Schedule:
    t0, t_end = cfg.n_bootstrap, cfg.n_interactions
    eval_t = sorted(set(range(t0, t_end, cfg.chunk)) | {t_end})
    hand_t = [] if cfg.hand is None else hand_model.retrain_times(t0, t_end, cfg.hand.retrain_interval).tolist()
    bounds = sorted(set(eval_t) | set(hand_t))
    ckpt = []
    if cfg.checkpoint_every > 0:
        ckpt = [t0] + [b for a, b in zip(bounds[:-1], bounds[1:])
                       if (b - t0) // cfg.checkpoint_every > (a - t0) // cfg.checkpoint_every or b == t_end]
    return Schedule(tuple(eval_t), tuple(int(t) for t in hand_t), tuple(bounds), tuple(ckpt))
